"""The tree sum that tabulates the fast field: multipole expansions against exact panel sums."""

import numpy as np
import pytest
import scipy.cluster.vq

from icecore.flow.fastfield import _tables, cluster_tree, multipole_coefficients
from icecore.flow.field import FieldTopology
from icecore.flow.kernels.tree import cluster_multipole_velocity
from icecore.flow.solver import solve_flow
from icecore.specs import FlowSpec, WingSpec

QUAD = np.array([[[0.0, 0.0, 0.0], [0.3, 0.0, 0.02], [0.35, 0.4, 0.0], [0.0, 0.5, -0.03]]])
FLAT = QUAD * np.array([1.0, 1.0, 0.0])


@pytest.mark.parametrize(
    "quad, sigma, mu", [(FLAT, 1.0, 0.0), (QUAD, 0.0, 1.0)], ids=["source", "doublet"]
)
def test_expansion_of_one_quad_converges_at_its_order(quad, sigma, mu):
    # the expansion about a point off the centroid: the source error falls as r^-3
    # relative to the field (monopole + dipole + quadrupole kept), the doublet's as r^-2
    # (dipole + quadrupole).  The source of a non-planar quad is the kernel's planar
    # approximation, whose far field departs at 1e-5 relative (next test).
    tables = FieldTopology.build(quad, 1, 0.0).tables(
        np.array([sigma]), np.array([mu]), np.zeros(3)
    )
    centre = quad[0].mean(axis=0) + np.array([0.01, -0.02, 0.03])
    coef = multipole_coefficients(quad, np.array([sigma]), np.array([mu]), centre)
    direction = np.array([0.48, -0.6, 0.64])
    errs = []
    for r in (2.0, 4.0, 8.0, 16.0):
        p = centre + r * direction
        exact = tables.velocity(p[None])[0]
        errs.append(
            np.linalg.norm(np.array(cluster_multipole_velocity(*p, centre, coef)) - exact)
            / np.linalg.norm(exact)
        )
    order = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(order > (2.7 if sigma else 1.7)), order
    assert errs[-1] < (1e-5 if sigma else 1e-3)


def test_source_expansion_of_a_non_planar_quad():
    tables = FieldTopology.build(QUAD, 1, 0.0).tables(np.array([1.0]), np.array([0.0]), np.zeros(3))
    centre = QUAD[0].mean(axis=0)
    coef = multipole_coefficients(QUAD, np.array([1.0]), np.array([0.0]), centre)
    for r in (4.0, 8.0, 16.0):
        p = centre + r * np.array([0.48, -0.6, 0.64])
        exact = tables.velocity(p[None])[0]
        err = np.linalg.norm(
            np.array(cluster_multipole_velocity(*p, centre, coef)) - exact
        ) / np.linalg.norm(exact)
        assert err < 1e-4  # measured 7e-5 .. 1e-5


def test_tree_sum_of_a_wing_is_within_a_tenth_of_the_fast_field_budget():
    sol = solve_flow(WingSpec(n_chord=48, n_span=6), FlowSpec())
    nb = sol.mesh.n_panels
    _, labels = scipy.cluster.vq.kmeans2(sol.mesh.centroids, 8, seed=0, minit="++")
    labels = np.unique(labels, return_inverse=True)[1].reshape(-1)
    body = _tables(sol, np.arange(sol.panels.n) < nb)
    rng = np.random.default_rng(1)
    pts = np.column_stack(
        [rng.uniform(-1, 7, 4000), rng.uniform(-1, 6, 4000), rng.uniform(-3, 3, 4000)]
    )
    pts = pts[~sol.inside(pts)]
    exact = body.velocity(pts)
    tree = cluster_tree(sol, labels)  # the default acceptance, 6 radii
    err = np.abs(tree.velocity(pts)[:, 0] - exact).max(axis=1) / sol.flow.speed
    assert err.max() < 1e-4  # the cells are flagged at 5e-4 U
    # with every cluster near, the tree is the exact sum itself
    np.testing.assert_allclose(
        cluster_tree(sol, labels, theta=1e9).velocity(pts)[:, 0], exact, atol=1e-10
    )


