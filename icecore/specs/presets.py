"""The fields of the aircraft presets, :meth:`AircraftSpec.aft_engine_jet
<icecore.specs.aircraft.AircraftSpec.aft_engine_jet>`, :meth:`~AircraftSpec.thesis_wing_body`
and :meth:`~AircraftSpec.small_wing_body` (the classmethods are the public API; their
docstrings give each aircraft's sources and frame).  Each function returns the
:class:`AircraftSpec` fields as a dict, which the classmethod validates with the caller's
overrides on top.
"""

from __future__ import annotations

import math
from typing import Any

from icecore.specs.components import FuselageSpec, NacelleSpec, ReferenceSpec, SurfaceSpec
from icecore.specs.wing import WingSpec


def aft_engine_jet() -> dict[str, Any]:
    """The twin jet with rear-fuselage engines of :meth:`AircraftSpec.aft_engine_jet`
    (Learjet 45 size; the docstring there names the public figures and our estimates)."""
    semi = 14.58 / 2
    taper = 0.4
    c_root = 2 * 28.95 / (2 * semi * (1 + taper))
    tan_le = math.tan(math.radians(13.0)) + 0.25 * c_root * (1 - taper) / semi
    wing = WingSpec(
        airfoil="NACA23012",
        span=semi,
        root_chord=c_root,
        taper=taper,
        sweep_deg=math.degrees(math.atan(tan_le)),
        dihedral_deg=2.5,
        twist_deg=-2.0,
        n_chord=112,
        # 12 strips a side: the loads are within 0.1 % of CL of 36 (docs: aircraft.md)
        n_span=12,
        mirror=True,
    )
    tail = {"airfoil": "NACA0012", "n_chord": 32}
    fin_root = (13.6, 0.0, 0.3)  # the root leading edge, m
    fin_span = 2.645 - fin_root[2]
    components = [
        FuselageSpec(
            length=17.0,
            width=1.75,
            height=1.75,
            nose_length=2.6,
            tail_length=6.5,
            tail_upsweep=0.45,
            n_axial=48,
            n_around=24,
        ),
        SurfaceSpec(name="wing", wing=wing, position=(6.9, 0.0, -0.55)),
        SurfaceSpec(
            name="fin",
            # a T-tail: the fin ends inside the tailplane's root section (15.5-17.0 m at
            # z = 2.55-2.70 m), its tip chord from x = 15.6 to 16.85 m at z = 2.645 m, so
            # the tip is buried along its whole chord and gets a station beside the
            # tailplane's lower surface (docs: aircraft.md, "Presets")
            wing=WingSpec(
                span=fin_span,
                root_chord=2.6,
                taper=1.25 / 2.6,
                sweep_deg=math.degrees(math.atan((15.6 - fin_root[0]) / fin_span)),
                n_span=4,
                **tail,
            ),
            position=fin_root,
            roll_deg=90.0,
        ),
        SurfaceSpec(
            name="htail",
            wing=WingSpec(
                span=2.3,
                root_chord=1.5,
                taper=0.55,
                sweep_deg=25.0,
                # 64 x 16: the tail's small load is converged, the strip the fin trims
                # included (docs: aircraft.md)
                n_span=16,
                mirror=True,
                **{**tail, "n_chord": 64},
            ),
            position=(15.5, 0.0, 2.6),
            incidence_deg=-2.0,
        ),
        NacelleSpec(
            position=(11.8, 1.45, 0.35),
            length=2.6,
            highlight_radius=0.42,
            max_radius=0.50,
            fan_radius=0.36,
            exit_radius=0.33,
            fan_depth=0.5,
            mirror=True,
            n_meridian=30,
            n_around=20,
        ),
        SurfaceSpec(
            name="pylon",
            # from inside the fuselage to inside the nacelle, 0.1 m behind its fan face
            wing=WingSpec(span=1.0, root_chord=1.5, n_span=4, **{**tail, "n_chord": 24}),
            position=(12.4, 0.5, 0.35),
            mirror=True,
        ),
    ]
    data = {
        "name": "aft-engine jet (Learjet 45 size)",
        "components": components,
        "reference": ReferenceSpec(
            area=28.95,
            chord=28.95 / 14.58,
            span=14.58,
            moment_ref=(6.9 + 0.25 * c_root, 0.0, 0.0),
        ),
    }
    return data


def thesis_wing_body() -> dict[str, Any]:
    """The thesis's Table 3.2 wing on a fuselage with two engines, one at today's inlet, of
    :meth:`AircraftSpec.thesis_wing_body`."""
    tail = {"airfoil": "NACA0012", "n_chord": 32}
    components = [
        # 12 strips a side, not the wing alone's 6: next to the body the near-nose flow
        # is within 1 % U of 24 strips only then (docs: aircraft.md)
        SurfaceSpec(name="wing", wing=WingSpec(n_span=12, mirror=True)),
        FuselageSpec(
            position=(-4.0, 0.0, 0.0),
            length=14.0,
            width=1.6,
            height=1.6,
            nose_length=2.0,
            tail_length=5.0,
            n_axial=40,
            n_around=24,
        ),
        NacelleSpec(
            position=(6.0, 3.0, 0.5),
            length=2.5,
            highlight_radius=0.5,
            max_radius=0.6,
            fan_radius=0.43,
            exit_radius=0.42,
            fan_depth=0.5,
            mirror=True,
            n_meridian=36,
            n_around=24,
        ),
        SurfaceSpec(
            name="pylon",
            # from the fuselage's side, its root buried along the whole chord (the tail
            # cone's radius is 0.49 m at its trailing edge), up to the nacelle's axis; 8
            # cosine strips between the two bodies and 64 nodes round the section: the
            # moment within 0.5 % of 16 strips, and 32 nodes moved it by 2 % (docs:
            # aircraft.md, "The wing root")
            wing=WingSpec(
                span=2.8,
                root_chord=1.5,
                n_span=8,
                span_spacing="cosine",
                dihedral_deg=6.1,
                **{**tail, "n_chord": 64},
            ),
            # behind the fan face, so its tip ends inside the engine, clear of the duct
            position=(6.7, 0.2, 0.2),
            mirror=True,
        ),
    ]
    data = {
        "name": "thesis wing-body",
        "components": components,
        "reference": ReferenceSpec(area=10.0, chord=1.0, span=10.0, moment_ref=(0.25, 0.0, 0.0)),
    }
    return data


def small_wing_body() -> dict[str, Any]:
    """The small, coarse wing-body of :meth:`AircraftSpec.small_wing_body` (tests, CI,
    quick looks)."""
    data = dict(
        name="small wing-body",
        components=[
            SurfaceSpec(name="wing", wing=WingSpec(n_chord=24, n_span=5)),
            FuselageSpec(
                position=(-3.0, 0.0, 0.0),
                length=9.0,
                width=1.0,
                height=1.0,
                nose_length=1.5,
                tail_length=3.0,
                n_axial=16,
                n_around=12,
            ),
            NacelleSpec(
                position=(2.5, 3.0, 0.2),
                length=2.0,
                highlight_radius=0.5,
                max_radius=0.6,
                fan_radius=0.43,
                exit_radius=0.42,
                fan_depth=0.5,
                n_meridian=16,
                n_around=12,
            ),
        ],
    )
    return data
