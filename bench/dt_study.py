"""Time-step study of the trajectory integrator on the thesis's Table 3.2 case.

Not a test: it prints a Markdown table and a recommended default dt.

Case: ``solve_flow(WingSpec(), FlowSpec())`` (NACA 0012, 5 m x 1 m, 112 x 6 panels, closed
tips, 113 m/s, AOA 5 deg), ``PlateSpec()`` (0.2122 x 0.1061 x 0.002 m, 7.6 g, default
laws), released at the leading edge of y = 3 m moved 0.01 m upstream, (-0.01, 3, 0);
each piece i draws, from its own ``SeedSequence(seed).spawn(n)[i]`` generator, its three
Euler angles uniform in [-90, 90] deg and then its three velocity components uniform in
[0, 0.7] m/s (docs/physics.md section 5, ``uniform`` recipe); plane x = 6.5 m, t_end = 1 s,
contact distance 2 mm.

Columns: crossing y, z (mean ± standard error, std) over the pieces that crossed; outcome
fractions; the median over pieces that crossed at both dt and the finest dt of the
distance between their two crossing points, and the share of pieces whose outcome
differs from the finest; wall time of the batch.

Choice rule: the coarsest dt whose mean y, mean z and std z lie within one standard error
of the finest dt's, whose crossed fraction lies within one binomial standard error, and
whose median per-piece crossing difference is below ``--tol`` (default 1 cm).

Finding (N = 1000, seed 1, Dec 2026, converged 112 x 6 mesh): every dt from 1e-3 to 2e-5
keeps the footprint statistics within one standard error of dt = 2e-5, but the per-piece
crossing converges only at first order (median difference 3.1 cm at 1e-3, 5.6 mm at 2e-4,
2.9 mm at 1e-4: about 2x per halving).  That is the model, not the integrator: the linear
spin law's sign(P), sign(Q) and the |sin beta|, |cos beta| in the chord c are not smooth, so
RK4 is locally first order wherever a body rate or an in-plane wind component changes sign
(docs/physics.md section 4).  On a smooth case RK4 shows its fourth order (see
tests/validation/test_trajectory_validation.py).  The rule picks 2e-4 s, the package's
``DEFAULT_DT``.

Usage::

    python bench/dt_study.py [--n 1000] [--seed 1] [--threads 2] [--tol 0.01]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from _probe import probed

from icecore.flow.solver import solve_flow
from icecore.particle import OUTCOME_CODES, simulate_batch
from icecore.specs import FlowSpec, PlateSpec, WingSpec

DTS = (1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5)


def initial_conditions(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Release point, velocities (n, 3) m/s and Euler angles (n, 3) deg, one spawned
    SeedSequence child per piece (angles drawn first, then velocities)."""
    euler = np.empty((n, 3))
    vel = np.empty((n, 3))
    for i, child in enumerate(np.random.SeedSequence(seed).spawn(n)):
        rng = np.random.default_rng(child)
        euler[i] = rng.uniform(-90.0, 90.0, 3)
        vel[i] = rng.uniform(0.0, 0.7, 3)
    pos = np.tile([-0.01, 3.0, 0.0], (n, 1))
    return pos, vel, euler


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument(
        "--tol", type=float, default=0.01, help="median per-piece crossing difference allowed, m"
    )
    ap.add_argument("--dts", type=float, nargs="*", default=list(DTS))
    args = ap.parse_args()

    sol = solve_flow(WingSpec(), FlowSpec())  # the converged default mesh (112 x 6)
    plate = PlateSpec()
    pos, vel, euler = initial_conditions(args.n, args.seed)
    simulate_batch(
        sol,
        plate,
        pos[:2],
        vel[:2],
        euler[:2],
        dt=1e-3,
        t_end=0.01,
        plane_x=6.5,
        y_range=(3.0, 3.0),
    )  # compile, tabulate

    dts = sorted(args.dts, reverse=True)
    runs = {}
    for dt in dts:
        t0 = time.perf_counter()
        r = simulate_batch(
            sol,
            plate,
            pos,
            vel,
            euler,
            dt=dt,
            t_end=1.0,
            plane_x=6.5,
            contact_distance=0.002,
            threads=args.threads,
            y_range=(3.0, 3.0),
        )
        runs[dt] = (r, time.perf_counter() - t0)
    fine, _ = runs[dts[-1]]
    n = args.n

    def stats(r):
        c = r.crossed
        k = int(c.sum())
        y, z = r.y[c], r.z[c]
        return dict(
            k=k,
            my=y.mean(),
            sy=y.std(ddof=1),
            ey=y.std(ddof=1) / np.sqrt(k),
            mz=z.mean(),
            sz=z.std(ddof=1),
            ez=z.std(ddof=1) / np.sqrt(k),
            esz=z.std(ddof=1) / np.sqrt(2 * (k - 1)),
        )

    sf = stats(fine)
    print(
        f"Table 3.2 case, N = {n}, seed = {args.seed}, plane x = 6.5 m, finest dt = {dts[-1]:g} s\n"
    )
    print(
        "| dt (s) | mean y (m) | std y (m) | mean z (m) | std z (m) | crossed | struck | timeout | diverged "
        "| median \\|Δ crossing\\| vs finest (m) | outcome differs | wall (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    chosen = None
    for dt in dts:
        r, wall = runs[dt]
        s = stats(r)
        f = r.fractions()
        both = r.crossed & fine.crossed
        diff = np.hypot(r.y[both] - fine.y[both], r.z[both] - fine.z[both])
        med = float(np.median(diff)) if both.any() else float("nan")
        differs = float(np.mean(r.outcome != fine.outcome))
        print(
            f"| {dt:g} | {s['my']:.4f} ± {s['ey']:.4f} | {s['sy']:.4f} | {s['mz']:.4f} ± {s['ez']:.4f} | {s['sz']:.4f} "
            f"| {f['crossed']:.3f} | {f['struck']:.3f} | {f['timeout']:.3f} | {f['diverged']:.3f} "
            f"| {med:.2e} | {differs:.3f} | {wall:.1f} |"
        )
        fc, ff = f["crossed"], fine.fractions()["crossed"]
        ok = (
            abs(s["my"] - sf["my"]) <= sf["ey"]
            and abs(s["mz"] - sf["mz"]) <= sf["ez"]
            and abs(s["sz"] - sf["sz"]) <= sf["esz"]
            and abs(fc - ff) <= np.sqrt(ff * (1 - ff) / n)
            and med <= args.tol
        )
        if ok and chosen is None:
            chosen = dt
    print()
    print(
        f"Recommended default dt: {chosen:g} s (coarsest within one standard error of dt = {dts[-1]:g} s "
        f"and median per-piece crossing difference <= {args.tol:g} m)"
        if chosen
        else "No dt met the rule."
    )
    print(f"outcome codes: {OUTCOME_CODES}")


if __name__ == "__main__":
    with probed():
        main()