def test_several_strength_sets_in_one_tree_sum_are_each_its_own():
    """The unit solutions of a flow basis summed together (one geometry pass per exact
    near sum) equal each one summed alone, and add up to the flow's own sum."""
    from icecore.flow.basis import FlowBasis

    wing = WingSpec(n_chord=16, n_span=4)
    basis = FlowBasis.build(wing, FlowSpec())
    units = [basis.unit_solutions[k] for k in ("x", "z")]
    _, labels = scipy.cluster.vq.kmeans2(units[0].mesh.centroids, 6, seed=0, minit="++")
    labels = np.unique(labels, return_inverse=True)[1].reshape(-1)
    rng = np.random.default_rng(3)
    pts = np.column_stack(
        [rng.uniform(-0.5, 2, 2000), rng.uniform(0, 4, 2000), rng.uniform(-0.5, 0.5, 2000)]
    )
    pts = pts[~units[0].inside(pts)]
    both = cluster_tree(units, labels, theta=6.0).velocity(pts)
    assert both.shape == (len(pts), 2, 3)
    for k, unit in enumerate(units):
        alone = cluster_tree(unit, labels, theta=6.0).velocity(pts)[:, 0]
        np.testing.assert_allclose(both[:, k], alone, rtol=0, atol=1e-13)
    flow = FlowSpec(aoa_deg=7.0)
    c = basis.coefficients(flow)
    own = cluster_tree(basis.solution(flow), labels, theta=6.0).velocity(pts)[:, 0]
    np.testing.assert_allclose(c["x"] * both[:, 0] + c["z"] * both[:, 1], own, atol=1e-11)


def test_the_lane_sum_keeps_each_points_bits_and_the_point_by_point_sum():
    """The tabulation's tree sum takes LANES points together (one loop over the points per
    panel, vectorised, with series for small log and atan2 terms).  A point's value must
    not depend on the lanes it shares (partly filled blocks, near and far points in one
    block, another order), or tables would depend on how their points were batched; and
    it must be the point-by-point tree sum (libm's log and atan2) to rounding."""
    import numba

    from icecore.flow.basis import FlowBasis
    from icecore.flow.kernels.tabulate import LANES
    from icecore.flow.kernels.tree import tree_point_velocities

    @numba.njit
    def point_by_point(points, t, theta2, c0, c1):
        nk = t[5].shape[1]
        out = np.empty((points.shape[0], nk, 3))
        scratch = np.empty((t[0].shape[0], 5))
        acc_e = np.empty((nk, 3))
        acc_s = np.empty((nk, 3))
        for i in range(points.shape[0]):
            tree_point_velocities(
                points[i, 0], points[i, 1], points[i, 2], t[0], t[1], t[2], t[3], t[4],
                t[5], t[6], t[7], t[8], t[9], t[10], t[11], t[12], t[13], t[14], t[15],
                theta2, c0, c1, scratch, acc_e, acc_s, out[i],
            )  # fmt: skip
        return out

    basis = FlowBasis.build(WingSpec(n_chord=16, n_span=4), FlowSpec())
    units = [basis.unit_solutions[k] for k in ("x", "z")]
    _, labels = scipy.cluster.vq.kmeans2(units[0].mesh.centroids, 6, seed=0, minit="++")
    labels = np.unique(labels, return_inverse=True)[1].reshape(-1)
    tree = cluster_tree(units, labels, theta=3.0, structural=True)
    rng = np.random.default_rng(5)
    # next to the wing and out to 12 m: near and far clusters share blocks
    r = np.exp(rng.uniform(np.log(0.02), np.log(12.0), 3 * LANES + 7))
    d = rng.normal(size=(len(r), 3))
    pts = np.array([0.3, 1.5, 0.0]) + r[:, None] * d / np.linalg.norm(d, axis=1)[:, None]
    pts = np.ascontiguousarray(pts[~units[0].inside(pts)])
    order = rng.permutation(len(pts))
    for c0, c1 in ((0, tree.n), (2, 3)):
        every = tree.velocity(pts, c0, c1)
        for m in (1, LANES - 1, LANES + 1):
            np.testing.assert_array_equal(tree.velocity(pts[:m], c0, c1), every[:m])
        np.testing.assert_array_equal(tree.velocity(pts[order], c0, c1), every[order])
        want = point_by_point(pts, tree.args(), tree.theta**2, c0, c1)
        scale = np.abs(want).max(axis=(1, 2), keepdims=True)
        assert np.all(np.abs(every - want) <= 1e-14 * scale), np.abs(every - want).max()


