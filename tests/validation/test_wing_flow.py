"""Wing flow vs 2D airfoil theory, lifting line, DATCOM and Katz & Plotkin (PHYSICS.md 2).

Each loose physics tolerance is paired with a tight regression pin of today's value, so a
change in the numerics shows up even while physics still agrees."""
import numpy as np
import pytest

from icecore import references as ref
from icecore import validation as val
from icecore.flow.solver import solve_flow
from icecore.specs import FlowSpec, WingSpec


def test_ar100_midspan_cp_matches_2d_theory_at_zero_lift():
    rows = val.ar100_cp_case(40, 6)
    cpmin, maxdiff = rows
    # Abbott & von Doenhoff: Cp_min = -0.411; inviscid 3D at AR 100 is 2D to ~0.5%
    assert cpmin.icecore == pytest.approx(cpmin.reference, abs=0.01)
    # away from LE/TE (where 40-panel cosine sampling and the table's interpolation dominate)
    assert maxdiff.icecore < 0.03
    assert cpmin.icecore == pytest.approx(-0.4126, abs=5e-4)  # pin


def test_ar100_lift_at_586_deg_matches_thick_airfoil_theory():
    (row,) = val.ar100_lift_case(40, 6)
    # 2D slope 2pi(1 + 0.77 t/c) is itself a first-order thickness correction: 2%
    assert row.icecore == pytest.approx(row.reference, rel=0.02)
    sol = val._ar100(40, 6, 5.86)
    # mid-span section: thesis 3.1.2 compares the same station
    x, cp = sol.section_cp(50.0)
    assert cp.min() < -1.5 and np.all(np.isfinite(cp))


@pytest.mark.parametrize("ar, pin", [(5.0, 0.3814), (10.0, 0.4640)])
def test_rectangular_wing_cl_vs_lifting_line(ar, pin):
    row = val.rectangular_cl_case(ar, 24, 8)
    # Lifting line (with the 2D thick-airfoil slope) overpredicts CL at moderate AR: it
    # ignores chordwise loading, and the 0.77 t/c thickness increment of 2D theory is only
    # partly realised on a finite wing.  The converged panel result (48 x 24 panels,
    # `icecore validate`) lies 8.1 % (AR 5) and 4.3 % (AR 10) below it; this 24 x 8 mesh
    # 4.8 % and 2.0 %.  Tolerances: 9 % and 5 % (the converged gap plus 1 %).
    assert row.icecore < row.reference
    assert row.icecore == pytest.approx(row.reference, rel=0.09 if ar == 5 else 0.05)
    assert row.icecore == pytest.approx(pin, rel=2e-3)


def test_sweep_trend_matches_datcom():
    rows = val.sweep_case(n_chord=18, n_span=6)
    cl = np.array([r.icecore for r in rows])
    refs = np.array([r.reference for r in rows])
    assert np.all(np.diff(cl) < 0)  # lift falls with sweep
    # Helmbold-Diederich with the thick-airfoil a0: the converged panel CL is 6.7 % below
    # it unswept and 1.7 % below at 45 deg (`icecore validate`); 8 % (see the AR test)
    np.testing.assert_allclose(cl, refs, rtol=0.08)
    # the relative loss from 0 to 45 deg matches DATCOM within 4 points
    assert cl[-1] / cl[0] == pytest.approx(refs[-1] / refs[0], abs=0.04)


def test_katz_plotkin_program14():
    pressure, circulation = val.program14_case()
    # Circulation lift is insensitive to the 18-panel chordwise stencil: 3 %.
    assert circulation.icecore == pytest.approx(ref.KATZ_PLOTKIN_PROGRAM14_CL, rel=0.03)
    # Pressure-integrated CL at 18 chordwise panels carries the stencil's ~8 % discretisation
    # error (converges to the circulation value on refinement, README table): 10 %.
    assert pressure.icecore == pytest.approx(ref.KATZ_PLOTKIN_PROGRAM14_CL, rel=0.10)
    assert circulation.icecore == pytest.approx(0.4594, rel=2e-3)  # pin


def test_pressure_lift_converges_to_circulation_lift():
    coarse = solve_flow(WingSpec(span=10, n_chord=18, n_span=5), FlowSpec(speed=1, aoa_deg=5))
    fine = solve_flow(WingSpec(span=10, n_chord=48, n_span=12), FlowSpec(speed=1, aoa_deg=5))
    gap_c = abs(coarse.cl - coarse.cl_kutta_joukowski)
    gap_f = abs(fine.cl - fine.cl_kutta_joukowski)
    assert gap_f < 0.4 * gap_c and gap_f < 0.01


def test_trefftz_span_efficiency_of_rectangular_wing():
    # Span efficiency of a rectangular AR 10 wing: 0.95-0.99 (lifting-line delta ~0.02-0.05).
    # The discrete Trefftz sum (point trailing vortices, midpoint rule) overestimates e on
    # coarse spanwise meshes (1.05 at 12 strips, 0.98 at 48): use 48.
    sol = solve_flow(WingSpec(span=10, n_chord=16, n_span=48), FlowSpec(speed=1, aoa_deg=5))
    e = sol.cl_kutta_joukowski**2 / (np.pi * 10 * sol.cdi_trefftz)
    assert 0.94 < e < 1.0


def test_closed_tips_make_cl_linear():
    slope = val.tip_linearity(True)
    # thesis 3.1.1: with the tip patch, CL is linear in alpha (potential flow): 1 %
    assert (slope.max() - slope.min()) / slope.mean() < 0.01


def test_wake_length_has_no_effect_at_default():
    wing = WingSpec(n_chord=12, n_span=4)
    a = solve_flow(wing, FlowSpec(wake_length=30.0))
    b = solve_flow(wing, FlowSpec(wake_length=100.0))
    assert a.cl == pytest.approx(b.cl, rel=2e-3)
