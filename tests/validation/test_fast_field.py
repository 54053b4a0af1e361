"""The fast field's error contract: |V_fast - V_exact| <= tol U outside the contact margin."""

import dataclasses

import numpy as np
import pytest
from panel_points import near_wake_points, off_panel_points, served_flags

from icecore.flow.fastfield import UPSTREAM_REACH, release_levels
from icecore.flow.kernels.tables import PENDING
from icecore.flow.solver import solve_flow
from icecore.montecarlo.runner import flow_for, fly_pieces
from icecore.montecarlo.sampling import field_region
from icecore.specs import FlowSpec, ShedSpec, StudySpec, WingSpec

TOL = 1e-3
CASES = [
    ("table 3.2", None, FlowSpec()),  # the default mesh, tabulated for the default release station
    (
        "swept tapered a=13",
        WingSpec(sweep_deg=30.0, taper=0.6, n_chord=16, n_span=6, chord_spacing="cosine"),
        FlowSpec(aoa_deg=13.0),
    ),
    (
        "mirrored dihedral a=0",
        WingSpec(
            span=3.0,
            mirror=True,
            dihedral_deg=5.0,
            twist_deg=-3.0,
            n_chord=14,
            n_span=4,
            chord_spacing="cosine",
        ),
        FlowSpec(aoa_deg=0.0),
    ),
]


@pytest.mark.parametrize("name, wing, flow", CASES, ids=[c[0] for c in CASES])
def test_error_contract(name, wing, flow):
    if wing is None:
        sol = flow_for(StudySpec())
        fast = sol.fast_field(plane_x=6.5, tol=TOL, y_range=StudySpec().release_y_range)
    else:
        sol = solve_flow(wing, flow)
        fast = sol.fast_field(plane_x=6.5, tol=TOL)
    rng = np.random.default_rng(42)
    g = fast.grid
    lo, hi = g.origin[-1], g.origin[-1] + g.h[-1] * (g.shape[-1] - 1)
    far = lo + (hi - lo) * rng.random((30000, 3))
    # the grid holds the wake too: next to its trailing lines as well
    wake = near_wake_points(fast.wake, rng, 5000)
    wake = wake[np.all((wake > lo) & (wake < hi), axis=1)]
    pts = np.vstack([far, off_panel_points(sol.mesh, rng, 5000), wake])
    pts = pts[~sol.inside(pts)]
    err = np.abs(fast.velocity(pts) - sol.velocity(pts)).max(axis=1) / flow.speed
    assert err.max() <= TOL, f"{name}: max error {err.max():.2e} U"
    # and the grid really serves most of the flight domain (else it would not be fast),
    # the wake's table too (a cell flagged 2 sums only the wake exactly): the whole table
    fast.complete()
    coarse = served_flags(g, len(g.h) - 1)
    assert np.mean(coarse == 1) < 0.1 and np.mean(coarse != 0) < 0.2


def test_cached_and_invalidated_with_the_solution():
    # tabulated for one release station, as a study does: a quarter of the whole span's
    # nodes (4 s a table instead of 14 s), and caching does not depend on the table's size
    kw = dict(y_range=StudySpec().release_y_range)
    sol = solve_flow(WingSpec(n_chord=10, n_span=3, chord_spacing="cosine"), FlowSpec())
    assert sol.fast_field(6.5, **kw) is sol.fast_field(6.5, **kw)
    other = solve_flow(
        WingSpec(n_chord=10, n_span=3, chord_spacing="cosine"), FlowSpec(aoa_deg=2.0)
    )
    assert other.fast_field(6.5, **kw) is not sol.fast_field(
        6.5, **kw
    )  # a new solution builds its own
    assert (
        sol.fast_field(6.5, **kw).info["setup_s"] < 30
    )  # set-up time is reported (benchmarked in bench/)


def test_a_solution_tabulated_on_its_own_pickles_with_its_tables():
    """A flow without a basis (the free-stream wake) keeps its tables' lattice values on
    itself; it must still pickle, as a Dask scatter sends it, and the copy serves the same
    table and the same values for another release station without evaluating them again."""
    import pickle

    wing = WingSpec(n_chord=10, n_span=3, chord_spacing="cosine")
    sol = solve_flow(wing, FlowSpec(wake_direction="freestream"))
    first = sol.fast_field(6.5, y_range=(2.5, 2.5)).complete()
    assert first.info["basis"] is None and first.evaluated > 0
    copy = pickle.loads(pickle.dumps(sol))
    same = copy.fast_field(6.5, y_range=(2.5, 2.5)).complete()
    assert np.array_equal(same.grid.values, first.grid.values) and same.evaluated == 0
    again = copy.fast_field(6.5, y_range=(2.55, 2.55)).complete()
    assert 0 < again.evaluated < 0.5 * first.evaluated


