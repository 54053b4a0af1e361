"""Trajectory kernels against analytic references, and strikes on the Table 3.2 wing."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import ellipj, ellipkinc

from icecore.flow.solver import solve_flow
from icecore.particle import simulate_batch, simulate_trajectory
from icecore.particle.kernels.aero import P_IX, P_IY, P_IZ
from icecore.particle.kernels.events import (
    OUTCOME_TIMEOUT,
    _quad_distance2,
    _triangle_side,
    inside_body,
    nearest_panel,
    surface_distance,
    triangle_distance2,
)
from icecore.particle.kernels.integrator import N_PATH, integrate_batch
from icecore.particle.plate import plate_params
from icecore.particle.trajectory import _empty_field, panel_boxes
from icecore.specs import AircraftSpec, FlowSpec, PlateSpec, WingSpec


@pytest.fixture(scope="session")
def table32_flow():
    """The Table 3.2 flow on the default (converged) mesh, solved once per session."""
    from icecore.montecarlo.runner import flow_for
    from icecore.specs import StudySpec

    return flow_for(StudySpec())


# --------------------------------------------------------------------------- torque-free
def _euler_torque_free(inertia, w0, t):
    """Closed-form torque-free rates (Landau & Lifshitz, Mechanics, section 37) for
    I1 < I2 < I3 and M² > 2 E I2: w1 = A1 cn, w2 = s A2 sn, w3 = s A3 dn (s = sign w3) of
    (lam t + u0 | m)."""
    i1, i2, i3 = inertia
    e2 = float(np.sum(inertia * w0 * w0))  # 2 E
    m2 = float(np.sum((inertia * w0) ** 2))  # M²
    assert i1 < i2 < i3 and m2 > e2 * i2
    a1 = np.sqrt((e2 * i3 - m2) / (i1 * (i3 - i1)))
    a2 = np.sqrt((e2 * i3 - m2) / (i2 * (i3 - i2)))
    a3 = np.sqrt((m2 - e2 * i1) / (i3 * (i3 - i1)))
    lam = np.sqrt((i3 - i2) * (m2 - e2 * i1) / (i1 * i2 * i3))
    m = (i2 - i1) * (e2 * i3 - m2) / ((i3 - i2) * (m2 - e2 * i1))
    s = np.sign(w0[2])
    u0 = ellipkinc(np.arctan2(s * w0[1] / a2, w0[0] / a1), m)
    sn, cn, dn, _ = ellipj(lam * t + u0, m)
    return np.column_stack([a1 * cn, s * a2 * sn, s * a3 * dn])


def test_tumbling_brick_matches_the_analytic_torque_free_solution():
    # NASA/TM-2015-218675 check case 2 ("tumbling brick, no damping"): principal inertias
    # Ixx = 0.00189, Iyy = 0.00874, Izz = 0.00961 slug ft² (only their ratios matter here),
    # initial body rates p, q, r = 10, 20, 30 deg/s, no aerodynamics.  We do not pin NASA's
    # published time histories (not recalled with certainty); we check against the
    # closed-form Euler torque-free solution in Jacobi elliptic functions, which is the
    # analytic solution that case is checked against, to 1e-6 rad/s over 60 s.
    inertia = np.array([0.00189, 0.00874, 0.00961])
    w0 = np.radians([10.0, 20.0, 30.0])
    flow = FlowSpec(density=0.0, gravity=0.0)
    p = plate_params(PlateSpec(), flow)
    p[0, P_IX], p[0, P_IY], p[0, P_IZ] = inertia
    y0 = np.zeros((1, 13))
    y0[0, 6] = 1.0
    y0[0, 10:13] = w0
    dt, n_steps = 0.01, 6000
    paths = np.zeros((1, n_steps // 10 + 2, N_PATH))
    empty = np.zeros((0, 4, 3))
    box = np.array([np.inf, np.inf, np.inf, -np.inf, -np.inf, -np.inf])
    _, outcome, steps, n_path, _ = integrate_batch(
        y0,
        p,
        np.zeros(1),
        np.zeros(1),
        np.zeros((1, 1)),
        _empty_field(flow),
        0.0,
        0.0,
        empty,
        panel_boxes(empty),
        box,
        dt,
        n_steps,
        1e9,
        0.0,
        np.array([1e9]),
        10,
        paths,
        np.zeros(1, dtype=np.int64),
        np.zeros(1, dtype=np.int64),
    )
    rows = paths[0, : n_path[0]]
    assert outcome[0] == OUTCOME_TIMEOUT and rows[-1, 0] == pytest.approx(60.0)
    want = _euler_torque_free(inertia, w0, rows[:, 0])
    assert np.allclose(want[0], w0, atol=1e-14)  # the phase of the closed form is right
    assert np.max(np.abs(rows[:, 11:14] - want)) < 1e-6
    assert np.ptp(rows[:, 11]) > 0.1  # and the rates really do vary


# --------------------------------------------------------------------------- RK4 order
def test_rk4_crossing_error_falls_sixteen_fold_per_halving():
    # A plate pitching in its symmetry plane (damping spin law: a smooth right-hand side),
    # released at rest in a uniform 20 m/s stream; crossing-point error against dt/32.
    # Fourth order: error ratio per halving 2^4 = 16, accepted in [12, 20] (issue spec).
    flow = FlowSpec(speed=20.0, aoa_deg=0.0, density=1.2, gravity=9.81)
    plate = PlateSpec(moment_law="damping")
    pts = {}
    for dt in (2e-3, 1e-3, 5e-4, 3.125e-5):
        r = simulate_batch(
            flow, plate, [[0, 0, 0]], [[0, 0, 0]], [[0, 30, 0]], dt=dt, t_end=1.0, plane_x=2.0
        )
        assert r.outcome_names[0] == "crossed"
        pts[dt] = np.array([r.t[0], r.y[0], r.z[0]])
    err = [np.linalg.norm(pts[dt][1:] - pts[3.125e-5][1:]) for dt in (2e-3, 1e-3, 5e-4)]
    terr = [abs(pts[dt][0] - pts[3.125e-5][0]) for dt in (2e-3, 1e-3, 5e-4)]
    for e in (err, terr):
        for a, b in zip(e[:-1], e[1:]):
            assert 12.0 <= a / b <= 20.0, e
    # pinned regression of this case at dt = 1e-3 (tight; this code, 2026-12)
    assert pts[1e-3][2] == pytest.approx(0.3031353, abs=2e-7)
    assert pts[1e-3][0] == pytest.approx(0.1664067, abs=2e-7)


# --------------------------------------------------------------------------- strikes
def _brute_distance(point, corners, n=40):
    """Distance to densely sampled panel triangles (an upper bound on the true distance,
    within the sample spacing), independent of the kernel's point-triangle code."""
    u, v = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n))
    keep = u + v <= 1.0
    u, v = u[keep], v[keep]
    best = np.inf
    for tri in (corners[:, [0, 1, 2]], corners[:, [0, 2, 3]]):
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
        pts = a[:, None] + u[None, :, None] * (b - a)[:, None] + v[None, :, None] * (c - a)[:, None]
        best = min(best, float(np.min(np.linalg.norm(pts - point, axis=2))))
    return best


