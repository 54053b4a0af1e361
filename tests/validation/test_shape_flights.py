"""Pieces flown against flights nobody here flew (docs/validation.md, "Pieces in free
flight"): a sphere's free fall against its own drag correlation in ``fluids``; plates and
rods released in a uniform wind against the empirical horizontal-speed fit of Lin,
Letchford & Holmes (2006) with the debris classes' constants that Geoscience Australia's
VAWS uses; Tachikawa-number similarity; the autorotation rate of a pinned plate.

Every flight here is in a bare uniform free stream (a :class:`FlowSpec` as the flow: no
body), horizontal (AOA 0), with standard gravity 9.80665 m/s² (the value ``fluids`` uses).
"""

from __future__ import annotations

import math

import fluids.drag
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import least_squares

import icecore as ic
from icecore.particle.kernels import aero
from icecore.particle.shapes import piece_params, piece_tables

G = 9.80665
RHO = 1.2


def _still_air():
    # speed must be > 0: 1e-9 m/s is still air for pieces falling at 10-30 m/s
    return ic.FlowSpec(speed=1e-9, aoa_deg=0.0, density=RHO, gravity=G)


@pytest.mark.parametrize("law, d", [("Clift", 0.03), ("Morrison", 0.01), ("Barati_high", 0.02)])
def test_sphere_falls_to_the_terminal_speed_of_its_correlation(law, d):
    # fluids.v_terminal solves m_eff g = 0.5 rho v² A C_D(Re) with the buoyant weight
    # (rho_p - rho) g V; icecore has no buoyancy, so we hand fluids rho_p + rho.  The kernel's
    # table is within 1e-4 of the correlation (tests/unit/test_particle_shapes.py), so
    # v_t within 5e-5; 30 s is > 12 e-folding times of the approach.
    piece = ic.ChunkSpec(diameter=d, cd_law=law)
    tr = ic.simulate_trajectory(
        _still_air(),
        piece,
        (0, 0, 0),
        (0, 0, 0),
        (0, 0, 0),
        t_end=30.0,
        plane_x=100.0,
        record_every=100,
    )
    vt = fluids.drag.v_terminal(d, piece.density_kg_m3 + RHO, RHO, piece.air_viscosity, Method=law)
    assert -tr.velocity[-1, 2] == pytest.approx(vt, rel=5e-5)
    assert np.max(np.abs(tr.velocity[:, :2])) < 1e-6  # it falls straight


def test_sphere_approach_to_terminal_speed_follows_the_correlation():
    # the same fall integrated by scipy (DOP853, rtol 1e-11) with fluids' own function at
    # every step: the kernel's path (RK4, dt 1e-3, tabulated C_D) within 1e-5 v_t throughout
    d, law = 0.03, "Clift"
    piece = ic.ChunkSpec(diameter=d, cd_law=law)
    m, a, mu = piece.mass_kg, math.pi * d * d / 4, piece.air_viscosity
    tr = ic.simulate_trajectory(
        _still_air(),
        piece,
        (0, 0, 0),
        (0, 0, 0),
        (0, 0, 0),
        t_end=10.0,
        plane_x=100.0,
        record_every=10,
    )

    def rhs(_t, y):
        v = y[0]
        if v <= 0.0:
            return [G]
        return [
            G - 0.5 * RHO * v * v * a * fluids.drag.drag_sphere(RHO * v * d / mu, Method=law) / m
        ]

    ref = solve_ivp(
        rhs, (0.0, tr.t[-1]), [0.0], t_eval=tr.t, method="DOP853", rtol=1e-11, atol=1e-12
    )
    vt = fluids.drag.v_terminal(d, piece.density_kg_m3 + RHO, RHO, mu, Method=law)
    assert np.max(np.abs(-tr.velocity[:, 2] - ref.y[0])) < 1e-5 * vt
    # half the terminal speed is reached after atanh(1/2) v_t / g with a constant C_D
    # (pure quadratic drag); C_D's variation with Re (0.45 to 0.48 here) shifts it a little
    half = np.interp(0.5 * vt, -tr.velocity[:, 2], tr.t)
    assert half == pytest.approx(math.atanh(0.5) * vt / G, rel=0.05)


