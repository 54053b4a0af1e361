"""Wing flow vs 2D airfoil theory, lifting line, DATCOM and Katz & Plotkin (docs/physics.md
section 2).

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


# Finite-wing lift vs a vortex-lattice result of the same planform (AeroSandbox 4.2.10,
# tests/validation/references/make_vlm_refs.py -> vlm_cl.json, copied into
# icecore.references.VLM_CL_ALPHA5), scaled for thickness by the Helmbold-Diederich ratio
# slope(a0 = 2 pi (1 + 0.77 (t/c)/cos sweep)) / slope(2 pi) (references.thickness_lift_factor:
# 1.056 for AR 5, 1.072 for AR 10 unswept).  Uncertainty of the reference: the lattice
# (30 x 60 vs 20 x 40 rings: 0.3 %) and the thickness factor (Glauert's lifting-line ratio
# instead of Helmbold's gives 1.064 at AR 5: 0.8 %).  Tolerance 1.5 % on converged meshes
# (48 x 24, 36 x 16), where the panel CL moves < 0.5 % on further refinement.
VLM_REL = 0.015


def test_vlm_reference_table_matches_committed_json():
    import json
    from pathlib import Path

    data = json.loads((Path(__file__).parent / "references" / "vlm_cl.json").read_text())
    for case in data["cases"].values():
        key = (case["aspect_ratio"], case["sweep_deg"])
        assert ref.VLM_CL_ALPHA5[key] == pytest.approx(case["cl"], abs=5e-6)
        # the reference itself is lattice-converged to 0.5 %
        assert case["cl_coarser"] == pytest.approx(case["cl"], rel=5e-3)


@pytest.mark.parametrize("ar, pin", [(5.0, 0.36776), (10.0, 0.45225)])
def test_rectangular_wing_cl_vs_vortex_lattice(ar, pin):
    row = val.rectangular_cl_case(ar, 48, 24)
    # measured: +0.64 % (AR 5), -0.39 % (AR 10)
    assert row.icecore == pytest.approx(row.reference, rel=VLM_REL)
    assert row.icecore == pytest.approx(pin, rel=2e-3)  # pin


def test_swept_wing_cl_vs_vortex_lattice():
    rows = val.sweep_case(n_chord=36, n_span=16)
    cl = np.array([r.icecore for r in rows])
    refs = np.array([r.reference for r in rows])
    assert np.all(np.diff(cl) < 0)  # lift falls with sweep
    # measured: -0.25, +0.39, +0.79, +0.80 % at 0/15/30/45 deg.  With the streamwise t/c in
    # the thickness factor instead of the normal section's, 45 deg would sit at +3.3 %.
    np.testing.assert_allclose(cl, refs, rtol=VLM_REL)
    np.testing.assert_allclose(cl, [0.36450, 0.36132, 0.34391, 0.30711], rtol=2e-3)  # pin


def test_katz_plotkin_program14():
    pressure, circulation = val.program14_case()
    # Katz & Plotkin (2001) program 14 prints CL = 0.4486 for this case.  Their CL is from
    # pressure; ours differs by the surface-velocity stencil (theirs: chordwise/spanwise
    # differences on the panel grid), so 5 % for pressure (measured +3.6 %) and 3 % for
    # the circulation CL (measured +2.4 %).
    assert pressure.icecore == pytest.approx(ref.KATZ_PLOTKIN_PROGRAM14_CL, rel=0.05)
    assert circulation.icecore == pytest.approx(ref.KATZ_PLOTKIN_PROGRAM14_CL, rel=0.03)
    # pressure and circulation lift agree on this 18 x 3 mesh: 3 % (measured +1.2 %)
    assert pressure.icecore == pytest.approx(circulation.icecore, rel=0.03)
    assert pressure.icecore == pytest.approx(0.46486, rel=2e-3)  # pin
    assert circulation.icecore == pytest.approx(0.4594, rel=2e-3)  # pin


@pytest.mark.parametrize("n_span, pin", [(3, 0.40939), (5, 0.39008)])
def test_pressure_lift_agrees_with_circulation_lift_on_coarse_meshes(n_span, pin):
    # The thesis's 18 x n wing (AR 5, alpha 5 deg).  Edge-neighbour surface gradient:
    # measured +0.99 % (18 x 3) and +0.91 % (18 x 5); the vertex stencil it replaced gave
    # +5.0 % and +4.5 % (0.4258 / 0.4054 and 0.4040 / 0.3866).
    sol = solve_flow(
        WingSpec(span=5.0, root_chord=1.0, n_chord=18, n_span=n_span, chord_spacing="cosine"),
        FlowSpec(speed=1.0, aoa_deg=5.0),
    )
    assert sol.cl == pytest.approx(sol.cl_kutta_joukowski, rel=0.03)
    assert sol.cl == pytest.approx(pin, rel=2e-3)  # pin


def test_pressure_lift_converges_to_circulation_lift():
    coarse = solve_flow(
        WingSpec(span=10, n_chord=18, n_span=5, chord_spacing="cosine"),
        FlowSpec(speed=1, aoa_deg=5),
    )
    fine = solve_flow(
        WingSpec(span=10, n_chord=48, n_span=12, chord_spacing="cosine"),
        FlowSpec(speed=1, aoa_deg=5),
    )
    gap_c = abs(coarse.cl - coarse.cl_kutta_joukowski)
    gap_f = abs(fine.cl - fine.cl_kutta_joukowski)
    assert gap_f < 0.4 * gap_c and gap_f < 0.01


def test_trefftz_span_efficiency_of_rectangular_wing():
    # Span efficiency of a rectangular AR 10 wing: 0.95-0.99 (lifting-line delta ~0.02-0.05).
    # The discrete Trefftz sum (point trailing vortices, midpoint rule) overestimates e on
    # coarse spanwise meshes (1.05 at 12 strips, 0.98 at 48): use 48.
    sol = solve_flow(
        WingSpec(span=10, n_chord=16, n_span=48, chord_spacing="cosine"),
        FlowSpec(speed=1, aoa_deg=5),
    )
    e = sol.cl_kutta_joukowski**2 / (np.pi * 10 * sol.cdi_trefftz)
    assert 0.94 < e < 1.0


def test_closed_tips_keep_cl_linear():
    # Thesis 3.1.1: Katz & Plotkin's open-tip mesh made CL non-linear in alpha; closing the
    # tips fixed it.  Our open-tip wing is watertight in a different way (no end caps, the
    # sheet ends at the tip), so the claim to check is that the tip patch adds no
    # non-linearity: the spread of CL/alpha over 1-13 deg with closed tips exceeds the
    # open-tip one by < 0.2 points (measured 2.31 % vs 2.30 %).
    closed, open_ = val.tip_linearity(True), val.tip_linearity(False)
    spread_c = (closed.max() - closed.min()) / closed.mean()
    spread_o = (open_.max() - open_.min()) / open_.mean()
    assert spread_c < spread_o + 0.002
    # The pressure CL is not exactly linear in potential flow (Cp is quadratic in V; the
    # circulation CL/alpha itself falls as sin(alpha)/alpha, 0.86 % over 1-13 deg).  What must
    # hold is that pressure and circulation lift agree at every alpha: 3 % (measured +1.4 %
    # at 1 deg, -0.05 % at 13 deg on this 18 x 5 AR 10 mesh).
    wing = WingSpec(span=10.0, root_chord=1.0, n_chord=18, n_span=5, chord_spacing="cosine")
    for a in (1.0, 13.0):
        sol = solve_flow(wing, FlowSpec(speed=1.0, aoa_deg=a))
        assert sol.cl == pytest.approx(sol.cl_kutta_joukowski, rel=0.03)
    assert spread_c == pytest.approx(0.0231, abs=5e-4)  # pin


def test_wake_length_has_no_effect_at_default():
    wing = WingSpec(n_chord=12, n_span=4, chord_spacing="cosine")
    a = solve_flow(wing, FlowSpec(wake_length=30.0))
    b = solve_flow(wing, FlowSpec(wake_length=100.0))
    assert a.cl == pytest.approx(b.cl, rel=2e-3)