def test_triangle_distance_kernel_matches_brute_force():
    rng = np.random.default_rng(2)
    for _ in range(30):
        tri = rng.normal(size=(3, 3))
        p = rng.normal(size=3) * 2
        d = np.sqrt(triangle_distance2(*p, *tri[0], *tri[1], *tri[2]))
        brute = _brute_distance(p, np.array([[tri[0], tri[1], tri[2], tri[2]]]), n=300)
        assert d <= brute + 1e-12 and brute - d < 0.02
    # degenerate (repeated corner) triangle: distance to its segment
    d = np.sqrt(triangle_distance2(0.0, 1.0, 0.0, 0, 0, 0, 1, 0, 0, 1, 0, 0))
    assert d == pytest.approx(1.0, abs=1e-15)


@pytest.mark.parametrize("sweep, taper", [(0.0, 1.0), (30.0, 0.5)])
def test_strike_inside_test_agrees_with_the_solid_angle_sum(sweep, taper):
    """The strike test decides inside or outside by the nearest face where the nearest
    surface point lies inside one; Gauss's solid-angle sum over the closed surface is the
    reference, at points within 5 cm of the surface and all over its bounding box."""
    wing = WingSpec(n_chord=24, n_span=4, sweep_deg=sweep, taper=taper)
    sol = solve_flow(wing, FlowSpec())
    body = np.ascontiguousarray(sol.mesh.corners)
    pbox = panel_boxes(body)
    rng = np.random.default_rng(4)
    k = rng.integers(0, sol.mesh.n_panels, 1500)
    near = sol.mesh.centroids[k] + sol.mesh.normals[k] * rng.uniform(-0.05, 0.05, (1500, 1))
    lo = body.reshape(-1, 3).min(axis=0) - 0.1
    hi = body.reshape(-1, 3).max(axis=0) + 0.1
    pts = np.concatenate([near, rng.uniform(lo, hi, (1500, 3))])
    decided = 0
    for p in pts:
        d2, j = nearest_panel(*p, body, pbox)
        side = _triangle_side(*p, body[j], 0, 1, 2, d2) or _triangle_side(*p, body[j], 0, 2, 3, d2)
        if side != 0:
            decided += 1
            assert (side < 0) == inside_body(*p, body)
    # the face decides nearly everywhere next to the surface (the sum is the rare fallback)
    assert decided > 0.5 * len(pts)