def test_the_cluster_tiers_groups_add_up_to_the_tree_sum_to_the_bit():
    """At the tier's nodes and centres, the whole-body tree sum is served as the sum of
    its one-cluster groups (:class:`~icecore.flow.fastfield._TierSums`): it must be the
    tree's own sum to the last bit, or a lazily filled table would depend on which
    points were served so.  The points are a lattice of half the tier's spacing, as the
    finest whole-body level is: a quarter of them are tier points (all even indices on
    its nodes, all odd on its centres)."""
    from icecore.flow.fastfield import _lattice, _NodeStore, _tabulate_lattice, _TierSums

    sol = solve_flow(WingSpec(n_chord=16, n_span=4), FlowSpec(aoa_deg=7.0))
    _, labels = scipy.cluster.vq.kmeans2(sol.mesh.centroids, 6, seed=0, minit="++")
    labels = np.unique(labels, return_inverse=True)[1].reshape(-1)
    tree = cluster_tree([sol], labels, theta=6.0, structural=True)
    store = _NodeStore(sol.mesh.vertices.min(axis=0))
    h = 0.05
    lo, hi = np.array([-0.1, 1.0, -0.1]), np.array([0.3, 1.2, 0.1])
    lattice = _lattice(lo, hi, h, store.anchor)
    tags = [[("tree", "own", ("group", c, c + 1))] for c in range(tree.n)]
    for c, t in enumerate(tags):
        _tabulate_lattice([lattice], [h], lambda p, c=c: tree.velocity(p, c, c + 1), store, t)
    tier = _TierSums(store, tags, h, lattice)
    fine = _lattice(lo, hi, 0.5 * h, store.anchor)
    idx = fine[2] + np.stack(
        np.meshgrid(*[np.arange(n) for n in fine[1]], indexing="ij"), axis=-1
    ).reshape(-1, 3)
    pts = store.anchor + 0.5 * h * (idx + 0.0)
    served = tier.velocity(pts, tree)
    # every even point on a tier node; an odd one where its tier cell was checked (those
    # with a whole stencil: 1 .. n - 3 along each axis)
    _, n, i0 = lattice
    node = idx // 2 - i0
    even = np.all(idx % 2 == 0, axis=1) & np.all((node >= 0) & (node < n), axis=1)
    odd = np.all(idx % 2 == 1, axis=1) & np.all((node >= 1) & (node <= n - 3), axis=1)
    assert tier.served == (even | odd).sum() > 0
    np.testing.assert_array_equal(served, tree.velocity(pts))


