"""Whole-aircraft flow against references nobody here wrote: the Munk moment of a spheroid,
a through-flow nacelle's mass flow and captured stream tube, and the wing-body lift
interference of slender-body theory (Pitts, Nielsen & Kaattari, NACA Report 1307)."""

import math

import numpy as np
import pytest

import icecore as ic
from icecore import validation
from icecore.specs import AircraftSpec, NacelleSpec, ReferenceSpec

UNIT = ReferenceSpec(area=1.0, chord=1.0, span=1.0)


def test_spheroid_munk_moment():
    """A closed body at incidence has no lift and the Munk moment
    M = (k2 - k1) rho U^2 V sin(a) cos(a), nose up (Munk 1924).  Measured: -0.24 % at
    384 panels, -0.007 % at 768, -0.05 % at 1536; the tolerance is 1 %."""
    (row,) = validation.munk_case(24, 32, 10.0)
    assert row.icecore == pytest.approx(row.reference, rel=0.01)
    assert row.icecore == pytest.approx(1.4159137, rel=1e-5)  # regression pin


@pytest.fixture(scope="module")
def nacelle_flow():
    spec = NacelleSpec(position=(0.0, 0.0, 0.0), n_meridian=72, n_around=40, mfr=0.7)
    sol = ic.solve_flow(AircraftSpec(components=[spec], reference=UNIT), ic.FlowSpec(aoa_deg=0))
    return spec, sol


def duct_radius(spec: NacelleSpec, x: float) -> float:
    """The inner lip's radius at x behind the highlight (icecore.geometry.components)."""
    h, f = spec.highlight_radius, spec.fan_radius
    return h - (h - f) * math.sqrt(x / spec.fan_depth)


def test_nacelle_draws_the_specified_flux():
    """The volume flux across the duct 0.1 m ahead of the fan face, integrated from the
    field velocity, is Q = MFR * A_highlight * U within 1 % (measured: +2.8, +1.2, +0.60,
    +0.28 % at 384, 864, 1536 and 2880 panels: first order and better in the panel size,
    from the field next to the duct wall; :func:`icecore.validation.nacelle_flux_case`)."""
    (row,) = validation.nacelle_flux_case(72, 40, 0.7)
    assert row.icecore == pytest.approx(row.reference, rel=0.01)
    assert row.icecore == pytest.approx(1.0027618, rel=1e-5)  # regression pin


def test_nacelle_captures_its_stream_tube(nacelle_flow):
    """Far upstream the air that enters has the area MFR * A_highlight: a streamline
    starting 15 m ahead at 0.97 of that tube's radius ends in the duct, one at 1.03
    passes outside the lip."""
    spec, sol = nacelle_flow
    r_inf = math.sqrt(spec.mfr) * spec.highlight_radius
    p = np.array([[-15.0, 0.97 * r_inf, 0.0], [-15.0, 1.03 * r_inf, 0.0]])

    def direction(q):
        v = sol.velocity(q)
        return v / np.linalg.norm(v, axis=1)[:, None]

    while p[:, 0].min() < spec.fan_depth - 0.05:
        # 0.1 m steps in the nearly uniform stream more than 1.5 m (3 highlight radii)
        # ahead, 0.02 m from there on: the end points agree with 0.02 m all the way to
        # 1e-8 m, in 230 steps instead of 774 (each a few ms of Python per call)
        h = 0.1 if p[:, 0].max() < -1.5 else 0.02
        k1 = direction(p)
        k2 = direction(p + 0.5 * h * k1)
        k3 = direction(p + 0.5 * h * k2)
        k4 = direction(p + h * k3)
        p = p + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    r = np.hypot(p[:, 1], p[:, 2])
    wall = duct_radius(spec, float(p[0, 0]))
    assert r[0] < wall < r[1]