def test_nearest_panel_is_the_nearest_of_all_on_an_aircraft():
    """The strike test's nearest panel, found through two levels of group boxes, is the
    nearest of every panel's own distance (the lower index on a tie), at points next to
    an aircraft's components and all over its bounding box."""
    mesh = solve_flow(AircraftSpec.small_wing_body(), FlowSpec()).mesh
    body = np.ascontiguousarray(mesh.corners)
    pbox = panel_boxes(body)
    assert len(pbox) > len(body) + 16 + 1  # more than one top box
    rng = np.random.default_rng(9)
    k = rng.integers(0, mesh.n_panels, 300)
    near = mesh.centroids[k] + mesh.normals[k] * rng.uniform(-0.02, 0.05, (300, 1))
    lo, hi = body.reshape(-1, 3).min(axis=0) - 0.5, body.reshape(-1, 3).max(axis=0) + 0.5
    for p in np.concatenate([near, rng.uniform(lo, hi, (100, 3))]):
        d2, j = nearest_panel(*p, body, pbox)
        every = np.array([_quad_distance2(*p, q) for q in body])
        assert j == int(np.flatnonzero(every == every.min())[0]) and d2 == every.min()


@pytest.mark.parametrize("dt", [1e-3, 1e-4])
def test_piece_fired_at_the_wing_is_struck_at_the_surface(table32_flow, dt):
    # A heavy piece fired down onto the upper surface and one fired into the leading edge:
    # 'struck', located within contact_distance + one step's travel of the surface (here at
    # the contact shell itself), and outside the wing.
    sol = table32_flow
    contact = 0.002
    plate = PlateSpec(mass=5.0)
    pos = np.array([[0.3, 3.0, 0.4], [-0.3, 2.5, 0.0]])
    vel = np.array([[0.0, 0.0, -80.0], [90.0, 0.0, 0.0]])
    res = simulate_batch(
        sol,
        plate,
        pos,
        vel,
        np.zeros((2, 3)),
        dt=dt,
        t_end=0.05,
        plane_x=6.5,
        contact_distance=contact,
        velocity_model="exact",
    )
    assert list(res.outcome_names) == ["struck", "struck"]
    assert not np.any(sol.inside(res.final_position))
    corners = sol.mesh.corners
    for i in range(2):
        p = res.final_position[i]
        travel = np.linalg.norm(res.final_velocity[i]) * dt
        d_kernel = surface_distance(*p, corners, panel_boxes(corners))
        assert d_kernel <= contact * (1 + 1e-6) + 1e-12
        assert d_kernel >= 0.5 * contact  # at the shell, not inside it
        assert (
            _brute_distance(p, corners) <= contact + travel + 0.02
        )  # sampling spacing ~ chord / 40
    # the strike point of the first is on the upper surface near x = 0.3
    assert (
        res.final_position[0, 0] == pytest.approx(0.3, abs=0.01) and res.final_position[0, 2] > 0.0
    )


def test_table32_release_gives_crossings_and_strikes(table32_flow):
    # the thesis's release point: all outcomes are kept, none diverge at dt = 1e-4
    rng = np.random.default_rng(4)
    n = 24
    res = simulate_batch(
        table32_flow,
        PlateSpec(),
        np.tile([-0.01, 3.0, 0.0], (n, 1)),
        rng.uniform(0, 0.7, (n, 3)),
        rng.uniform(-90, 90, (n, 3)),
        dt=1e-4,
        t_end=1.0,
        plane_x=6.5,
        velocity_model="exact",
    )
    f = res.fractions()
    assert f["diverged"] == 0.0 and f["timeout"] == 0.0
    assert f["crossed"] > 0.0 and f["struck"] > 0.0
    c = res.crossed
    assert np.all(np.isfinite(res.y[c])) and np.all(np.isnan(res.y[~c]))
    assert np.all(np.abs(res.final_position[c, 0] - 6.5) < 1e-12)
    tr = simulate_trajectory(
        table32_flow,
        PlateSpec(),
        (-0.01, 3.0, 0.0),
        (0.1, 0.2, 0.3),
        (10, 20, 30),
        dt=1e-4,
        record_every=5,
        velocity_model="exact",
    )
    assert tr.outcome in ("crossed", "struck") and np.all(np.isfinite(tr.alpha))
