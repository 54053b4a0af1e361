"""Compressible (Prandtl-Glauert / Gothert) flow against references nobody here wrote.

* Lift-curve slope of a straight and a 30-degree swept wing of aspect ratio 5 against the
  DATCOM / Helmbold form with beta (``icecore.references.helmbold_lift_slope``), M = 0 to
  0.6: the ratio CL_alpha(M) / CL_alpha(0) within 2 % (the absolute slope of a panel mesh
  carries its own mesh and thickness error, tested elsewhere at M = 0); the mesh is
  checked converged for that ratio first.
* NACA 0012 pressure at M = 0.3 and 0.5: no measured compressible Cp table is available
  offline (Harris, NASA TM-81927, is a scanned report), so the check is the weaker one:
  the mid-span Cp of an AR-40 wing at zero lift against Abbott & von Doenhoff's
  incompressible (v/V)² corrected by Prandtl-Glauert (Cp0 / beta, which Gothert's rule
  equals to first order in thickness) and by Karman-Tsien (the ``karman_tsien`` rule).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import icecore as ic
from icecore import references as ref
from icecore.flow import compressibility as cmp

MACHS = (0.0, 0.3, 0.45, 0.6)
AOA = 1.0


def slope(wing: ic.WingSpec, mach: float) -> float:
    sol = ic.solve_flow(wing, ic.FlowSpec(aoa_deg=AOA, mach=mach))
    return sol.cl_kutta_joukowski / math.radians(AOA)


def wing_of(sweep: float, n_chord: int, n_span: int) -> ic.WingSpec:
    # a whole wing of AR 5 (two mirrored halves, span 2 x 2.5 m, chord 1 m)
    return ic.WingSpec(
        span=2.5,
        sweep_deg=sweep,
        n_chord=n_chord,
        n_span=n_span,
        chord_spacing="cosine",
        span_spacing="cosine",
        mirror=True,
    )


@pytest.mark.parametrize("sweep", [0.0, 30.0])
def test_lift_slope_ratio_against_helmbold(sweep):
    a0 = ref.thick_airfoil_lift_slope(0.12)
    coarse = [slope(wing_of(sweep, 24, 8), m) for m in MACHS]
    fine = [slope(wing_of(sweep, 36, 14), m) for m in MACHS]
    for m, c, f in zip(MACHS, coarse, fine):
        r_c, r_f = c / coarse[0], f / fine[0]
        want = ref.helmbold_lift_slope(5.0, sweep, a0, m) / ref.helmbold_lift_slope(5.0, sweep, a0)
        print(
            f"sweep {sweep} M {m}: CLa {f:.4f} (coarse {c:.4f}), ratio {r_f:.4f} "
            f"(coarse {r_c:.4f}), Helmbold {want:.4f}, rel {r_f / want - 1:+.4f}"
        )
        assert abs(r_f - r_c) < 0.005 * r_f  # the ratio is mesh-converged
        assert r_f == pytest.approx(want, rel=0.02)


@pytest.fixture(scope="module")
def naca_wing():
    return ic.WingSpec(span=40.0, n_chord=80, n_span=5, chord_spacing="cosine")


@pytest.mark.parametrize("mach", [0.3, 0.5])
def test_naca0012_cp_against_corrected_abbott(naca_wing, mach):
    b = cmp.beta(mach)
    pg = ic.solve_flow(naca_wing, ic.FlowSpec(aoa_deg=0.0, mach=mach))
    kt = ic.solve_flow(naca_wing, ic.FlowSpec(aoa_deg=0.0, mach=mach, cp_rule="karman_tsien"))
    x, cp_pg = pg.section_cp(20.0)
    _, cp_kt = kt.section_cp(20.0)
    sel = (x > 0.1) & (x < 0.9)
    cp0 = 1.0 - ref.naca0012_speed_ratio_sq(x[sel])
    err_pg = np.abs(cp_pg[sel] - cp0 / b).max()
    err_kt = np.abs(cp_kt[sel] - cmp.karman_tsien_cp(cp0, mach)).max()
    print(
        f"M {mach}: max |Cp_gothert - Cp0_abbott/beta| {err_pg:.4f}, "
        f"max |Cp_KT - KT(Cp0_abbott)| {err_kt:.4f}, peak {cp_pg[sel].min():.3f} vs "
        f"{(cp0 / b).min():.3f}"
    )
    assert err_pg < 0.03
    assert err_kt < 0.03