def test_a_tree_sum_aided_by_the_tier_keeps_to_the_exact_sum_and_each_set_to_itself():
    """Near clusters' parts from the cluster tier's grids (:class:`~icecore.flow.fastfield.
    TierAid`), where a grid passes its check at its share of the budget: the sum keeps to
    the exact panel sum within the tree's own error plus the shares the clean grids carry;
    a tier with no clean cell gives the tree's sum to the bit; and a strength set's sum is
    the same evaluated alone or with another (a basis tabulates its unit solutions in any
    order)."""
    from icecore.flow.basis import FlowBasis
    from icecore.flow.fastfield import TierAid, _lattice, _NodeStore, _tabulate_lattice, tier_aid

    basis = FlowBasis.build(WingSpec(n_chord=16, n_span=4), FlowSpec())
    units = [basis.unit_solutions[k] for k in ("x", "z")]
    mesh = units[0].mesh
    _, labels = scipy.cluster.vq.kmeans2(mesh.centroids, 6, seed=0, minit="++")
    labels = np.unique(labels, return_inverse=True)[1].reshape(-1)
    lo, hi = np.array([-0.2, 1.0, -0.2]), np.array([1.2, 2.0, 0.2])
    h = 0.05
    limit = 5e-4 / len(np.unique(labels))  # a unit stream's budget, shared by the clusters

    def aided(sols):
        tree = cluster_tree(sols, labels, theta=6.0, structural=True)
        store = _NodeStore(mesh.vertices.min(axis=0))
        lattice = _lattice(lo, hi, h, store.anchor)
        groups = [
            _tabulate_lattice(
                [lattice],
                [h],
                lambda p, c=c: tree.velocity(p, c, c + 1),
                store,
                [(k, c) for k in range(len(sols))],
            )
            for c in range(tree.n)
        ]
        return tree, tier_aid(groups, limit)

    tree, aid = aided(units)
    rng = np.random.default_rng(5)
    pts = lo + rng.random((3000, 3)) * (hi - lo)
    pts = pts[~units[0].inside(pts)]
    got = tree.velocity(pts, aid=aid)
    plain = tree.velocity(pts)
    # the tier served some near clusters, and it is not the tree's sum there
    assert aid.clean.mean() > 0.3
    assert np.abs(got - plain).max() > 1e-9
    nb = mesh.n_panels
    for k, unit in enumerate(units):
        exact = _tables(unit, np.arange(unit.panels.n) < nb).velocity(pts)
        tree_err = np.abs(plain[:, k] - exact).max(axis=1)
        err = np.abs(got[:, k] - exact).max(axis=1)
        # each clean grid's centre error is within ``limit``; with every cluster clean the
        # shares add up to the unit budget
        assert np.all(err <= tree_err + len(np.unique(labels)) * limit), err.max()
    # no clean cell: the tree's own sum
    shut = TierAid(aid.origin, aid.h, aid.shape, aid.values, np.zeros_like(aid.clean))
    np.testing.assert_array_equal(tree.velocity(pts, aid=shut), plain)
    # a set alone: the same bits
    for k, unit in enumerate(units):
        tree1, aid1 = aided([unit])
        np.testing.assert_array_equal(tree1.velocity(pts, aid=aid1)[:, 0], got[:, k])


def test_expansion_of_linear_doublets_on_a_closed_body():
    # the field tables take each panel's doublet as linear (icecore.flow.field): the
    # expansion's dipole and second moment must count the linear part.  A sphere in a
    # uniform stream, one cluster: measured relative error 1.0e-3, 9e-5, 1.4e-4, 1.9e-4 at
    # 4, 8, 16, 32 radii (the floor: the edge filaments are constant along each edge, so
    # the discrete vorticity is solenoidal to a part in 1e4); with constant moments 1.7e-3
    # at every distance, the linear part's dipole left out
    from icecore.geometry import bodies

    sphere = bodies.sphere(1.0, n_theta=12, n_phi=24)
    sol = solve_flow(sphere, FlowSpec(aoa_deg=0.0))
    nb = sphere.n_panels
    sigma, mu = sol.strengths
    body = _tables(sol, np.arange(sol.panels.n) < nb)
    grad = sol.field_topology().mu_gradient(mu)[:nb]
    centre = np.array([0.05, -0.02, 0.03])
    args = (sphere.corners, sigma[:nb], mu[:nb], centre)
    linear = multipole_coefficients(*args, grad, sphere.centroids)
    constant = multipole_coefficients(*args)
    for r in (8.0, 16.0, 32.0):
        p = centre + r * np.array([0.48, -0.6, 0.64])
        exact = body.velocity(p[None])[0]
        err = [
            np.linalg.norm(np.array(cluster_multipole_velocity(*p, centre, c)) - exact)
            / np.linalg.norm(exact)
            for c in (linear, constant)
        ]
        assert err[0] < 3e-4 and err[1] > 5.0 * err[0], err


