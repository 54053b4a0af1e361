"""The whole aircraft: :class:`AircraftSpec`, named components united into one
watertight panel surface, and its presets (built in :mod:`icecore.specs.presets`)."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import Field, model_validator

from icecore.specs import presets
from icecore.specs.base import _fail, _Spec
from icecore.specs.components import FuselageSpec, NacelleSpec, ReferenceSpec, SurfaceSpec

Component = Annotated[SurfaceSpec | FuselageSpec | NacelleSpec, Field(discriminator="kind")]


class AircraftSpec(_Spec):
    """A whole aircraft: named components united into one watertight panel surface.

    ``components``: lifting surfaces (:class:`SurfaceSpec`), fuselages
    (:class:`FuselageSpec`) and nacelles (:class:`NacelleSpec`); names must be unique
    (a mirrored component ``n`` becomes ``n_r`` at +y and ``n_l`` at -y).  Where they meet,
    the surface is trimmed (:func:`icecore.geometry.aircraft.aircraft_mesh`).

    Examples
    --------
    >>> import icecore as ic
    >>> ac = ic.AircraftSpec.small_wing_body()
    >>> [type(c).__name__ for c in ac.components]
    ['SurfaceSpec', 'FuselageSpec', 'NacelleSpec']
    >>> jet = ic.AircraftSpec.aft_engine_jet()
    >>> study = ic.StudySpec(aircraft=jet, n_trajectories=20)
    >>> study.shed_surface_name
    'wing'
    """

    name: str = Field(
        "aircraft",
        description="the aircraft's name",
    )
    components: list[Component] = Field(
        min_length=1,
        max_length=32,
        description="lifting surfaces, fuselages and nacelles (1 to 32), names unique",
    )
    reference: ReferenceSpec = Field(
        ReferenceSpec(),
        description="reference values of the coefficients (zeros: from the first lifting surface)",
    )

    @model_validator(mode="after")
    def _check(self) -> AircraftSpec:
        names = self.component_names
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            _fail("AircraftSpec", "components", dup, "names must be unique")
        return self

    @property
    def component_names(self) -> list[str]:
        out = []
        for c in self.components:
            out += [f"{c.name}_r", f"{c.name}_l"] if getattr(c, "mirror", False) else [c.name]
        return out

    def component(self, name: str):
        """The component called ``name`` (a mirrored one answers to ``name_r`` and
        ``name_l`` too).

        Parameters
        ----------
        name : str

        Returns
        -------
        SurfaceSpec, FuselageSpec or NacelleSpec

        Raises
        ------
        KeyError
            No component of that name (the message lists them).
        """
        for c in self.components:
            if name in (c.name, f"{c.name}_r", f"{c.name}_l"):
                return c
        raise KeyError(f"no component {name!r}; components: {self.component_names}")

    @property
    def surfaces(self) -> list[SurfaceSpec]:
        return [c for c in self.components if isinstance(c, SurfaceSpec)]

    @property
    def nacelles(self) -> list[NacelleSpec]:
        return [c for c in self.components if isinstance(c, NacelleSpec)]

    @classmethod
    def aft_engine_jet(cls, **fields: Any) -> AircraftSpec:
        """A generic twin jet with engines on the rear fuselage, a T-tail and a low wing,
        sized on the Learjet 45.

        Frame: origin at the nose tip, x aft along the fuselage axis, y to starboard, z up.
        Public data (Jane's All the World's Aircraft 2004-05, Learjet 45 entry; the same
        figures are in Bombardier's Learjet 45 fact sheet): length 17.68 m (58 ft 0 in),
        wing span 14.58 m (47 ft 9 in), height 4.29 m (14 ft 1 in), wing area 28.95 m²
        (311.6 ft²), quarter-chord sweep 13 deg, two Honeywell TFE731-20 turbofans on the
        rear fuselage, T-tail.  Estimated by us from the published three-view (not public
        figures; change them for your aircraft): taper 0.4 (root chord 2.84 m from the
        area and span), dihedral 2.5 deg, washout 2 deg, fuselage 1.75 m across (the cabin
        is 1.55 m wide), nacelle highlight radius 0.42 m and length 2.6 m, fin and
        tailplane sizes and positions (the fin ends inside the tailplane's root section,
        which sits on it as on the real T-tail), and the sections (NACA 23012 wing,
        NACA 0012 tails and pylons: the real sections are not public).  ``fields`` override
        :class:`AircraftSpec` fields (e.g. ``components``).

        Parameters
        ----------
        **fields
            :class:`AircraftSpec` fields that override the preset's (e.g. ``components``).

        Returns
        -------
        AircraftSpec
        """
        return cls(**{**presets.aft_engine_jet(), **fields})

    @classmethod
    def small_wing_body(cls, **fields: Any) -> AircraftSpec:
        """A small, coarse aircraft for tests, CI and quick looks (584 panels once
        united): a 24 x 5 Table 3.2 wing on a slim fuselage (1 m, from x = -3 to 6 m),
        with one through-flow nacelle 2.5 m behind the shed station y = 3 m, its
        highlight (radius 0.5 m) centred 0.2 m above the chord plane.  Pieces shed at
        y = 3 m strike the wing, are ingested, or cross the plane x = 6.5 m.

        Parameters
        ----------
        **fields
            :class:`AircraftSpec` fields that override the preset's (e.g. ``components``).

        Returns
        -------
        AircraftSpec
        """
        return cls(**{**presets.small_wing_body(), **fields})

    @classmethod
    def thesis_wing_body(cls, **fields: Any) -> AircraftSpec:
        """The thesis's Table 3.2 wing on a fuselage, with two engines, one at today's inlet.

        The wing is :class:`WingSpec`'s default (NACA 0012, chord 1 m, 5 m from the root)
        with 12 strips a side instead of 6 and its mirror image (``mirror=True``: a 10 m
        wing through the body), root leading edge at the origin as in the wing-alone
        case.  A fuselage 1.6 m across from x = -4 to 10 m on the wing's chord plane (mid
        wing).  Two through-flow nacelles, one each side, whose fan (inlet) faces are at the
        collection plane x = 6.5 m; the starboard one (``nacelle_r``) is centred on today's
        inlet disc (y = 3, z = 0.5 m) with its highlight radius equal to the disc's 0.5 m.
        Each hangs on a pylon from the rear fuselage (a single pylon's root vortex would
        trail free over the closing tail cone: docs/aircraft.md, "Presets").  The shed
        station (y = 3 m) and the pieces are the wing-alone case's, so the two compare
        directly.

        Parameters
        ----------
        **fields
            :class:`AircraftSpec` fields that override the preset's (e.g. ``components``).

        Returns
        -------
        AircraftSpec
        """
        return cls(**{**presets.thesis_wing_body(), **fields})