def test_a_basis_combined_solution_pickles_with_its_basis():
    """A flow combined from a basis (the chordwise wake, the default) takes the basis's
    strengths along when pickled, as a Dask scatter sends it: the copy combines its fast
    field from the basis too, so its values (and a study's footprints) equal the
    original's to the bit.  Tabulated on its own it differed at rounding, and by flags."""
    import pickle

    spec = StudySpec(wing=WingSpec(n_chord=10, n_span=3, chord_spacing="cosine"), n_trajectories=4)
    sol = solve_flow(spec.wing, spec.flow)
    assert sol.solver_info["from_basis"]
    region = field_region(spec)
    first = sol.fast_field(spec.plane_x, **region)
    copy = pickle.loads(pickle.dumps(sol))
    same = copy.fast_field(spec.plane_x, **region)
    assert same.info["basis"] == first.info["basis"] is not None
    pts = np.column_stack(
        [np.linspace(-0.3, 6.0, 64), np.full(64, 1.5), np.linspace(-0.2, 0.2, 64)]
    )
    assert np.array_equal(same.velocity(pts), first.velocity(pts))
    a = fly_pieces(spec, 0, 4, flow=sol)[1]
    b = fly_pieces(spec, 0, 4, flow=copy)[1]
    assert np.array_equal(a.final_state, b.final_state)


def test_a_study_flies_the_table_it_was_given():
    """The table a study builds first is the one its chunks fly (one table per flow, not
    one per chunk): a wing's tables do not depend on the release points the trajectory
    call passes along, so they share one cache key."""
    spec = StudySpec(wing=WingSpec(n_chord=10, n_span=3, chord_spacing="cosine"), n_trajectories=8)
    sol = flow_for(spec)
    table = sol.fast_field(spec.plane_x, **field_region(spec))
    fly_pieces(spec, 0, 4, flow=sol)
    fly_pieces(spec, 4, 8, flow=sol)
    assert list(sol.cache.fast.values()) == [table]
    # and it has release grids along the leading edge the pieces leave
    assert table.info["release_nodes"] > 0


@pytest.mark.parametrize(
    "wing, shed",
    [
        (WingSpec(n_chord=40, n_span=4), ShedSpec()),
        # a swept, tapered wing: the lattice follows the swept edge
        (WingSpec(n_chord=40, n_span=4, sweep_deg=30.0, taper=0.6), ShedSpec(span_y=2.0)),
    ],
    ids=["straight", "swept tapered"],
)
def test_release_grids_meet_the_contract_next_to_the_leading_edge(wing, shed):
    """Next to the leading edge the pieces leave, no lattice grid passes its check (their
    stencils reach into the wing); the release grids, fine across the edge and coarse
    along it, do.  At random points of their boxes outside the wing the contract holds,
    and they serve most points of the finest box, where the exact sum served all."""
    spec = StudySpec(wing=wing, shed=shed)
    sol = flow_for(spec)
    region = field_region(spec)
    fast = sol.fast_field(spec.plane_x, TOL, **region)
    plain = dataclasses.replace(fast, release=None, frames=None)
    rng = np.random.default_rng(7)
    levels = release_levels(region["release_line"])
    assert len(levels) == 2
    for lev, (o, b, n) in enumerate(levels):
        pts = o + (1.0 + rng.random((3000, 3)) * (n - 3)) @ b.T
        pts = pts[~sol.inside(pts)]
        err = np.abs(fast.velocity(pts) - sol.velocity(pts)).max(axis=1) / spec.flow.speed
        assert err.max() <= TOL, f"level {lev}: max error {err.max():.2e} U"
        if lev == 0:
            assert fast.tiers(pts)["release"] > 0.5
            assert plain.tiers(pts)["exact"] > 0.5


