"""A wing's wake that would enter a nacelle bends under it (icecore.geometry.detour)."""

from __future__ import annotations

import numpy as np
import pytest

import icecore as ic
from icecore.flow.compressibility import stretch_mesh
from icecore.flow.problem import body_mesh, wake_panels
from icecore.geometry import detour


def wing_nacelle(r: int) -> ic.AircraftSpec:
    """A wing with the thesis wing-body's nacelle behind it, whose lip's lower edge lies on
    the wing's chord plane; ``r`` scales every panel count."""
    (nacelle,) = [c for c in ic.AircraftSpec.thesis_wing_body().components if c.kind == "nacelle"]
    return ic.AircraftSpec(
        name="wing and nacelle",
        components=[
            ic.SurfaceSpec(name="wing", wing=ic.WingSpec(n_chord=24 * r, n_span=6 * r)),
            nacelle.replace(mirror=False, n_meridian=16 * r, n_around=12 * r),
        ],
    )


def test_the_nacelle_load_under_the_bent_wake_converges():
    # A wake stopped 2.5 cm ahead of the lip leaves its end vortex there: the nacelle's
    # CL then went -0.035, -0.056, -0.074 and its lowest Cp -3.9, -5.5, -7.2 at r = 2,
    # 3, 4, without limit.  Bent under the nacelle, the flow near the lip converges.
    out = []
    for r in (2, 3):
        sol = ic.solve_flow(wing_nacelle(r), ic.FlowSpec(aoa_deg=5.0), basis=False)
        nacelle = sol.mesh.panels_of("nacelle")
        assert sol.mesh.trailing_edge.detours
        out.append((sol.component_loads().loc["nacelle", "CL"], sol.cp[nacelle].min()))
    (cl2, cp2), (cl3, cp3) = out
    assert cl3 == pytest.approx(cl2, rel=0.05)
    assert cp3 == pytest.approx(cp2, abs=0.15)


def test_bent_wake_shares_its_edges_and_clears_the_body():
    mesh = body_mesh(wing_nacelle(2))
    te = mesh.trailing_edge
    detours = {d.strip: d for d in te.detours}
    assert len(detours) >= 3
    # neighbours bend their common edge alike: no free vortex line between them
    for s, d in detours.items():
        if s + 1 in detours:
            np.testing.assert_array_equal(d.end, detours[s + 1].start)
    # every path point over the nacelle's length keeps the clearance below it
    nacelle = mesh.corners[mesh.panels_of("nacelle")].reshape(-1, 3)
    clear = detour.CLEARANCE * 0.5 * max(np.ptp(nacelle[:, 1]), np.ptp(nacelle[:, 2]))
    for d in detours.values():
        for path in (d.start, d.end):
            near = np.abs(nacelle[:, 1] - path[-1, 1]) < clear
            if near.any():
                assert path[-1, 2] <= nacelle[near, 2].min() - clear + 1e-12
            assert path[-1, 0] < nacelle[:, 0].min()
    # the wake's panels and the strips they take their strength from agree
    wake = wake_panels(mesh, ic.FlowSpec())
    assert wake.shape[0] == te.wake_strip.shape[0]
    # the panels of a bent strip chain end to end
    for s, d in detours.items():
        panels = wake[np.flatnonzero(te.wake_strip == s)]
        np.testing.assert_array_equal(panels[0, 1], d.start[1])
        np.testing.assert_array_equal(panels[-1, 1, 1:], d.start[-1, 1:])


def test_stretched_mesh_stretches_the_detours():
    mesh = body_mesh(wing_nacelle(1))
    stretched = stretch_mesh(mesh, 1.25)
    for a, b in zip(mesh.trailing_edge.detours, stretched.trailing_edge.detours, strict=True):
        np.testing.assert_allclose(b.start[:, 0], 1.25 * a.start[:, 0])
        np.testing.assert_array_equal(b.end[:, 1:], a.end[:, 1:])


def test_a_wing_alone_and_a_body_too_close_keep_straight_or_stopped_wakes():
    assert not body_mesh(ic.WingSpec()).trailing_edge.detours
    # the small wing-body's nacelle sits 1.5 chords behind the wing, across its chord
    # plane: no bend fits, so its strips stop before it
    small = body_mesh(ic.AircraftSpec.small_wing_body())
    assert not small.trailing_edge.detours
