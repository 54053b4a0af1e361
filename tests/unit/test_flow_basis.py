"""AOA-free flow (icecore.flow.basis): a chordwise-wake solution is a combination of unit
free streams (and the nacelles' face flux), equal to a direct solve at every AOA and speed."""

import dataclasses

import numpy as np
import pytest

import icecore as ic
from icecore.flow import basis as fb
from icecore.flow import linear
from icecore.flow.solution import PanelSet
from icecore.flow.solver import body_mesh, solve_flow, wake_panels
from icecore.specs import AircraftSpec, FlowSpec

WING = ic.WingSpec(n_chord=24, n_span=4)
AOAS = (-5.0, 0.0, 5.0, 13.0)
REL = 1e-10
POINTS = np.array([[1.5, 1.0, 0.3], [3.0, 2.0, -0.5], [-1.0, 0.5, 0.2]])


def small_aircraft() -> AircraftSpec:
    """A wing on a slim fuselage with one through-flow nacelle (584 panels)."""
    return AircraftSpec.small_wing_body(name="basis test aircraft")


AIRCRAFT = small_aircraft()


def _rel(a, b):
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def _same(sol, ref, loads=True):
    assert _rel(sol.sigma, ref.sigma) < REL
    assert _rel(sol.mu, ref.mu) < REL
    if ref.wake.n:  # on the body's doublet scale (at 0 degrees the wake is round-off)
        assert np.max(np.abs(sol.mu_wake - ref.mu_wake)) < REL * np.max(np.abs(ref.mu))
    if loads:
        assert sol.cl == pytest.approx(ref.cl, rel=REL, abs=1e-12)
        assert sol.cdi == pytest.approx(ref.cdi, rel=1e-8, abs=1e-12)
        assert sol.cm == pytest.approx(ref.cm, rel=REL, abs=1e-12)


@pytest.fixture(scope="module")
def wing_basis():
    return fb.FlowBasis.build(WING, FlowSpec())


@pytest.fixture(scope="module")
def aircraft_basis():
    return fb.FlowBasis.build(AIRCRAFT, FlowSpec())


@pytest.mark.parametrize("aoa", AOAS)
def test_wing_basis_equals_direct_solve(wing_basis, aoa):
    flow = FlowSpec(aoa_deg=aoa)
    sol = wing_basis.solution(flow)
    ref = solve_flow(WING, flow, basis=False)
    _same(sol, ref)
    assert sol.timings["assemble_s"] == 0.0 and sol.timings["solve_s"] == 0.0
    assert sol.solver_info["from_basis"] is True
    assert "from_basis" not in ref.solver_info
    np.testing.assert_allclose(sol.velocity(POINTS), ref.velocity(POINTS), rtol=0, atol=1e-11)


def test_wing_basis_speed_change(wing_basis):
    for speed in (1.0, 47.5, 250.0):
        flow = FlowSpec(speed=speed, aoa_deg=3.0, density=1.2, gravity=9.81)
        _same(wing_basis.solution(flow), solve_flow(WING, flow, basis=False))