def test_a_cells_set_is_the_fewest_groups_the_budget_cannot_hold():
    """:func:`complements` on made-up errors: in a cell where one group's error is the
    whole budget and nine others have 0.15 of it each, the others' sum fits the budget
    only without the largest of them, so the set is that group and three of the nine
    (six times 0.15 fits, seven do not); an equal share (0.1 each) would flag all ten.
    A cell whose groups' errors all sit far below the budget sums none; a neighbour's
    error counts as the cell's own; the tables' values are every group's summed."""
    from icecore.flow.fastfield import Grids, complements

    g, shape = 10, np.array([4, 4, 4])
    nn, nc = 64, 27
    rng = np.random.default_rng(0)
    values = rng.normal(size=(g * nn, 3))
    grids = Grids(
        np.zeros((g, 3)), np.ones(g), np.tile(shape, (g, 1)),
        np.arange(g) * nn, np.arange(g) * nc, values, np.zeros(g * nc, np.uint8),
    )  # fmt: skip
    limit = 1.0
    err = np.full((g, nc, 3), 1e-6)
    hot = np.ravel_multi_index((1, 1, 1), (3, 3, 3))
    err[0, hot, 2] = -1.0
    err[1:, hot, 0] = 0.15 + 1e-4 * np.arange(9)  # 0.15 each, in a strict order
    comp = complements(grids, err.reshape(-1, 3), limit)

    def members(cell):
        s = comp.cell_set[cell]
        return set(comp.members[comp.mem_off[s] : comp.mem_off[s + 1]].tolist())

    assert members(hot) == {0, 9, 8, 7}
    # (1, 1, 1)'s neighbours see its errors; the far corner (0, 0, 0) sees none of them
    assert members(np.ravel_multi_index((1, 1, 2), (3, 3, 3))) == {0, 9, 8, 7}
    far = np.ravel_multi_index((2, 2, 0), (3, 3, 3))
    assert members(far) == set()
    assert np.array_equal(comp.values, values.reshape(g, nn, 3).sum(axis=0))


def test_the_unit_wakes_summed_together_equal_their_own_sums_to_the_bit():
    """A basis's unit solutions share their wake's geometry (only the strengths differ):
    the tabulation sums the wakes once for all of them, and each one's velocity is its own
    exact sum's to the bit; wakes of different geometry are summed one by one."""
    from icecore.flow.basis import FlowBasis
    from icecore.flow.fastfield.tree import wake_sums

    basis = FlowBasis.build(WingSpec(n_chord=12, n_span=4), FlowSpec())
    sols = [basis.unit_solutions[k] for k in basis.keys]
    wakes = [_tables(s, np.arange(s.panels.n) >= s.mesh.n_panels) for s in sols]
    assert len(wakes) >= 2 and all(np.count_nonzero(w.gamma) for w in wakes)
    pts = np.random.default_rng(5).uniform([-0.5, -3.0, -1.0], [8.0, 3.0, 1.0], (500, 3))
    own = np.stack([w.velocity(pts) for w in wakes], axis=1)
    assert np.array_equal(wake_sums(wakes)(pts), own)
    other = solve_flow(WingSpec(n_chord=10, n_span=3), FlowSpec(), basis=False)
    mixed = [wakes[0], _tables(other, np.arange(other.panels.n) >= other.mesh.n_panels)]
    assert np.array_equal(wake_sums(mixed)(pts), np.stack([w.velocity(pts) for w in mixed], axis=1))
