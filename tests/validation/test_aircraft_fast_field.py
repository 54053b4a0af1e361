"""The fast field on a whole aircraft (issue 17 item 6): its 1e-3 U contract holds outside
the contact margin of every component, next to the nacelle lip, inside the intake duct and
beside the fuselage, and a study flown with it has the exact field's outcomes.

A small aircraft (a 24 x 5 wing, a slim fuselage, a nacelle behind the shed station) keeps
the set-up to seconds; the reference is the exact panel sum (:meth:`FlowSolution.velocity`).
"""

import dataclasses

import numpy as np
import pytest
from panel_points import near_wake_points, off_panel_points, served_flags

import icecore as ic
from icecore.flow.basis import clear_basis_cache
from icecore.flow.solver import solve_flow
from icecore.montecarlo.runner import fly_pieces
from icecore.montecarlo.sampling import field_region

TOL = 1e-3


SPEC = ic.StudySpec(aircraft=ic.AircraftSpec.small_wing_body(), n_trajectories=24)


@pytest.fixture(scope="module")
def sol():
    # a basis of its own, so the first tables' count of evaluated points is a fresh build's
    clear_basis_cache()
    return solve_flow(SPEC.aircraft, SPEC.flow)


@pytest.fixture(scope="module")
def fast(sol):
    return sol.fast_field(SPEC.plane_x, **field_region(SPEC))


def test_contract_next_to_every_component(sol, fast):
    mesh = sol.mesh
    rng = np.random.default_rng(7)
    g = fast.grid
    lo, hi = g.origin[-1], g.origin[-1] + g.h[-1] * (g.shape[-1] - 1)
    groups = {"corridor": lo + (hi - lo) * rng.random((3000, 3))}
    for k, name in enumerate(mesh.component_names):
        groups[name] = off_panel_points(mesh, rng, 1000, h_max=0.1, sel=mesh.component == k)
    near = near_wake_points(fast.wake, rng, 2000)
    groups["wakes"] = near[np.all((near > lo) & (near < hi), axis=1)]
    # the intake: points on the nacelle's axis band between the highlight and the fan face
    nac = SPEC.aircraft.components[2]
    x = nac.position[0] + rng.uniform(0.0, nac.fan_depth, 800)
    r = 0.9 * nac.fan_radius * np.sqrt(rng.random(800))
    phi = rng.uniform(0, 2 * np.pi, 800)
    groups["intake duct"] = np.column_stack(
        [x, nac.position[1] + r * np.cos(phi), nac.position[2] + r * np.sin(phi)]
    )
    for name, pts in groups.items():
        pts = pts[~sol.inside(pts)]
        err = np.abs(fast.velocity(pts) - sol.velocity(pts)).max(axis=1) / sol.flow.speed
        assert err.max() <= TOL, f"{name}: max error {err.max():.2e} U at {len(pts)} points"
    # and the grids serve most of the corridor (else the field would not be fast)
    fast.complete()
    assert np.mean(served_flags(g, len(g.h) - 1) == 1) < 0.1


def test_fast_and_exact_fly_the_same_pieces(sol):
    _, fast = fly_pieces(SPEC, 0, SPEC.n_trajectories, flow=sol)
    _, exact = fly_pieces(SPEC.replace(velocity_model="exact"), 0, SPEC.n_trajectories, flow=sol)
    assert np.array_equal(fast.outcome, exact.outcome)
    # the outcomes are mixed (some strike, some are ingested or cross), so this tests events
    assert len(np.unique(exact.outcome)) >= 2
    d = np.linalg.norm(fast.final_position - exact.final_position, axis=1)
    assert np.median(d) < 1e-3, f"median end-point difference {np.median(d) * 1e3:.2f} mm"