@pytest.mark.parametrize("aoa", AOAS)
def test_aircraft_basis_equals_direct_solve(aircraft_basis, aoa):
    assert aircraft_basis.keys == ("x", "y", "z", "face")
    flow = FlowSpec(aoa_deg=aoa, speed=90.0)
    sol = aircraft_basis.solution(flow)
    ref = solve_flow(AIRCRAFT, flow, basis=False)
    _same(sol, ref)
    a, b = sol.component_loads(), ref.component_loads()
    np.testing.assert_allclose(a["CL"], b["CL"], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(a["CM"], b["CM"], rtol=1e-9, atol=1e-12)
    assert sol.cp == pytest.approx(ref.cp, rel=1e-9, abs=1e-10)


def test_unit_solutions_add_up(aircraft_basis):
    """sol(flow) = sum_k coefficients[k] * unit_solutions[k]: strengths and field velocity."""
    flow = FlowSpec(aoa_deg=7.0, speed=60.0)
    coef = aircraft_basis.coefficients(flow)
    assert set(coef) == set(aircraft_basis.unit_solutions) == {"x", "y", "z", "face"}
    a = np.radians(7.0)
    assert coef["x"] == pytest.approx(60.0 * np.cos(a))
    assert coef["z"] == pytest.approx(60.0 * np.sin(a))
    assert coef["y"] == 0.0 and coef["face"] == 60.0
    unit = aircraft_basis.unit_solutions
    np.testing.assert_allclose(unit["z"].qinf, [0.0, 0.0, 1.0])
    np.testing.assert_allclose(unit["face"].qinf, [0.0, 0.0, 0.0])
    ref = solve_flow(AIRCRAFT, flow, basis=False)
    mu = sum(c * unit[k].mu for k, c in coef.items())
    assert _rel(mu, ref.mu) < REL
    v = sum(c * unit[k].velocity(POINTS) for k, c in coef.items())
    np.testing.assert_allclose(v, ref.velocity(POINTS), rtol=0, atol=1e-9)
    sv = sum(c * unit[k].surface_velocity for k, c in coef.items())
    np.testing.assert_allclose(sv, ref.surface_velocity, rtol=0, atol=1e-9)


def test_iterative_basis_equals_direct():
    """The iterative path: one near field and preconditioner, one GMRES per column."""
    wing = ic.WingSpec(n_chord=32, n_span=12)  # 384 panels: two preconditioner blocks
    flow = FlowSpec(aoa_deg=9.0, solver="iterative")
    b = fb.FlowBasis.build(wing, flow)
    assert b.keys == ("x", "z") and b.solver_info["method"] == "iterative"
    assert b.solver_info["rhs"] == 2 and b.solver_info["blocks"] >= 2
    sol = b.solution(flow)
    ref = solve_flow(wing, flow.replace(solver="direct"), basis=False)
    assert _rel(sol.mu, ref.mu) < 1e-8
    with pytest.raises(ValueError, match="y component|geometry settings"):
        b.coefficients(flow.replace(solver="direct"))


def test_several_source_distributions_in_one_pass_are_each_ones_own():
    """The near field takes every column's right-hand side in its one pass, and the
    operator takes K columns at once: each column is what it is alone."""
    mesh = body_mesh(AIRCRAFT)
    flow = FlowSpec(aoa_deg=4.0)
    wake = PanelSet.from_corners(wake_panels(mesh, flow))
    te = mesh.trailing_edge
    vn = np.asarray(mesh.info["vn_per_speed"])
    sigmas = np.stack([-mesh.normals[:, 0], -mesh.normals[:, 2], vn], axis=1)
    both = linear.near_field(mesh, wake, te.wake_upper, te.wake_lower, sigmas, flow.far_factor)
    mus = np.random.default_rng(1).normal(size=(mesh.n_panels, 3))
    products = both.matvec(mus)
    for k in range(3):
        alone = linear.near_field(
            mesh, wake, te.wake_upper, te.wake_lower, sigmas[:, k], flow.far_factor
        )
        scale = np.abs(alone.rhs()).max()
        np.testing.assert_allclose(both.rhs()[:, k], alone.rhs(), rtol=0, atol=1e-13 * scale)
        np.testing.assert_allclose(
            products[:, k], alone.matvec(mus[:, k]), rtol=0, atol=1e-13 * np.abs(products).max()
        )


def test_solve_flow_uses_the_cached_basis():
    fb.clear_basis_cache()
    wing = ic.WingSpec(n_chord=20, n_span=3)
    first = solve_flow(wing, FlowSpec(aoa_deg=2.0))
    assert first.solver_info["from_basis"] and first.timings["assemble_s"] > 0.0
    again = solve_flow(wing, FlowSpec(aoa_deg=-4.0, speed=30.0, density=1.1))
    assert again.timings["assemble_s"] == 0.0 and again.timings["solve_s"] == 0.0
    assert again.mesh is first.mesh  # one mesh, one basis
    _same(again, solve_flow(wing, FlowSpec(aoa_deg=-4.0, speed=30.0), basis=False))
    # a free-stream wake moves with the AOA: solved per flow
    free = solve_flow(wing, FlowSpec(aoa_deg=2.0, wake_direction="freestream"))
    assert "from_basis" not in free.solver_info and free.timings["solve_s"] > 0.0
    # a mesh body: keyed on its content; the caller's own mesh object comes back
    mesh = body_mesh(wing)
    copy = dataclasses.replace(mesh)
    s1, s2 = solve_flow(mesh, FlowSpec(aoa_deg=1.0)), solve_flow(copy, FlowSpec(aoa_deg=3.0))
    assert s1.mesh is mesh and s2.mesh is copy and s2.timings["solve_s"] == 0.0


def test_basis_of_a_solution_is_the_cached_one():
    fb.clear_basis_cache()
    sol = solve_flow(WING, FlowSpec(aoa_deg=4.0))
    b = fb.FlowBasis.of(sol)
    assert b is fb.flow_basis(WING, FlowSpec(aoa_deg=-2.0)) and b.mesh is sol.mesh
    with pytest.raises(ValueError, match="freestream"):
        fb.FlowBasis.of(solve_flow(WING, FlowSpec(wake_direction="freestream")))


def test_basis_key_is_the_geometry():
    k = fb.basis_key(WING, FlowSpec())
    assert k == fb.basis_key(WING, FlowSpec(aoa_deg=-7.0, speed=20.0, density=0.3))
    assert k == fb.basis_key(WING, FlowSpec(gravity=0.0, core_ratio=0.3))
    assert k != fb.basis_key(WING, FlowSpec(wake_length=10.0))
    assert k != fb.basis_key(WING, FlowSpec(solver="iterative"))
    assert k != fb.basis_key(WING.replace(n_span=5), FlowSpec())
    mesh = body_mesh(WING)
    assert fb.basis_key(mesh, FlowSpec()) == fb.basis_key(dataclasses.replace(mesh), FlowSpec())


def test_basis_refuses_a_freestream_wake_and_other_settings(wing_basis):
    with pytest.raises(ValueError, match="wake_direction='chord'"):
        fb.FlowBasis.build(WING, FlowSpec(wake_direction="freestream"))
    with pytest.raises(ValueError, match="geometry settings"):
        wing_basis.solution(FlowSpec(wake_length=10.0))
    # a closed body sheds no wake: any wake direction is a combination
    sphere = ic.bodies.sphere(radius=1.0, n_theta=8, n_phi=12)
    assert fb.uses_basis(sphere, FlowSpec(wake_direction="freestream"))


def test_cache_is_bounded_in_bytes(monkeypatch):
    fb.clear_basis_cache()
    monkeypatch.setenv("ICECORE_BASIS_CACHE_MB", "0")
    a = fb.flow_basis(ic.WingSpec(n_chord=8, n_span=2))
    b = fb.flow_basis(ic.WingSpec(n_chord=8, n_span=3))
    assert len(fb.BASIS_CACHE) == 1 and fb.BASIS_CACHE.values() == [b]
    assert a.nbytes > 0
    fb.clear_basis_cache()


def test_study_runner_solves_once_per_geometry(monkeypatch):
    """A sweep's or a sensitivity sample's new AOA or speed costs the runner no solve."""
    from icecore.montecarlo import runner
    from icecore.montecarlo.runner import flow_for

    # an earlier test may have left this wing's flow in the runner's cache: start empty
    runner._FLOW_CACHE.clear()
    fb.clear_basis_cache()
    wing = ic.WingSpec(n_chord=12, n_span=3)
    base = ic.StudySpec(wing=wing, n_trajectories=4)
    first = flow_for(base)
    other = flow_for(base.replace(flow=base.flow.replace(aoa_deg=9.0, speed=80.0)))
    assert first.timings["solve_s"] > 0.0 and other.timings["solve_s"] == 0.0
    assert other.mesh is first.mesh and other.flow.aoa_deg == 9.0


def test_solutions_of_one_basis_unpickled_apart_share_one_copy_of_it(wing_basis):
    """As on a Dask worker, which receives each case's flow on its own: the solutions of
    one basis come back holding one copy of it (its node store and unit tables serve them
    all), and a solution of another basis keeps its own."""
    import pickle

    a = wing_basis.solution(ic.FlowSpec(aoa_deg=2.0))
    b = wing_basis.solution(ic.FlowSpec(aoa_deg=7.0, speed=90.0))
    ra, rb = pickle.loads(pickle.dumps(a)), pickle.loads(pickle.dumps(b))
    assert ra.cache.held is not None and ra.cache.held is rb.cache.held
    assert ra.cache.held is not wing_basis and ra.cache.held.token == wing_basis.token
    other = fb.FlowBasis.build(ic.WingSpec(n_chord=12, n_span=3))
    rc = pickle.loads(pickle.dumps(other.solution(ic.FlowSpec())))
    assert rc.cache.held is not ra.cache.held and rc.cache.held.token == other.token
