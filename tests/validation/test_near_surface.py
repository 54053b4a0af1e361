"""Field velocity near the Table 3.2 wing: bounded and continuous (PHYSICS.md 3, near-surface)."""
import numpy as np
import pytest

from icecore.flow import kernels
from icecore.flow.solver import solve_flow
from icecore.specs import FlowSpec, WingSpec


@pytest.fixture(scope="module")
def table32():
    return solve_flow(WingSpec(), FlowSpec())


def _offset_points(mesh, hs):
    nrm_v = np.zeros_like(mesh.vertices)
    for k in range(4):
        np.add.at(nrm_v, mesh.quads[:, k], mesh.normals)
    nrm_v /= np.linalg.norm(nrm_v, axis=1)[:, None]
    mids = 0.5 * (mesh.corners + np.roll(mesh.corners, -1, axis=1)).reshape(-1, 3)
    for base, normal in ((mesh.centroids, mesh.normals), (mesh.vertices, nrm_v), (mids, np.repeat(mesh.normals, 4, axis=0))):
        yield (base[:, None, :] + hs[None, :, None] * normal[:, None, :]).reshape(-1, 3), len(base)


def test_speed_bounded_and_continuous_near_surface(table32):
    hs = np.geomspace(1e-4, 0.05, 40)  # 0.1 mm to 5 cm off panels, vertices and edge midpoints
    for pts, nb in _offset_points(table32.mesh, hs):
        speed = np.linalg.norm(table32.velocity(pts), axis=1).reshape(nb, len(hs))
        # potential flow about a 12 % section peaks near 1.3 U; the core keeps edges and
        # vertices from adding spikes: a few U at most (measured 1.16 U)
        assert speed.max() < 2.0 * 113.0
        # continuity: neighbouring offsets (12 % apart in h) differ by < 2 % of U (measured 1.2 m/s)
        assert np.abs(np.diff(speed, axis=1)).max() < 0.02 * 113.0


def test_bare_kernel_finite_on_vertices_and_edges(table32):
    # without the core the field is singular on edges (~10^2 U at 0.1 mm, measured), but a
    # point exactly on an edge or vertex still gets a finite value
    assert np.all(np.isfinite(table32.velocity(table32.mesh.vertices, core_ratio=0.0)))


def test_edge_kernel_equals_panel_sum(table32):
    # the edge/vertex tables regroup the same terms: equal to round-off with no core
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(-1, 7, 500), rng.uniform(-1, 6, 500), rng.uniform(-2, 2, 500)])
    p = table32.panels
    sigma, mu = table32.strengths
    ref = np.array([kernels.point_velocity(*x, p.corners, p.centroids, p.normals, p.areas, p.sizes, sigma, mu, 0.0, 0.0, table32.qinf) for x in pts])
    np.testing.assert_allclose(table32.velocity(pts, core_ratio=0.0), ref, atol=1e-9)
