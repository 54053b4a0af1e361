"""Field velocity next to the wing: bounded and continuous down to 0.1 mm, and converging
to the potential flow where the pieces start (docs/physics.md section 3, "Near-surface
velocity")."""

import numpy as np
import pytest

from icecore.flow.field import FieldTopology
from icecore.flow.kernels.velocity import point_velocity
from icecore.flow.solver import solve_flow
from icecore.geometry import bodies
from icecore.montecarlo.runner import flow_for
from icecore.specs import FlowSpec, StudySpec, WingSpec
from icecore.validation import nose_probe_points

U = 113.0


@pytest.fixture(scope="module")
def table32():
    return flow_for(StudySpec())


def _offset_points(mesh, hs, keep):
    """Points hs off the panel centroids, vertices and edge midpoints picked by ``keep``."""
    nrm_v = np.zeros_like(mesh.vertices)
    for k in range(4):
        np.add.at(nrm_v, mesh.quads[:, k], mesh.normals)
    nrm_v /= np.linalg.norm(nrm_v, axis=1)[:, None]
    mids = 0.5 * (mesh.corners + np.roll(mesh.corners, -1, axis=1)).reshape(-1, 3)
    for base, normal in (
        (mesh.centroids, mesh.normals),
        (mesh.vertices, nrm_v),
        (mids, np.repeat(mesh.normals, 4, axis=0)),
    ):
        sel = keep(base)
        base, normal = base[sel], normal[sel]
        yield (base[:, None, :] + hs[None, :, None] * normal[:, None, :]).reshape(-1, 3), len(base)


def test_speed_bounded_and_continuous_near_edges_and_vertices(table32):
    # the nose around the release station (where the pieces fly) and the tip cap's edges
    hs = np.geomspace(1e-4, 0.05, 40)  # 0.1 mm to 5 cm off panels, vertices and edge midpoints
    keep = lambda p: ((p[:, 0] < 0.15) & (np.abs(p[:, 1] - 3.0) < 0.9)) | (p[:, 1] > 4.999)  # noqa: E731
    for pts, nb in _offset_points(table32.mesh, hs, keep):
        speed = np.linalg.norm(table32.velocity(pts), axis=1).reshape(nb, len(hs))
        # the potential-flow peak of a NACA 0012 at 5 deg is ~1.8 U (2D Cp_min ~ -2.3); the
        # core keeps edges and vertices from adding spikes above it (measured 1.80 U)
        assert speed.max() < 2.0 * U
        # continuity: neighbouring offsets (12 % apart in h) differ by < 0.1 U (measured
        # 0.056 U, where h passes the sub-millimetre core of the nose edges)
        assert np.abs(np.diff(speed, axis=1)).max() < 0.1 * U


def test_bare_kernel_finite_on_vertices_and_edges(table32):
    # without the core the field is singular on edges, but a point exactly on an edge or
    # vertex still gets a finite value
    assert np.all(np.isfinite(table32.velocity(table32.mesh.vertices, core_ratio=0.0)))


def test_edge_kernel_equals_panel_sum():
    # the edge/vertex tables of constant doublets regroup the panel sum's terms: equal to
    # round-off with no core
    sol = solve_flow(WingSpec.thesis_mesh(), FlowSpec())
    rng = np.random.default_rng(0)
    pts = np.column_stack(
        [rng.uniform(-1, 7, 500), rng.uniform(-1, 6, 500), rng.uniform(-2, 2, 500)]
    )
    p = sol.panels
    sigma, mu = sol.strengths
    ref = np.array(
        [
            point_velocity(
                *x,
                p.corners,
                p.centroids,
                p.normals,
                p.areas,
                p.sizes,
                sigma,
                mu,
                0.0,
                0.0,
                sol.qinf,
            )
            for x in pts
        ]
    )
    constant = FieldTopology.build(p.corners, sol.mesh.n_panels, 0.0).tables(sigma, mu, sol.qinf)
    np.testing.assert_allclose(constant.velocity(pts), ref, atol=1e-9)