def test_nacelle_has_no_lift_or_side_force_at_zero_incidence(nacelle_flow):
    _, sol = nacelle_flow
    loads = sol.component_loads()
    assert abs(loads.loc["total", "CY"]) < 1e-10
    assert abs(loads.loc["total", "CL"]) < 1e-10


@pytest.mark.slow
@pytest.mark.parametrize("tau", [0.2, 1 / 3])
def test_wing_body_lift_interference(tau):
    """K_W(B) and K_B(W) of a mid wing on a long cylinder against slender-body theory
    (NACA Report 1307) at body radius / semispan 0.2 and 1/3: 1.162, 0.278 and 1.284,
    0.493.  The tolerance, 5 %, is what the report gives for the theory against its
    wind-tunnel data at these aspect ratios (exposed AR 4, not slender).  The wing's wake
    runs along the body behind the junction (icecore.geometry.bodywake); with the root
    vortex left free beside the body instead, K_B(W) came out 19 % and 27 % low.

    Measured (K_W(B), K_B(W)): 1.140, 0.260 at 24 x 6 panels a side and 1.150, 0.268 at
    32 x 10 (a/s = 0.2); 1.289, 0.467 and 1.293, 0.477 (a/s = 1/3).
    """
    kw, kb = validation.wing_body_case(tau, 32, 10)
    assert kw.icecore == pytest.approx(kw.reference, rel=0.05)
    assert kb.icecore == pytest.approx(kb.reference, rel=0.05)
    pins = {0.2: (1.1503, 0.2681), 1 / 3: (1.2933, 0.4766)}[tau]  # regression pins
    assert (kw.icecore, kb.icecore) == pytest.approx(pins, abs=2e-3)


@pytest.fixture(scope="module")
def jet_loads():
    """``aft_engine_jet()`` at 0 to 10 degrees (one flow basis: the angle is free)."""
    ac = ic.AircraftSpec.aft_engine_jet()
    out = {}
    for a in (0.0, 2.5, 5.0, 7.5, 10.0):
        sol = ic.solve_flow(ac, ic.FlowSpec(aoa_deg=a))
        loads = sol.component_loads()
        fus = loads.loc[[n for n in loads.index if n.startswith("fuselage")], "CL"].sum()
        out[a] = (float(loads.loc["total", "CL"]), sol.cl_kutta_joukowski, float(fus))
    return out


@pytest.mark.slow
def test_aircraft_fuselage_lift_is_linear_in_alpha(jet_loads):
    """A linear potential flow gives loads linear in the angle of attack; a free vortex
    trailing beside the body gives a part in alpha^2 (it was 1 : 4 : 9 at 2.5, 5 and 7.5
    degrees, -0.34 at 10).  Fitted from 0 to 10 degrees, the alpha^2 part at 10 degrees is
    below 10 % of the linear part."""
    a = np.array(sorted(jet_loads))
    cl = np.array([jet_loads[k][2] for k in a])
    c2, c1, _ = np.polyfit(a, cl, 2)
    assert c1 > 0.0  # the body carries lift over from the wing
    assert abs(c2 * 10.0**2) < 0.1 * abs(c1 * 10.0)
    assert cl[2] == pytest.approx(0.0548, abs=2e-3)  # regression pin at 5 degrees


@pytest.mark.slow
def test_aircraft_pressure_lift_matches_the_wakes_circulation(jet_loads):
    """Integrated pressure against Kutta-Joukowski over the wake's far cross-section
    (which counts the lift the body carries: the wake's span from the body line to the
    junction): within 3 % at 5 and 10 degrees and in the lift-curve slope.  Near zero lift
    the two differ by their zero-lift offsets (0.007 of CL)."""
    for a in (5.0, 10.0):
        p, kj, _ = jet_loads[a]
        assert p == pytest.approx(kj, rel=0.03)
    slope_p = jet_loads[10.0][0] - jet_loads[0.0][0]
    slope_kj = jet_loads[10.0][1] - jet_loads[0.0][1]
    assert slope_p == pytest.approx(slope_kj, rel=0.03)
