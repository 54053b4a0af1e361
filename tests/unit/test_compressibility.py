"""FlowSpec.mach: validation, TOML, the ISA constructor, the Cp rules, M = 0 to the bit,
and the Gothert map of the field (exact and fast velocity models)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import icecore as ic
from icecore.flow import compressibility as cmp
from icecore.flow.kernels import field_layout as slot
from icecore.specs import SpecError, dumps_toml, loads_toml


@pytest.mark.parametrize("bad", [-0.1, 1.0, 1.5])
def test_mach_out_of_range_is_a_clear_error(bad):
    with pytest.raises(SpecError) as err:
        ic.FlowSpec(mach=bad)
    msg = str(err.value)
    assert "FlowSpec.mach" in msg and repr(bad) in msg and "[0, 1)" in msg


def test_mach_above_the_linear_limit_warns():
    with pytest.warns(UserWarning, match="FlowSpec.mach = 0.8"):
        ic.FlowSpec(mach=0.8)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ic.FlowSpec(mach=0.6)


def test_cp_rule_must_be_known():
    with pytest.raises(SpecError, match="FlowSpec.cp_rule"):
        ic.FlowSpec(cp_rule="guess")


def test_toml_round_trip_with_mach():
    f = ic.FlowSpec(mach=0.35, cp_rule="karman_tsien")
    back = loads_toml(dumps_toml(f))
    assert back == f and back.mach == 0.35 and back.cp_rule == "karman_tsien"
    s = ic.StudySpec(flow=f, n_trajectories=10)
    assert loads_toml(dumps_toml(s)) == s


def test_default_is_incompressible():
    assert ic.FlowSpec().mach == 0.0 and ic.FlowSpec().beta == 1.0


def test_at_altitude_gives_the_thesis_condition():
    # ICAO standard atmosphere at 4,580 m: 0.770 kg/m^3, a = 322.3 m/s; 113 m/s is M 0.35
    f = ic.FlowSpec.at_altitude(4580.0, 113.0)
    assert f.density == pytest.approx(0.77, rel=2e-3)
    assert f.mach == pytest.approx(0.35, abs=2e-3)
    assert f.gravity == ic.FlowSpec().gravity
    # the ISA troposphere by hand (T = 288.15 - 0.0065 H, H geopotential)
    h = 6356766.0 * 4580.0 / (6356766.0 + 4580.0)
    t = 288.15 - 0.0065 * h
    assert f.mach == pytest.approx(113.0 / math.sqrt(1.4 * 287.05287 * t), rel=1e-6)
    assert ic.FlowSpec.at_altitude(0.0, 100.0, aoa_deg=2.0).aoa_deg == 2.0
    with pytest.raises(SpecError, match="altitude_m"):
        ic.FlowSpec.at_altitude(1e6, 100.0)


def test_critical_cp_against_published_values():
    # Anderson, Modern Compressible Flow, the Cp* curve (isentropic): M 0.5, 0.6, 0.7, 0.8
    for m, cp in ((0.5, -2.13), (0.6, -1.29), (0.7, -0.779), (0.8, -0.435)):
        assert cmp.critical_cp(m) == pytest.approx(cp, abs=6e-3)
    assert cmp.critical_cp(0.0) == -math.inf


def test_cp_rules_limits():
    cp0 = np.array([-1.0, -0.3, 0.0, 0.5])
    for fn in (cmp.karman_tsien_cp, cmp.laitone_cp):
        assert np.allclose(fn(cp0, 0.0), cp0)  # M = 0: unchanged
        # small Cp0: the Prandtl-Glauert limit Cp0 / beta
        assert fn(np.array([-1e-6]), 0.5)[0] == pytest.approx(-1e-6 / cmp.beta(0.5), rel=1e-5)
    # Karman-Tsien strengthens suction more than Prandtl-Glauert (Anderson, MCF fig. 9.5)
    kt = cmp.karman_tsien_cp(np.array([-0.5]), 0.6)[0]
    assert kt < -0.5 / 0.8
    assert kt == pytest.approx(-0.5 / (0.8 + 0.36 / 1.8 * -0.25), rel=1e-12)


def test_stretch_mesh_is_affine():
    mesh = ic.geometry.wing.wing_mesh(ic.WingSpec(n_chord=12, n_span=3, sweep_deg=20.0))
    s = cmp.stretch_mesh(mesh, 1.25)
    assert np.array_equal(s.quads, mesh.quads) and np.array_equal(s.neighbours, mesh.neighbours)
    assert np.allclose(s.vertices[:, 0], 1.25 * mesh.vertices[:, 0])
    assert np.allclose(s.centroids[:, 0], 1.25 * mesh.centroids[:, 0])
    assert np.allclose(s.trailing_edge.start[:, 0], 1.25 * mesh.trailing_edge.start[:, 0])


@pytest.fixture(scope="module")
def wing():
    return ic.WingSpec.thesis_mesh()


def test_mach_zero_is_todays_flow_to_the_bit(wing):
    a = ic.solve_flow(wing, ic.FlowSpec())
    b = ic.solve_flow(wing, ic.FlowSpec(mach=0.0, cp_rule="laitone"))
    assert a.equivalent is None and b.equivalent is None
    pts = np.array([[-0.01, 3.0, 0.0], [0.5, 2.0, 0.1], [3.0, 4.0, -0.4]])
    for x, y in ((a.mu, b.mu), (a.sigma, b.sigma), (a.cp, b.cp)):
        assert np.array_equal(x, y)
    assert np.array_equal(a.velocity(pts), b.velocity(pts))
    assert a.exact_field().flat_args()[slot.MACH_MAP].shape == (0,)


def test_gothert_field_map(wing):
    flow = ic.FlowSpec(mach=0.35)
    sol = ic.solve_flow(wing, flow)
    eq = sol.equivalent
    b = flow.beta
    assert eq.flow.mach == 0.0
    assert np.allclose(eq.qinf, [flow.freestream[0], 0.0, b * flow.freestream[2]])
    assert np.allclose(eq.mesh.vertices[:, 0], sol.mesh.vertices[:, 0] / b)
    pts = np.array([[-0.05, 3.0, 0.0], [0.5, 2.0, 0.2], [3.0, 4.0, -0.4], [-2.0, 1.0, 1.0]])
    v = sol.velocity(pts)
    q = np.asarray(flow.freestream)
    pert = eq.velocity(pts * [1 / b, 1, 1]) - eq.qinf
    assert np.allclose(v, q + pert * [1 / b**2, 1 / b, 1 / b], rtol=0, atol=1e-12)
    # far upstream: the free stream
    assert np.allclose(sol.velocity(np.array([-500.0, 2.5, 0.0])), q, atol=0.05)
    # the exact fast-path layout maps the same way
    assert np.allclose(sol.exact_field().velocity(pts), v, rtol=0, atol=1e-9)
    # doublets are the physical potential jump (phi_c = phi_i / beta)
    assert np.allclose(sol.mu_wake, eq.mu_wake / b)
    with pytest.raises(ValueError, match="equivalent"):
        sol.field_tables()


def test_fast_field_meets_its_contract_at_mach(wing):
    flow = ic.FlowSpec(mach=0.35)
    sol = ic.solve_flow(wing, flow)
    ff = sol.fast_field(6.5, y_range=(3.0, 3.0))
    rng = np.random.default_rng(3)
    pts = np.column_stack(
        [rng.uniform(-0.3, 6.5, 2000), rng.uniform(2.0, 4.0, 2000), rng.uniform(-0.6, 0.6, 2000)]
    )
    pts = pts[~sol.inside(pts)]
    # outside a contact margin: 2 cm from any panel centroid (coarse mesh)
    d = np.linalg.norm(pts[:, None, :] - sol.mesh.centroids[None], axis=2).min(axis=1)
    pts = pts[d > 0.02]
    err = np.abs(ff.velocity(pts) - sol.velocity(pts)).max()
    assert err <= 1e-3 * flow.speed


def test_cp_rules_on_the_wing(wing):
    pg = ic.solve_flow(wing, ic.FlowSpec(mach=0.3))
    kt = ic.solve_flow(wing, ic.FlowSpec(mach=0.3, cp_rule="karman_tsien"))
    inc = ic.solve_flow(wing, ic.FlowSpec())
    assert pg.incompressible is None and kt.incompressible is not None
    assert np.array_equal(kt.incompressible.cp, inc.cp)
    assert np.allclose(kt.cp, cmp.karman_tsien_cp(inc.cp, 0.3))
    assert np.array_equal(pg.velocity([0.5, 2.0, 0.2]), kt.velocity([0.5, 2.0, 0.2]))


def test_supercritical_warns(wing):
    with pytest.warns(UserWarning, match="critical Cp"):
        ic.solve_flow(wing, ic.FlowSpec(mach=0.68, aoa_deg=12.0))