def _sphere_velocity(points, radius=1.0):
    """Potential flow of U along +x past a sphere at the origin, outside it (Lamb, Sec. 92)."""
    r = np.linalg.norm(points, axis=1)[:, None]
    x = points[:, :1]
    return U * (
        np.array([1.0, 0.0, 0.0]) * (1.0 + radius**3 / (2.0 * r**3))
        - 1.5 * radius**3 * x * points / r**5
    )


def test_linear_doublets_converge_next_to_a_sphere():
    # a hundredth of the radius off a sphere, nearer than a panel's width (h = 0.05-0.2 R):
    # the field of the solved mesh against the closed form, with the linear doublets of
    # the field tables and with constant ones on the same solution.  Measured RMS error
    # 0.053, 0.020, 0.0062 U (linear) against 0.23, 0.19, 0.13 U (constant)
    rng = np.random.default_rng(1)
    dirs = rng.normal(size=(400, 3))
    pts = 1.01 * dirs / np.linalg.norm(dirs, axis=1)[:, None]
    exact = _sphere_velocity(pts)
    lin, const = [], []
    for n_theta in (12, 24, 48):
        sphere = bodies.sphere(1.0, n_theta=n_theta, n_phi=2 * n_theta)
        sol = solve_flow(sphere, FlowSpec(aoa_deg=0.0))
        sigma, mu = sol.strengths
        constant = FieldTopology.build(sol.panels.corners, sphere.n_panels, sol.flow.core_ratio)
        err = lambda v: np.sqrt(np.mean(np.sum((v - exact) ** 2, axis=1))) / U  # noqa: E731
        lin.append(err(sol.velocity(pts)))
        const.append(err(constant.tables(sigma, mu, sol.qinf).velocity(pts)))
    order = np.log2(np.array(lin[:-1]) / np.array(lin[1:]))
    # observed order in the panel size (measured 1.39 and 1.69): converging, where the
    # constant doublets' error falls at order 0.3 and 0.6 (their edges are seen one by one)
    assert order.min() > 1.2, order
    assert all(v < c for c, v in zip(const, lin)), (const, lin)


@pytest.fixture(scope="module")
def nose_errors():
    """Max and RMS |V - V_ref| / U at the 44 probe points 5 mm - 10 cm from the nose, for
    n_chord = 48, 80, 112 (6 spanwise panels, default core), against the bare kernel on
    192 x 6 panels."""
    flow = FlowSpec()
    pts = nose_probe_points(WingSpec())
    ref = solve_flow(WingSpec(n_chord=192), flow.model_copy(update={"core_ratio": 0.0})).velocity(
        pts, core_ratio=0.0
    )
    out = {}
    for nc in (48, 80, 112):
        e = np.linalg.norm(solve_flow(WingSpec(n_chord=nc), flow).velocity(pts) - ref, axis=1) / U
        out[nc] = (e.max(), np.sqrt(np.mean(e**2)))
    e = np.linalg.norm(solve_flow(WingSpec.thesis_mesh(), flow).velocity(pts) - ref, axis=1) / U
    out["thesis"] = (e.max(), np.sqrt(np.mean(e**2)))
    return out


def test_near_nose_velocity_converges_with_order(nose_errors):
    e = nose_errors
    rms = [e[n][1] for n in (48, 80, 112)]
    assert rms[0] > rms[1] > rms[2]
    # observed order in the chordwise spacing (measured 2.8 and 3.0): the core shrinks
    # with the mesh, so the regularised field converges to the potential flow
    order = [
        np.log(rms[i] / rms[i + 1]) / np.log(n2 / n1)
        for i, (n1, n2) in enumerate([(48, 80), (80, 112)])
    ]
    assert min(order) > 1.5, order
    # the default mesh (112 x 6): within 1 % U everywhere 5 mm - 10 cm from the nose (measured 0.45 %)
    assert e[112][0] < 0.01


def test_thesis_mesh_is_not_converged_at_the_nose(nose_errors):
    # the 18 x 5 mesh does not resolve a 1.6 cm nose: tens of per cent of U (measured 35 %)
    assert nose_errors["thesis"][0] > 0.1
