"""The fast field on a whole aircraft (issue 17 item 6): its 1e-3 U contract holds outside
the contact margin of every component, next to the nacelle lip, inside the intake duct and
beside the fuselage, and a study flown with it has the exact field's outcomes.

A small aircraft (a 24 x 5 wing, a slim fuselage, a nacelle behind the shed station) keeps
the set-up to seconds; the reference is the exact panel sum (:meth:`FlowSolution.velocity`).
"""

import numpy as np
import pytest
from panel_points import near_wake_points, off_panel_points

import icecore as ic
from icecore.montecarlo.runner import flow_for, fly_pieces
from icecore.montecarlo.sampling import field_region

TOL = 1e-3


def small_aircraft() -> ic.AircraftSpec:
    return ic.AircraftSpec.small_wing_body()


SPEC = ic.StudySpec(aircraft=small_aircraft(), n_trajectories=24)


@pytest.fixture(scope="module")
def sol():
    return flow_for(SPEC)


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
    nac = small_aircraft().components[2]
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
    assert np.mean(g.flags[g.cell_off[-1] :] == 1) < 0.1


def test_fast_and_exact_fly_the_same_pieces(sol):
    _, fast = fly_pieces(SPEC, 0, SPEC.n_trajectories, flow=sol)
    _, exact = fly_pieces(SPEC.replace(velocity_model="exact"), 0, SPEC.n_trajectories, flow=sol)
    assert np.array_equal(fast.outcome, exact.outcome)
    # the outcomes are mixed (some strike, some are ingested or cross), so this tests events
    assert len(np.unique(exact.outcome)) >= 2
    d = np.linalg.norm(fast.final_position - exact.final_position, axis=1)
    assert np.median(d) < 1e-3, f"median end-point difference {np.median(d) * 1e3:.2f} mm"