def _lin_fit_c(piece, area, speed, n=30, t_end=10.0, kx_max=1.0):
    """C of Lin, Letchford & Holmes (2006)'s u/U = 1 - exp(-sqrt(2 C K x~)) fitted (least
    squares over K x~ in [0.05, kx_max]) to the mean horizontal speed of ``n`` pieces
    released from rest at uniformly random attitudes (+-90 deg) in a horizontal wind
    ``speed``; K = rho U² A / (2 m g) the Tachikawa number, x~ = g x / U²."""
    flow = ic.FlowSpec(speed=speed, aoa_deg=0.0, density=RHO, gravity=G)
    k = RHO * speed**2 * area / (2.0 * piece.mass_kg * G)
    kx = np.linspace(0.05, kx_max, 20)
    rng = np.random.default_rng(0)
    u = []
    for e in rng.uniform(-90.0, 90.0, (n, 3)):
        tr = ic.simulate_trajectory(
            flow, piece, (0, 0, 0), (0, 0, 0), tuple(e), t_end=t_end, plane_x=1e4, record_every=5
        )
        x = G * tr.position[:, 0] / speed**2
        assert x[-1] > kx[-1] / k  # every piece flew the whole range
        u.append(np.interp(kx / k, x, tr.velocity[:, 0] / speed))
    um = np.mean(u, axis=0)
    fit = least_squares(lambda c: 1.0 - np.exp(-np.sqrt(2.0 * abs(c[0]) * kx)) - um, [0.9])
    return k, abs(float(fit.x[0]))


SHEET = ic.PlateSpec(length=0.2, width=0.2, thickness=0.005, density=900.0)
ROD = ic.RodSpec(length=0.3, diameter=0.03)
# VAWS (Geoscience Australia, vaws/model debris.csv and docs ch. 6): the average drag
# coefficient C_D,av of the u/U = 1 - exp(-b sqrt(x)) model, b = sqrt(rho C_D,av A / m),
# which is Lin et al.'s fit with C = C_D,av: Sheet 0.9, Rod 0.8 (Compact 0.65)
VAWS_C = {"sheet": 0.9, "rod": 0.8}
# the scatter of the measured flights about the fit is not printed in what we could read;
# 15 % separates the debris classes (sheet 0.9, rod 0.8, compact 0.65)
LIN_TOL = 0.15


@pytest.mark.xfail(
    strict=True,
    reason="the thesis's quasi-steady plate (one normal force, C_N <= 1.18) accelerates "
    "too slowly: fitted C = 0.54 against 0.9 (VAWS's sheet constant for Lin et al.'s fit); "
    "the model has no rotational (Magnus) lift or drag of a tumbling plate, which Holmes, "
    "Letchford & Lin (2006, Part II) found significant and Smith (1970) measured (mean C_D "
    "1.6 on an autorotating plate); docs/validation.md",
)
def test_sheet_in_uniform_wind_against_lin_letchford_holmes():
    _, c = _lin_fit_c(SHEET, 0.04, 20.0)
    assert c == pytest.approx(VAWS_C["sheet"], rel=LIN_TOL)


@pytest.mark.xfail(
    strict=True,
    reason="a cylinder has no static moment about its centre in the cross-flow model, so a "
    "rod released from rest keeps its attitude and never tumbles: fitted C = 0.44 against "
    "VAWS's 0.8 for rods (0.68 with the optional Munk moment, pinned below); docs/validation.md",
)
def test_rod_in_uniform_wind_against_lin_holmes_letchford():
    _, c = _lin_fit_c(ROD, 0.3 * 0.03, 40.0)
    assert c == pytest.approx(VAWS_C["rod"], rel=LIN_TOL)


def test_uniform_wind_fits_pinned():
    # regression pins of the two flights above (this code, 2026-12), and the fit's own
    # premise: u/U depends on K x~ (not on K and x~ apart) -- a sheet at 2.25 x the K
    # (U 30 m/s) gives a C within 10 % of the K = 5.4 one
    k, c = _lin_fit_c(SHEET, 0.04, 20.0)
    assert k == pytest.approx(5.4385, rel=1e-4)
    assert c == pytest.approx(0.54376, rel=1e-3)
    _, c_rod = _lin_fit_c(ROD, 0.3 * 0.03, 40.0)
    assert c_rod == pytest.approx(0.44452, rel=1e-3)
    _, c30 = _lin_fit_c(SHEET, 0.04, 30.0)
    assert c30 == pytest.approx(c, rel=0.10)
    # the rod with Munk's moment (off by default) turns broadside and tumbles: most of the
    # gap to VAWS's 0.8 closes (docs/validation.md)
    _, c_munk = _lin_fit_c(ROD.replace(munk_moment=True), 0.3 * 0.03, 40.0)
    assert c_munk == pytest.approx(0.67935, rel=1e-3)
    thin = ic.RodSpec(length=0.2, diameter=0.01)
    _, c_thin = _lin_fit_c(thin, 0.2 * 0.01, 30.0)
    _, c_thin_munk = _lin_fit_c(thin.replace(munk_moment=True), 0.2 * 0.01, 30.0)
    assert (c_thin, c_thin_munk) == pytest.approx((0.43334, 0.71028), rel=1e-3)


