"""The fast field on a whole aircraft (issue 17 item 6): its 1e-3 U contract holds outside
the contact margin of every component, next to the nacelle lip, inside the intake duct and
beside the fuselage, and a study flown with it has the exact field's outcomes.

A small aircraft (a 24 x 5 wing, a slim fuselage, a nacelle behind the shed station) keeps
the set-up to seconds; the reference is the exact panel sum (:meth:`FlowSolution.velocity`).
"""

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


def test_another_release_point_reuses_the_whole_body_tables(sol, fast):
    """Issue 19 items 3 and 6 on several bodies: release 0.15 m further out along the
    wing and the whole-body levels share their lattice points with the first plan's (the
    corridor moves with the release; the rectangular wing's spacing does not), so the new
    tables evaluate a small part of what a fresh build does, and still meet the contract
    next to the new release point."""
    spec = SPEC.replace(shed=SPEC.shed.replace(span_y=SPEC.shed.span_y + 0.15))
    fast.complete()  # the first plan's whole tables
    other = sol.fast_field(spec.plane_x, **field_region(spec)).complete()
    assert other is not fast
    # the shed wing's near levels and the cluster tier span 0.8 chord about the release:
    # a 0.15 chord step renews about a fifth of them, the corridor a few per cent
    assert 0 < other.evaluated < 0.3 * fast.evaluated
    rng = np.random.default_rng(11)
    mesh = sol.mesh
    pts = off_panel_points(mesh, rng, 1500, h_max=0.1, sel=mesh.component == 0)
    pts = pts[~sol.inside(pts)]
    err = np.abs(other.velocity(pts) - sol.velocity(pts)).max(axis=1) / sol.flow.speed
    assert err.max() <= TOL