def test_every_station_of_the_surface_reads_one_field(sol, fast):
    """A new shed station, or a shed line, on the same surface reads the first study's
    fast field (its tables are filled where the new pieces go, not built again), and the
    field meets the contract next to the new stations and flies their pieces as the exact
    field does."""
    wing = SPEC.aircraft.components[0].wing
    root = 0.6  # outside the fuselage (radius 0.5 m)
    others = [
        SPEC.replace(shed=SPEC.shed.replace(span_y=root + 0.1)),
        SPEC.replace(shed=SPEC.shed.replace(span_y=0.9 * wing.span)),
        SPEC.replace(shed=ic.ShedSpec(line=ic.ShedLineSpec(start=root, end=wing.span))),
    ]
    for spec in others:
        assert sol.fast_field(spec.plane_x, **field_region(spec)) is fast
    mesh = sol.mesh
    rng = np.random.default_rng(11)
    for spec in others[:2]:
        y = spec.shed.span_y
        pts = off_panel_points(mesh, rng, 3000, h_max=0.1, sel=mesh.component == 0)
        pts = pts[(np.abs(pts[:, 1] - y) < 0.3) & ~sol.inside(pts)]
        err = np.abs(fast.velocity(pts) - sol.velocity(pts)).max(axis=1) / sol.flow.speed
        assert len(pts) > 100 and err.max() <= TOL, f"y = {y}: {err.max():.2e} U"
        _, f = fly_pieces(spec, 0, 12, flow=sol)
        _, e = fly_pieces(spec.replace(velocity_model="exact"), 0, 12, flow=sol)
        assert np.array_equal(f.outcome, e.outcome)
        d = np.linalg.norm(f.final_position - e.final_position, axis=1)
        assert np.median(d) < 1e-3, f"y = {y}: median end-point difference {np.median(d):.2e} m"


def test_off_the_tier_a_near_cluster_acts_by_its_expansion(sol, fast):
    """Next to the nacelle, off the cluster tier's grids, a group of the tier (one of the
    tree's clusters, by the wing) that lies beyond 6 of its radii acts by its expansion,
    as the rest of the aircraft's clusters do: the exact sums at a point there visit just
    the edges of the tree's clusters within their acceptance radius (the contract holds:
    the first test)."""
    mesh = sol.mesh
    k = mesh.component_names.index("nacelle")
    rng = np.random.default_rng(5)
    pts = off_panel_points(mesh, rng, 400, h_max=0.1, sel=mesh.component == k)
    pts = pts[~sol.inside(pts)]
    tree, (group, c0, _) = fast.rest, fast.rest_group
    assert group == c0  # the tier's groups are the tree's clusters 0 .. c0 - 1
    d2 = np.sum((pts[:, None, :] - tree.centres[None]) ** 2, axis=2)
    near = d2 <= tree.theta**2 * tree.radius2[None]
    # off the tier's box every group's grid misses, so the exact sums visit the clusters
    # within their acceptance radius, of the tier's groups and of the rest alike
    tier = fast.cluster_grids
    lo, hi = tier.origin[0], tier.origin[0] + tier.h[0] * (tier.shape[0] - 1)
    off_tier = np.any((pts < lo) | (pts > hi), axis=1)
    some_own_far = ~near[:, :c0].all(axis=1)
    edges = np.diff(tree.e_off)
    checked = 0
    for p, nr in zip(pts[off_tier & some_own_far], near[off_tier & some_own_far]):
        t = fast.tiers(p[None])
        if t["exact"] == 1.0:
            assert t["exact_edges_per_point"] == edges[nr].sum()
            checked += 1
    assert checked > 50, checked


def test_next_to_the_shed_station_the_sets_meet_the_contract(sol, fast):
    """On an aircraft the cluster tier has a group for every cluster that reaches its box
    (the wing's and the fuselage's by the root); next to the shed station a cell's set
    never sums more groups exactly than every group's grid at its equal share of the
    budget would; most of these points, metres ahead of the wake's trailing lines, take
    the wake's part from its grid (``WAKE_GRID``) and not its exact sum; and the velocity
    there meets the contract."""
    mesh = sol.mesh
    y = SPEC.shed.span_y
    rng = np.random.default_rng(13)
    pts = off_panel_points(mesh, rng, 3000, h_max=0.1, sel=mesh.component == 0)
    pts = pts[(np.abs(pts[:, 1] - y) < 0.3) & ~sol.inside(pts)]
    per_group = dataclasses.replace(fast, comp=None)
    sets, each = fast.tiers(pts), per_group.tiers(pts)
    assert each["exact"] > 0.5
    assert sets["exact_edges_per_point"] <= each["exact_edges_per_point"], (sets, each)
    assert sets["wake_exact"] < 0.5 * sets["exact"], sets
    err = np.abs(fast.velocity(pts) - sol.velocity(pts)).max(axis=1) / sol.flow.speed
    assert err.max() <= TOL, f"max error {err.max():.2e} U"