def _dimensionless_path(piece, speed, dt, t_end, euler, omega):
    flow = ic.FlowSpec(speed=speed, aoa_deg=0.0, density=RHO, gravity=G)
    tr = ic.simulate_trajectory(
        flow, piece, (0, 0, 0), (0, 0, 0), euler, omega=omega, dt=dt, t_end=t_end, plane_x=1e4
    )
    return G * tr.t / speed, G * tr.position / speed**2, tr.velocity / speed, tr.quaternion


@pytest.mark.parametrize("scale", [4.0, 2.25])
def test_tachikawa_similarity(scale):
    # Tachikawa (1983): a plate's flight in a uniform wind, in x~ = g x / U², t~ = g t / U,
    # depends on the Tachikawa number K = rho U² A / (2 m g), the mass (inertia) parameter
    # m / (rho A l) and the shape.  Plate B is plate A scaled in every length with the same
    # ice, in a wind sqrt(scale) x as fast (same K, same mass parameter, same Froude
    # number): the dimensionless flights agree to rounding (dt scaled with the time unit
    # U / g; a scale of 4 is a power of two, so they agree to the bit)
    r = math.sqrt(scale)
    a = ic.PlateSpec(length=0.2, width=0.1, thickness=0.003, density=900.0)
    b = ic.PlateSpec(length=0.2 * scale, width=0.1 * scale, thickness=0.003 * scale, density=900.0)
    eul, om = (20.0, 35.0, -10.0), (3.0, -2.0, 1.0)
    ta, xa, ua, qa = _dimensionless_path(a, 15.0, 1e-3, 1.5, eul, om)
    tb, xb, ub, qb = _dimensionless_path(
        b, 15.0 * r, 1e-3 * r, 1.5 * r, eul, tuple(w / r for w in om)
    )
    assert ta.shape == tb.shape and np.allclose(ta, tb, rtol=1e-12)
    assert np.max(np.abs(xa - xb)) < 1e-12 and np.max(np.abs(ua - ub)) < 1e-12
    assert np.max(np.abs(qa - qb)) < 1e-12
    assert xa[-1, 0] > 0.1  # it flew: x~ beyond 0.1
    # same K with 1 / scale of the mass parameter (scaled in size, density over scale, the
    # same wind): another flight -- K alone is not the similarity
    c = b.replace(density=900.0 / scale)
    _, xc, _, _ = _dimensionless_path(c, 15.0, 1e-3, 1.5, eul, om)
    k = [RHO * 15.0**2 * s.length * s.width / (2 * s.mass_kg * G) for s in (a, c)]
    assert k[0] == pytest.approx(k[1], rel=1e-12)
    assert np.max(np.abs(xc - xa)) > 1e-2


@pytest.mark.parametrize("thickness", [0.002, 0.005, 0.01, 0.02])
def test_pinned_plate_autorotates_at_its_law(thickness):
    # a plate free to spin about its length axis (body x), the wind across it: its mean
    # rate settles at the spin law's P0 = 2 (0.516 - 1.25 e/l) U / l (the thesis's eq. 2.50,
    # tip-speed ratio P l / 2U = 0.516 - 1.25 e/l), the static centre-of-pressure moment
    # averaging out over a turn (within 0.5 %).  Integrated here by RK4 in roll alone.
    u, width = 10.0, 0.1
    plate = ic.PlateSpec(length=0.3, width=width, thickness=thickness, density=900.0)
    p = piece_params(plate, ic.FlowSpec(density=RHO))[0]
    ta, tb, tcn = piece_tables(plate)
    ix = p[aero.P_IX]

    def f(s):
        phi, rate = s
        mx = aero.aero_loads(
            0.0, u * math.cos(phi), u * math.sin(phi), rate, 0.0, 0.0, p, ta, tb, tcn, RHO
        )[1]
        return np.array([-rate, mx / ix])

    s, dt, n = np.array([0.3, 0.0]), 2e-4, 100_000
    phis = np.empty(n)
    for i in range(n):
        k1 = f(s)
        k2 = f(s + 0.5 * dt * k1)
        k3 = f(s + 0.5 * dt * k2)
        k4 = f(s + dt * k3)
        s = s + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        phis[i] = s[0]
    mean_rate = abs(phis[-1] - phis[n // 2]) / ((n - 1 - n // 2) * dt)
    assert mean_rate * width / (2 * u) == pytest.approx(0.516 - 1.25 * thickness / width, rel=5e-3)
