"""A fast field for every angle of attack from one tabulation per unit free stream (issue
19 item 1): with the chordwise wake the body's perturbation field is linear in the free
stream, so the grids of the flow basis's unit solutions, combined with a flow's weights,
are that flow's grids.  Checked against tables tabulated for the flow itself and against
the exact panel sum (the 1e-3 U contract) at alpha = -5, 0, 5 and 13 degrees."""

import numpy as np
import pytest
from panel_points import off_panel_points

from icecore.flow import fastfield
from icecore.flow.basis import clear_basis_cache
from icecore.flow.fastfield import _index_box
from icecore.flow.solver import solve_flow
from icecore.specs import FlowSpec, WingSpec

TOL = 1e-3
WING = WingSpec(n_chord=16, n_span=6, chord_spacing="cosine")
PLANE = 6.5
Y_RANGE = (2.5, 2.5)


def _contract_points(sol, fast, rng):
    g = fast.grid
    lo, hi = g.origin[-1], g.origin[-1] + g.h[-1] * (g.shape[-1] - 1)
    far = lo + (hi - lo) * rng.random((3000, 3))
    pts = np.vstack([far, off_panel_points(sol.mesh, rng, 1500)])
    return pts[~sol.inside(pts)]


@pytest.fixture(scope="module")
def tabulations():
    """Each angle's fast field, with the number of tabulations its build ran."""
    clear_basis_cache()
    calls = []
    real = fastfield.tabulation._tabulate

    def counting(*args):
        calls.append(1)
        return real(*args)

    fastfield.tabulation._tabulate = counting
    try:
        out = {}
        for aoa in (0.0, 5.0, 13.0, -5.0):
            n0 = len(calls)
            sol = solve_flow(WING, FlowSpec(aoa_deg=aoa))
            out[aoa] = (sol, sol.fast_field(PLANE, TOL, y_range=Y_RANGE), len(calls) - n0)
        return out
    finally:
        fastfield.tabulation._tabulate = real


def test_a_new_angle_tabulates_nothing(tabulations):
    # each group's grid (the whole-body levels are filled where points read them, once
    # per geometry: no flow tabulates them again)
    per_build = tabulations[0.0][1].info["clusters"]
    assert tabulations[0.0][2] == per_build  # alpha = 0: the x solution only
    assert tabulations[5.0][2] == per_build  # adds the z solution
    assert tabulations[13.0][2] == 0 and tabulations[-5.0][2] == 0
    assert set(tabulations[13.0][1].info["basis"]) == {"x", "z"}


@pytest.mark.parametrize("aoa", [-5.0, 0.0, 5.0, 13.0])
def test_combined_tables_are_the_flows_own_and_meet_the_contract(tabulations, aoa):
    sol, fast, _ = tabulations[aoa]
    own = solve_flow(WING, FlowSpec(aoa_deg=aoa), basis=False)
    direct = fastfield.build_fast_field(own, PLANE, TOL, y_range=Y_RANGE).complete()
    fast.complete()
    assert direct.info["basis"] is None
    U = sol.flow.speed
    # the same grids and centre errors up to round-off, so the same flags but for cells
    # whose error sits at the threshold; except where a node's tree sum took a near
    # cluster from the cluster tier (inside the tier's box, next to the wing): a grid is
    # clean there by its own solution's check, the unit streams' or the flow's, so the two
    # differ there by the tier's error, within its share of the budget
    g = fast.grid
    diff = np.abs(fast.grid.values - direct.grid.values).max(axis=1)
    lo = fast.cluster_grids.origin[0]
    hi = lo + fast.cluster_grids.h[0] * (fast.cluster_grids.shape[0] - 1)
    nodes = np.concatenate(
        [
            g.origin[lv] + g.h[lv] * _index_box(np.zeros(3, np.int64), g.shape[lv])
            for lv in range(len(g.h))
        ]
    )
    in_tier = np.all((nodes >= lo) & (nodes <= hi), axis=1)
    assert diff[~in_tier].max() <= 1e-12 * U
    assert diff[in_tier].max() <= 0.5 * TOL * U
    assert np.abs(fast.grid_wake - direct.grid_wake).max() <= 1e-12 * U
    assert np.mean(fast.grid.flags != direct.grid.flags) <= 1e-3
    assert np.mean(fast.cluster_grids.flags != direct.cluster_grids.flags) <= 1e-3
    pts = _contract_points(sol, fast, np.random.default_rng(int(aoa) + 20))
    err = np.abs(fast.velocity(pts) - sol.velocity(pts)).max(axis=1) / U
    assert err.max() <= TOL, f"alpha {aoa}: max error {err.max():.2e} U"


def test_another_release_station_reuses_the_tables_and_equals_a_fresh_build(tabulations):
    """Issue 19 item 3: a study released 0.1 m further out along the span evaluates only
    the lattice points the first station's tables do not hold, and its tables equal, to
    the last bit, those a process that never met the first station builds."""
    sol = tabulations[5.0][0]
    sol.fast_field(PLANE, TOL, y_range=Y_RANGE).complete()  # the first station's whole tables
    store = fastfield._basis_of(sol).cache.nodes
    n0 = store.evaluated
    near = sol.fast_field(PLANE, TOL, y_range=(2.6, 2.6)).complete()
    added = store.evaluated - n0
    clear_basis_cache()
    fresh_sol = solve_flow(WING, FlowSpec(aoa_deg=5.0))
    fresh = fresh_sol.fast_field(PLANE, TOL, y_range=(2.6, 2.6)).complete()
    first = fastfield._basis_of(fresh_sol).cache.nodes.evaluated
    # the stations' levels are 0.8 chord wide or more along the span: a 0.1 chord step
    # leaves most of them shared (measured: 8 % of a fresh build's points), but for the
    # finest, whose tree sums take near clusters from the cluster tier, whose box follows
    # the stations: it is the new station's own
    fresh_store = fastfield._basis_of(fresh_sol).cache.nodes
    own = sum(  # the points of one of its fields (they are evaluated together)
        int(b.done.sum())
        for (tag, _, _), family in fresh_store.families.items()
        if tag[0][1:2] == ("tier",) and tag[1:] == ("x", "body+wake")
        for b in family
    )
    assert 0 < own < 0.5 * first
    assert 0 < added < 0.2 * first + own
    for a, b in [(near.grid, fresh.grid), (near.cluster_grids, fresh.cluster_grids)]:
        assert np.array_equal(a.origin, b.origin) and np.array_equal(a.shape, b.shape)
        assert np.array_equal(a.values, b.values) and np.array_equal(a.flags, b.flags)
    assert np.array_equal(near.grid_wake, fresh.grid_wake)
