"""The iterative panel solver (icecore.flow.linear) against the dense LU it replaces."""

import numpy as np
import pytest

import icecore as ic
from icecore.flow import linear
from icecore.flow.solution import PanelSet
from icecore.flow.solver import solve_flow, wake_panels
from icecore.geometry.mesh import PanelMesh
from icecore.geometry.wing import wing_mesh
from icecore.specs import FlowSpec, WingSpec

FLOW = FlowSpec(speed=1.0, aoa_deg=4.0)
AGREE = 1e-6  # the bar: max |mu_it - mu_d| / max |mu_d|


def _system(mesh, flow=FLOW):
    wake = PanelSet.from_corners(wake_panels(mesh, flow))
    te = mesh.trailing_edge
    none = np.empty(0, dtype=np.int64)
    up, lo = (te.upper, te.lower) if wake.n else (none, none)
    sigma = -(mesh.normals @ np.asarray(flow.freestream))
    return wake, up, lo, sigma


def _both(mesh, flow=FLOW):
    wake, up, lo, sigma = _system(mesh, flow)
    kw = dict(far_factor=flow.far_factor)
    mu_d, info_d = linear.solve_doublets(mesh, wake, up, lo, sigma, method="direct", **kw)
    mu_i, info_i = linear.solve_doublets(mesh, wake, up, lo, sigma, method="iterative", **kw)
    return mu_d, info_d, mu_i, info_i


def _rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def wing_beside_body(wing: WingSpec, offset=(2.0, 0.0, -2.5), **spheroid) -> PanelMesh:
    """A lifting wing and a spheroid away from it, as one mesh (the wing's panels first)."""
    w = wing_mesh(wing)
    s = ic.bodies.spheroid(**spheroid)
    te = w.trailing_edge
    cuts = []  # the trailing-edge vertex pairs, so the two sides stay apart in the stencil
    for u, lo in zip(te.upper, te.lower):
        eu = {frozenset((w.quads[u, k], w.quads[u, (k + 1) % 4])) for k in range(4)}
        el = {frozenset((w.quads[lo, k], w.quads[lo, (k + 1) % 4])) for k in range(4)}
        cuts += [tuple(e) for e in eu & el]
    return PanelMesh.from_quads(
        np.vstack([w.vertices, s.vertices + np.asarray(offset)]),
        np.vstack([w.quads, s.quads + len(w.vertices)]),
        trailing_edge=te,
        cut_edges=cuts,
        info=dict(w.info),
    )


@pytest.fixture(scope="module")
def sphere():
    return ic.bodies.sphere(n_theta=36, n_phi=72)  # 2,592 panels


@pytest.fixture(scope="module")
def sphere_flows(sphere):
    """The sphere solved both ways through solve_flow (FlowSpec.solver)."""
    flow = FlowSpec(speed=1.0, aoa_deg=0.0)
    return {m: solve_flow(sphere, flow.replace(solver=m)) for m in ("direct", "iterative")}


def test_sphere_iterative_equals_direct(sphere_flows):
    d, i = sphere_flows["direct"], sphere_flows["iterative"]
    assert _rel(i.mu, d.mu) < AGREE


def test_iterative_info(sphere):
    small = ic.bodies.sphere(n_theta=16, n_phi=32)
    mu_d, info_d, mu_i, info_i = _both(small)
    assert info_d["method"] == "direct" and info_i["method"] == "iterative"
    assert _rel(mu_i, mu_d) < AGREE
    assert info_i["residual"] < 1e-9 and 0 < info_i["iterations"] < 60
    # the iterative operator holds a sparse near field, not two N x N matrices
    assert info_i["matrix_bytes"] < info_d["matrix_bytes"]
    assert {"assemble_s", "solve_s", "peak_bytes"} <= set(info_i)


def test_lifting_wing_with_wake_iterative_equals_direct():
    mesh = wing_mesh(WingSpec(n_chord=64, n_span=12, mirror=True))
    mu_d, _, mu_i, info = _both(mesh)
    assert _rel(mu_i, mu_d) < AGREE, info


def test_wing_beside_a_body_iterative_equals_direct():
    mesh = wing_beside_body(WingSpec(n_chord=48, n_span=10), a=3.0, b=0.5, n_theta=20, n_phi=24)
    assert mesh.n_panels == 48 * 10 + 2 * 48 + 20 * 24
    mu_d, _, mu_i, info = _both(mesh)
    assert _rel(mu_i, mu_d) < AGREE, info