def test_a_swept_wings_near_levels_cover_its_release_station():
    """Tabulated for a study, a swept wing's levels next to it cover the part of the wing at
    the release station, not the whole wing's streamwise extent, and no level starts
    further upstream of the release than UPSTREAM_REACH chords.  The contract holds all
    the same in the whole box of the untrimmed plan, upstream of the cut too: points outside
    a trimmed level take a coarser one, another tier or the exact sum."""
    wing = WingSpec(sweep_deg=30.0, taper=0.6, n_chord=16, n_span=6, chord_spacing="cosine")
    spec = StudySpec(wing=wing, shed=ShedSpec(span_y=3.0))
    sol = flow_for(spec)
    region = field_region(spec)
    fast = sol.fast_field(spec.plane_x, TOL, **region)
    g = fast.grid
    line = region["release_line"]
    x_rel = min(p[0] for p in line.points)
    # the lattice snaps a box's corner down by up to two spacings
    assert np.all(g.origin[:, 0] >= x_rel - UPSTREAM_REACH * line.chord - 2.0 * g.h)
    near = sol.mesh.corners[..., 1].max(axis=1) >= 3.0
    near &= sol.mesh.corners[..., 1].min(axis=1) <= 3.0
    te = sol.mesh.corners[near][..., 0].max()
    top = g.origin[0] + g.h[0] * (g.shape[0] - 3)  # the finest level's last served point
    assert g.origin[0, 0] + g.h[0] < x_rel and top[0] > te  # the station's chord is in it
    # against the untrimmed levels: the whole wing and each level's margin either side
    chord = sol.mesh.info["mean_chord"]
    untrimmed = np.ptp(sol.mesh.vertices[:, 0]) + 2.0 * chord * np.array([0.15, 0.3, 1.2])
    assert np.all((g.shape[:-1, 0] - 1) * g.h[:-1] < 0.6 * untrimmed)
    rng = np.random.default_rng(11)
    # the untrimmed plan's coarse box: 1.5 chords ahead of the root
    lo = g.origin[-1].copy()
    lo[0] = sol.mesh.vertices[:, 0].min() - 1.5 * line.chord
    hi = g.origin[-1] + g.h[-1] * (g.shape[-1] - 1)
    band = (sol.mesh.centroids[:, 1] > 2.4) & (sol.mesh.centroids[:, 1] < 3.6)
    pts = np.vstack(
        [lo + (hi - lo) * rng.random((20000, 3)), off_panel_points(sol.mesh, rng, 4000, sel=band)]
    )
    pts = pts[~sol.inside(pts)]
    err = np.abs(fast.velocity(pts) - sol.velocity(pts)).max(axis=1) / spec.flow.speed
    assert err.max() <= TOL, f"max error {err.max():.2e} U"


def test_complement_tables_sum_fewer_groups_and_meet_the_contract():
    """Next to the wing a point reads the sum of every cluster group's grid and swaps the
    grids of its cell's set for their exact sums; the set is the fewest groups whose
    errors leave the others' sum within the budget.  That never sums more groups exactly
    than reading every group's grid at its share of the budget (on an aircraft, with many
    groups, it sums fewer: ``test_aircraft_fast_field.py``), and both meet the
    contract."""

    spec = StudySpec(wing=WingSpec(n_chord=16, n_span=4, chord_spacing="cosine"))
    sol = flow_for(spec)
    fast = sol.fast_field(plane_x=6.5, tol=TOL, y_range=spec.release_y_range)
    rng = np.random.default_rng(3)
    near = sol.mesh.centroids[:, 1] < 3.3
    pts = off_panel_points(sol.mesh, rng, 4000, sel=near & (sol.mesh.centroids[:, 1] > 2.7))
    pts = pts[~sol.inside(pts)]
    per_group = dataclasses.replace(fast, comp=None)
    sets, each = fast.tiers(pts), per_group.tiers(pts)
    assert each["exact"] > 0.2  # these points do reach the cluster tier
    assert sets["exact_edges_per_point"] <= each["exact_edges_per_point"], (sets, each)
    exact = sol.velocity(pts)
    for field in (fast, per_group):
        err = np.abs(field.velocity(pts) - exact).max(axis=1) / spec.flow.speed
        assert err.max() <= TOL, f"max error {err.max():.2e} U"


def test_tables_filled_where_the_pieces_read_them_fly_as_the_whole_tables():
    """Issue 19 item 3: the whole-body levels and the release grids are tabulated where the
    pieces read them.  A piece that reads a cell not filled yet stops there, the cells the stopped pieces ask
    for are filled, and they fly on from the step they stopped at.  Flown so on fresh
    tables, a study equals the same study on the whole tables bit for bit, paths
    included, on one thread and on two; and it fills only part of the tables."""
    spec = StudySpec(wing=WingSpec(n_chord=16, n_span=4, chord_spacing="cosine"), n_trajectories=40)
    region = field_region(spec)
    runs = []
    for threads, whole in ((1, False), (2, False), (2, True)):
        sol = solve_flow(spec.wing, spec.flow, basis=False)  # a store of its own each
        table = sol.fast_field(spec.plane_x, **region)
        if whole:
            table.complete()
        _, batch = fly_pieces(spec, 0, 40, flow=sol, threads=threads, paths=True, record_every=1)
        runs.append((batch, table))
    (a, lazy), (b, _), (c, whole) = runs
    assert len(np.unique(c.outcome)) >= 2  # some strike, some cross
    for x in (a, b):
        for name in ("outcome", "steps", "final_state", "path_length", "paths"):
            assert np.array_equal(getattr(x, name), getattr(c, name), equal_nan=True), name
    filled = np.mean(lazy.grid.flags != PENDING)
    assert 0.0 < filled < 0.5 and np.all(whole.grid.flags != PENDING)
    # the release grids next to the leading edge too: read by the first steps, filled
    # where read, and the whole of them when completed
    assert len(lazy.release.flags) and np.all(whole.release.flags != PENDING)
    assert 0.0 < np.mean(lazy.release.flags != PENDING) < 1.0
    assert np.mean(lazy.release.flags == 0) > 0.0
