"""A new case in seconds (issue 19): what a new wing, a new angle of attack and a cached
flow cost, Table 3.2 case, with the machine probe.

    python bench/new_case.py [--n 5000] [--n-check 200] [--morris-r 10]

Prints, in one process with the kernels warm:

* N pieces on a new wing, end to end (solve, tables, flight), and in it the set-up of the
  fast field for a new geometry: its build (the cluster tier and the release grids) and
  the whole-body levels' fills during the first flight (they are tabulated where the
  pieces read them);
* N pieces at a new angle of attack on a known wing (no solve, no tabulation: the tables
  are combined from the basis's);
* the tables for another release station on the known wing (0.25 m further out);
* 500 pieces on a cached flow, and the trajectories per second at dt = 2e-4, 2 threads;
* the Sweep page's case, 5 new angles of attack x 500 pieces on the known wing, and with
  ``--morris-r r`` a Morris screening of the default factors (500 pieces a study);
* a study at a new angle of attack flown with the fast field against the exact panel sum,
  piece by piece: the fraction of equal outcomes and the median crossing difference.

A new wing is a span a hair off the default (5.0 -> 5.0 + k 1e-6 m), so no cache of an
earlier run serves it.
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np
from _probe import probed

import icecore as ic
from icecore.montecarlo.runner import flow_for, run_study
from icecore.montecarlo.sampling import field_region


def _timed(f):
    t = time.perf_counter()
    out = f()
    return out, time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=5000)
    ap.add_argument("--n-check", type=int, default=200)
    ap.add_argument(
        "--morris-r",
        type=int,
        default=0,
        help="also time a Morris screening of the default factors, r trajectories, 500 "
        "pieces a study (the issue's target is for r = 10; 0: skip)",
    )
    args = ap.parse_args()
    numba.set_num_threads(2)
    base = ic.StudySpec(n_trajectories=args.n)
    # warm the kernels (compile or load) on a small wing
    run_study(
        base.replace(n_trajectories=4, wing=ic.WingSpec(n_chord=10, n_span=3)), progress=False
    )

    def wing(k):
        return base.wing.replace(span=base.wing.span + k * 1e-6)

    # N pieces on a new wing, end to end: the basis solve, the tables' build, then the
    # flight, which fills the whole-body levels where the pieces read them; the set-up
    # for a new geometry is the build and those fills
    spec2 = base.replace(wing=wing(2))
    sol, t_solve = _timed(lambda: flow_for(spec2))
    ff, t_build = _timed(lambda: sol.fast_field(spec2.plane_x, **field_region(spec2)))
    res, t_fly = _timed(lambda: run_study(spec2, progress=False))
    fs = ff.fill_stats
    print(
        f"new geometry: flow (basis) {t_solve:.2f} s, fast-field set-up {t_build + fs['fill_s']:.2f} s "
        f"(build {t_build:.2f} s: cluster tier and release grids; the whole-body levels filled "
        f"during the first flight in {fs['fill_s']:.2f} s, {fs['fills']} fills, "
        f"{fs['evaluated']} points evaluated in all)"
    )
    cov = ", ".join(f"{c['h']:g} m {c['filled']:.0%}" for c in ff.coverage())
    print(f"  tabulated: {sorted(ff.info['basis'] or ['own'])}; whole-body cells filled: {cov}")
    print(f"N = {args.n}, new wing, end to end: {t_solve + t_build + t_fly:.2f} s")

    # N pieces at a new angle of attack on the known wing
    spec3 = spec2.replace(flow=spec2.flow.replace(aoa_deg=9.0))
    res3, t_aoa = _timed(lambda: run_study(spec3, progress=False))
    print(f"N = {args.n}, new AOA (9 deg) on a known wing: {t_aoa:.2f} s")

    # another release station on the known wing: only the lattice points the first
    # station's tables lack are evaluated (issue 19 item 3)
    spec6 = spec2.replace(shed=spec2.shed.replace(span_y=spec2.shed.span_y + 0.25))
    sol6 = flow_for(spec6)
    ff6, t_station = _timed(lambda: sol6.fast_field(spec6.plane_x, **field_region(spec6)))
    _, t_fly6 = _timed(lambda: run_study(spec6, progress=False))
    print(
        f"another release station (+0.25 m) on the known wing: tables {t_station:.2f} s, "
        f"N = {args.n} there {t_fly6:.2f} s with fills {ff6.fill_stats['fill_s']:.2f} s "
        f"({ff6.evaluated} points evaluated; the new geometry's: {ff.evaluated})"
    )

    # 500 pieces, everything cached
    spec4 = spec2.replace(n_trajectories=500, seed=7)
    _, t_500 = _timed(lambda: run_study(spec4, progress=False))
    print(f"500 pieces, cached flow and tables: {t_500:.2f} s ({500 / t_500:.0f} pieces/s)")

    # the Sweep page's case: 5 angles of attack x 500 pieces on the known wing
    def sweep():
        for aoa in (1.0, 3.0, 5.0, 7.0, 11.0):
            run_study(spec4.replace(flow=spec4.flow.replace(aoa_deg=aoa)), progress=False)

    _, t_sweep = _timed(sweep)
    print(f"sweep, 5 new AOAs x 500 pieces on a known wing: {t_sweep:.2f} s")

    if args.morris_r:
        from icecore.sensitivity import run_sensitivity
        from icecore.sensitivity.factors import default_factors

        sbase = spec2.replace(n_trajectories=500)
        factors = default_factors(sbase)
        res_m, t_m = _timed(
            lambda: run_sensitivity(
                sbase, factors, "morris", n=args.morris_r, report=False, png=False
            )
        )
        k = len(factors)
        print(
            f"Morris, {k} factors, r = {args.morris_r}, 500 pieces a study "
            f"({args.morris_r * (k + 1)} studies): {t_m:.1f} s"
        )

    # fast against exact at the new angle, piece by piece
    n = args.n_check
    if n < 1:
        return
    fast = res3.footprints.iloc[:n]
    spec5 = spec3.replace(n_trajectories=n, velocity_model="exact")
    exact, t_exact = _timed(lambda: run_study(spec5, progress=False).footprints)
    same = np.mean(fast["outcome"].to_numpy() == exact["outcome"].to_numpy())
    both = (fast["outcome"] == "crossed").to_numpy() & (exact["outcome"] == "crossed").to_numpy()
    d = np.hypot(
        fast["y"].to_numpy()[both] - exact["y"].to_numpy()[both],
        fast["z"].to_numpy()[both] - exact["z"].to_numpy()[both],
    )
    print(
        f"new AOA, fast vs exact, {n} pieces: same outcome {same:.1%}, crossing difference "
        f"median {np.median(d) * 1e3:.3f} mm, max {d.max() * 1e3:.2f} mm "
        f"({both.sum()} crossed in both; exact run {t_exact:.0f} s)"
    )


if __name__ == "__main__":
    with probed():
        main()