def test_fast_matvec_equals_dense_product():
    mesh = wing_beside_body(WingSpec(n_chord=40, n_span=8), a=3.0, b=0.5, n_theta=16, n_phi=20)
    flow = FLOW
    wake, up, lo, sigma = _system(mesh, flow)
    n = mesh.n_panels
    C, B = linear.dense_matrices(mesh, wake, up, lo, flow.far_factor)
    nf = linear.near_field(mesh, wake, up, lo, sigma, flow.far_factor)
    x = np.random.default_rng(3).normal(size=n)
    # the split reproduces every dense entry, far-field switch included: only round-off
    # (summation order) separates the products
    dense = C @ x
    assert np.abs(nf.matvec(x) - dense).max() <= 1e-12 * np.abs(C).sum(axis=1).max()
    rhs = -(B @ sigma)
    assert np.abs(nf.rhs() - rhs).max() <= 1e-12 * np.abs(B).sum(axis=1).max() * np.abs(sigma).max()
    # and the operator is sparse: the near field holds a part of the pairs only
    assert nf.dc.nnz < 0.8 * n * n


def test_several_right_hand_sides_each_meet_the_tolerance():
    """One GMRES for k columns (their block-diagonal system, each scaled to unit norm):
    every column equals its own direct solve, however different the columns' sizes."""
    mesh = wing_beside_body(WingSpec(n_chord=40, n_span=8), a=3.0, b=0.5, n_theta=16, n_phi=20)
    wake, up, lo, _ = _system(mesh)
    n = mesh.n_panels
    sigmas = np.stack(
        [-mesh.normals[:, 0], -1e-6 * mesh.normals[:, 2], np.zeros(n), mesh.centroids[:, 1]],
        axis=1,
    )
    kw = dict(far_factor=FLOW.far_factor)
    mu_d, _ = linear.solve_doublets_many(mesh, wake, up, lo, sigmas, method="direct", **kw)
    mu_i, info = linear.solve_doublets_many(mesh, wake, up, lo, sigmas, method="iterative", **kw)
    assert info["rhs"] == 4 and info["residual"] < 1e-10
    assert not mu_i[:, 2].any()
    for k in (0, 1, 3):
        assert _rel(mu_i[:, k], mu_d[:, k]) < AGREE, k


def test_sphere_cp_as_good_iteratively(sphere, sphere_flows):
    c = sphere.centroids
    cos_t = c[:, 0] / np.linalg.norm(c, axis=1)
    exact = 1.0 - 2.25 * (1.0 - cos_t**2)
    err = {m: np.abs(sol.cp - exact).max() for m, sol in sphere_flows.items()}
    assert err["direct"] < 0.02  # second-order panel error at 36 x 72
    assert abs(err["iterative"] - err["direct"]) < 1e-6


def test_auto_switch_and_bad_input():
    sphere = ic.bodies.sphere(n_theta=12, n_phi=24)
    wake, up, lo, sigma = _system(sphere)
    _, info = linear.solve_doublets(sphere, wake, up, lo, sigma, far_factor=10.0, max_dense=100)
    assert info["method"] == "iterative"
    _, info = linear.solve_doublets(sphere, wake, up, lo, sigma, far_factor=10.0)
    assert info["method"] == ("direct" if sphere.n_panels <= linear.MAX_DENSE else "iterative")
    with pytest.raises(ValueError, match="far_factor > 0"):
        linear.solve_doublets(sphere, wake, up, lo, sigma, far_factor=0.0, method="iterative")
    with pytest.raises(ValueError, match="sigma"):
        linear.solve_doublets(sphere, wake, up, lo, sigma[:-1], far_factor=10.0)
    with pytest.raises(ValueError, match="method"):
        linear.solve_doublets(sphere, wake, up, lo, sigma, far_factor=10.0, method="lu")


def test_flowspec_solver_round_trips():
    from icecore.specs import SpecError, dumps_toml, loads_toml

    f = FlowSpec(solver="iterative", solver_tol=1e-8)
    assert loads_toml(dumps_toml(f)) == f
    with pytest.raises(SpecError, match="solver"):
        FlowSpec(solver="lu")
