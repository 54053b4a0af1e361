"""Panel influence kernels: signs, limits and velocity = gradient of potential."""

import numpy as np
import pytest

from icecore.flow.kernels import influence as K
from icecore.flow.kernels.velocity import solid_angle_sum

# A planar, non-rectangular quad, counter-clockwise about +z.
QUAD = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.2, 0.8, 0.0], [0.1, 1.0, 0.0]])
NORMAL = np.array([0.0, 0.0, 1.0])
CENTROID = QUAD.mean(axis=0)


def _tilted(seed):
    """The same quad rotated and moved arbitrarily (the kernels must not assume z-planes)."""
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    shift = rng.normal(size=3)
    return QUAD @ q.T + shift, NORMAL @ q.T, CENTROID @ q.T + shift


def test_signs_and_jumps():
    # docs/physics.md section 2: source potential negative; doublet -> -1/2 above, +1/2 below.
    s_up, d_up = K.quad_potentials(0.5, 0.5, 1e-9, QUAD, CENTROID, NORMAL)
    s_dn, d_dn = K.quad_potentials(0.5, 0.5, -1e-9, QUAD, CENTROID, NORMAL)
    assert s_up < 0 and s_dn < 0
    assert d_up == pytest.approx(-0.5, abs=1e-8)
    assert d_dn == pytest.approx(0.5, abs=1e-8)
    # source normal velocity jumps by the strength: +1/2 above, -1/2 below
    assert K.quad_velocities(0.5, 0.5, 1e-9, QUAD, NORMAL, 0.0)[2] == pytest.approx(0.5, abs=1e-8)
    assert K.quad_velocities(0.5, 0.5, -1e-9, QUAD, NORMAL, 0.0)[2] == pytest.approx(-0.5, abs=1e-8)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_velocity_is_gradient_of_potential(seed):
    # Central differences with h = 1e-5 have truncation ~h^2 and round-off ~1e-16/h:
    # agreement to 1e-7 absolute on O(0.1) values.
    corners, normal, centroid = _tilted(seed)
    rng = np.random.default_rng(10 + seed)
    pts = centroid + rng.normal(scale=0.7, size=(20, 3))
    h = 1e-5
    for p in pts:
        v = np.array(K.quad_velocities(*p, corners, normal, 0.0))
        grad = np.zeros((2, 3))
        for a in range(3):
            e = np.zeros(3)
            e[a] = h
            grad[:, a] = (
                np.array(K.quad_potentials(*(p + e), corners, centroid, normal))
                - np.array(K.quad_potentials(*(p - e), corners, centroid, normal))
            ) / (2 * h)
        np.testing.assert_allclose(v[:3], grad[0], atol=1e-7)
        np.testing.assert_allclose(v[3:], grad[1], atol=1e-7)
        # far-field forms are the gradients of their own potentials too
        vf = np.array(K.point_panel_velocities(*p, centroid, normal, 0.9))
        gf = np.zeros((2, 3))
        for a in range(3):
            e = np.zeros(3)
            e[a] = h
            gf[:, a] = (
                np.array(K.point_panel_potentials(*(p + e), centroid, normal, 0.9))
                - np.array(K.point_panel_potentials(*(p - e), centroid, normal, 0.9))
            ) / (2 * h)
        np.testing.assert_allclose(vf, gf.ravel(), atol=1e-6)


def test_far_field_matches_exact_at_distance():
    # docs/physics.md section 2: at 10 panel sizes the point source/doublet error is ~0.2%.
    size = np.linalg.norm(QUAD[2] - QUAD[0])
    area = 0.5 * np.linalg.norm(np.cross(QUAD[2] - QUAD[0], QUAD[3] - QUAD[1]))
    for direction in ([1, 0, 1], [0, 1, 0.2], [0, 0, 1]):
        d = np.asarray(direction, float)
        p = CENTROID + 10 * size * d / np.linalg.norm(d)
        exact = np.array(K.quad_velocities(*p, QUAD, NORMAL, 0.0))
        far = np.array(K.point_panel_velocities(*p, CENTROID, NORMAL, area))
        assert np.linalg.norm(far[:3] - exact[:3]) <= 5e-3 * np.linalg.norm(exact[:3])
        assert np.linalg.norm(far[3:] - exact[3:]) <= 5e-3 * np.linalg.norm(exact[3:])


def test_finite_on_edges_and_vertices():
    pts = np.vstack([QUAD, 0.5 * (QUAD + np.roll(QUAD, -1, axis=0)), CENTROID[None]])
    for core in (0.0, 0.05):
        for p in pts:
            assert np.all(np.isfinite(K.quad_velocities(*p, QUAD, NORMAL, core)))
            assert np.all(np.isfinite(K.quad_potentials(*p, QUAD, CENTROID, NORMAL)))


def test_triangle_as_degenerate_quad():
    tri = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
    p = (0.2, 0.2, 1e-9)
    assert K.quad_potentials(*p, tri, tri.mean(0), NORMAL)[1] == pytest.approx(-0.5, abs=1e-8)


def test_solid_angle_closed_surface():
    from icecore.geometry import bodies

    m = bodies.sphere(1.0, 8, 16)
    inside = solid_angle_sum(np.array([[0.0, 0.0, 0.0], [0.3, -0.2, 0.4]]), m.corners)
    outside = solid_angle_sum(np.array([[3.0, 0.0, 0.0], [0.0, 1.5, 0.0]]), m.corners)
    np.testing.assert_allclose(inside, 1.0, atol=1e-12)  # exact for a watertight mesh
    np.testing.assert_allclose(outside, 0.0, atol=1e-12)


def test_the_series_that_stand_in_for_log_and_atan2_are_exact_to_rounding():
    """Where an edge's log term or a panel's half-angle is small the tabulation's lane sums
    take its series (:data:`~icecore.flow.kernels.velocity.SERIES_BELOW`); against
    numpy's arctanh and arctan over the whole range they must be within two units in the
    last place (a series one term short is off by 6.7e-16 at the end of the range)."""
    from icecore.flow.kernels.velocity import SERIES_BELOW, atan_series, log_ratio_series

    x = np.linspace(0.0, SERIES_BELOW, 20001)[1:]
    got = np.array([log_ratio_series(v) for v in x])
    np.testing.assert_allclose(got, 2.0 * np.arctanh(x), rtol=4.5e-16, atol=0)  # 3.6e-16
    t = np.linspace(-SERIES_BELOW, SERIES_BELOW, 20000)
    got = np.array([atan_series(v) for v in t])
    np.testing.assert_allclose(got, np.arctan(t), rtol=4.5e-16, atol=0)  # 2.2e-16
