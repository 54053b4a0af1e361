"""Whole-aircraft flow against references nobody here wrote: the Munk moment of a spheroid,
a through-flow nacelle's mass flow and captured stream tube, and the wing-body lift
interference of slender-body theory (Pitts, Nielsen & Kaattari, NACA Report 1307)."""

import math

import numpy as np
import pytest

import icecore as ic
from icecore.specs import AircraftSpec, FuselageSpec, NacelleSpec, ReferenceSpec, SurfaceSpec

UNIT = ReferenceSpec(area=1.0, chord=1.0, span=1.0)


def lamb_coefficients(a: float, b: float) -> tuple[float, float]:
    """Apparent-mass coefficients k1 (axial) and k2 (transverse) of a prolate spheroid
    (Lamb, Hydrodynamics, section 373)."""
    e = math.sqrt(1.0 - (b / a) ** 2)
    log = math.log((1 + e) / (1 - e))
    alpha0 = 2 * (1 - e * e) / e**3 * (0.5 * log - e)
    beta0 = 1 / e**2 - (1 - e * e) / (2 * e**3) * log
    return alpha0 / (2 - alpha0), beta0 / (2 - beta0)


def test_spheroid_munk_moment():
    """A closed body at incidence has no lift and the Munk moment
    M = (k2 - k1) rho U^2 V sin(a) cos(a), nose up (Munk 1924).  Measured: -0.24 % at
    384 panels, -0.007 % at 768, -0.05 % at 1536; the tolerance is 1 %."""
    a, b, aoa = 2.0, 1.0, 10.0
    k1, k2 = lamb_coefficients(a, b)
    volume = 4.0 / 3.0 * math.pi * a * b * b
    sol = ic.solve_flow(ic.bodies.spheroid(a, b, 24, 32), ic.FlowSpec(aoa_deg=aoa))
    loads = sol.component_loads()
    exact = (k2 - k1) * volume * math.sin(2 * math.radians(aoa))  # M / (q S c), S = c = 1
    assert loads.loc["total", "CM"] == pytest.approx(exact, rel=0.01)
    assert abs(loads.loc["total", "CL"]) < 1e-10
    assert loads.loc["total", "CM"] == pytest.approx(1.4159137, rel=1e-5)  # regression pin


@pytest.fixture(scope="module")
def nacelle_flow():
    spec = NacelleSpec(position=(0.0, 0.0, 0.0), n_meridian=72, n_around=40, mfr=0.7)
    sol = ic.solve_flow(AircraftSpec(components=[spec], reference=UNIT), ic.FlowSpec(aoa_deg=0))
    return spec, sol


def duct_radius(spec: NacelleSpec, x: float) -> float:
    """The inner lip's radius at x behind the highlight (icecore.geometry.components)."""
    h, f = spec.highlight_radius, spec.fan_radius
    return h - (h - f) * math.sqrt(x / spec.fan_depth)


def test_nacelle_draws_the_specified_flux(nacelle_flow):
    """The volume flux across the duct 0.1 m ahead of the fan face, integrated from the
    field velocity, is Q = MFR * A_highlight * U within 1 % (measured: +3.1, +1.7, +1.1,
    +0.5 % at 384, 864, 1536 and 2880 panels: first order in the panel size, from the
    field next to the duct wall)."""
    spec, sol = nacelle_flow
    x = spec.fan_depth - 0.1
    rw = duct_radius(spec, x)
    nr, nth = 30, 48
    edges = np.linspace(0.0, 0.999 * rw, nr + 1)
    rm = 0.5 * (edges[1:] + edges[:-1])
    d_area = np.pi * np.diff(edges**2) / nth
    th = (np.arange(nth) + 0.5) * 2 * np.pi / nth
    r, t = np.meshgrid(rm, th, indexing="ij")
    pts = np.stack([np.full(r.size, x), (r * np.cos(t)).ravel(), (r * np.sin(t)).ravel()], axis=1)
    u = sol.velocity(pts)[:, 0].reshape(nr, nth)
    flux = float((u * d_area[:, None]).sum())
    target = spec.mfr * spec.highlight_area * sol.flow.speed
    assert flux == pytest.approx(target, rel=0.01)
    assert flux / target == pytest.approx(1.0051125, rel=1e-5)  # regression pin


def test_nacelle_captures_its_stream_tube(nacelle_flow):
    """Far upstream the air that enters has the area MFR * A_highlight: a streamline
    starting 15 m ahead at 0.97 of that tube's radius ends in the duct, one at 1.03
    passes outside the lip."""
    spec, sol = nacelle_flow
    r_inf = math.sqrt(spec.mfr) * spec.highlight_radius
    p = np.array([[-15.0, 0.97 * r_inf, 0.0], [-15.0, 1.03 * r_inf, 0.0]])
    h = 0.02

    def direction(q):
        v = sol.velocity(q)
        return v / np.linalg.norm(v, axis=1)[:, None]

    while p[:, 0].min() < spec.fan_depth - 0.05:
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


def slender_kw(tau: float) -> float:
    """K_W(B) of slender-body theory (NACA Report 1307, eq. 19), tau = body radius / semispan."""
    t = tau
    return (2 / np.pi) * (
        (
            (1 + t**4) * (0.5 * np.arctan(0.5 * (1 / t - t)) + np.pi / 4)
            - t**2 * ((1 / t - t) + 2 * np.arctan(t))
        )
        / (1 - t) ** 2
    )


@pytest.mark.slow
def test_wing_body_lift_interference():
    """The lift of a mid wing on a long cylinder over that of its exposed panels joined,
    K_W(B), against slender-body theory (NACA Report 1307) at body radius / semispan
    0.2: 1.162.  Measured: 1.113 at 24 x 6 panels a side, 1.147 at 32 x 10 (and 1.252 vs
    1.281 at 0.33).  The tolerance, 5 %, is what the report gives for the theory against
    its wind-tunnel data at these aspect ratios (exposed AR 4, not slender).

    The body's share K_B(W) is not checked: with the wake shed only from the exposed
    trailing edge (none carried through the body), the body up to the trailing edge
    carries 0.22 of the wing's lift against the theory's 0.28 (README, "Whole aircraft").
    """
    tau, exposed, chord = 0.2, 2.0, 1.0
    radius = tau * exposed / (1 - tau)
    flow = ic.FlowSpec(aoa_deg=5.0)
    wing = ic.WingSpec(span=radius + exposed, root_chord=chord, n_chord=32, n_span=20, mirror=True)
    body = FuselageSpec(
        position=(-6.0, 0.0, 0.0),
        length=15.0,
        width=2 * radius,
        height=2 * radius,
        nose_length=2.0,
        tail_length=3.0,
        n_axial=60,
        n_around=32,
    )
    combo = AircraftSpec(components=[SurfaceSpec(name="wing", wing=wing), body], reference=UNIT)
    wb = ic.solve_flow(combo, flow)
    alone = ic.solve_flow(
        ic.WingSpec(span=exposed, root_chord=chord, n_chord=32, n_span=10, mirror=True), flow
    )
    kw = wb.component_loads().loc["wing", "CL"] / (alone.cl * alone.mesh.info["area"])
    assert kw == pytest.approx(slender_kw(tau), rel=0.05)
    assert kw == pytest.approx(1.147, abs=2e-3)  # regression pin
