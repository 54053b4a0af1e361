"""Peak memory of a footprint study; prints numbers, not pass/fail.

Each study runs in a fresh subprocess (so one study's peak does not hide another's) that
reports

* ``ru_maxrss`` (the process's peak resident set, Linux: KiB) once the kernels, the flow
  and its velocity tables are ready (the fixed cost), and after the study;
* the resident set just before the study and the study's own peak (the kernel's VmHWM
  mark, reset through ``/proc/self/clear_refs`` just before it), and their difference;
* the footprint table's own size, ``DataFrame.memory_usage(deep=True)`` per piece.

Runs default to 2e4 and 1e5 pieces of the Table 3.2 case at dt = 1e-3 s (a few minutes on
2 cores), then the growth per piece is fitted between them and extrapolated to 10^6 pieces.
Only footprints are kept (one row per piece); no trajectory paths are recorded, so memory
grows with N by the table alone.

Usage::

    python bench/memory_study.py [--n 20000 100000] [--dt 1e-3] [--dask]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from contextlib import nullcontext

from _probe import probed


def _status_kib(field: str) -> int:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    raise KeyError(field)


def _reset_peak() -> bool:
    """Reset the kernel's peak-RSS mark (VmHWM) of this process (Linux >= 4.0)."""
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


def child(n: int, dt: float, dask: bool) -> None:
    from icecore.montecarlo import runner
    from icecore.specs import StudySpec
    from icecore.warmup import warmup

    warmup()
    spec = StudySpec(n_trajectories=n, dt=dt, seed=1)
    from icecore.montecarlo.distributed import _prime_flow

    flow = _prime_flow(runner.flow_for(spec), spec)
    base_peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    base_rss = _status_kib("VmRSS")
    reset = _reset_peak()
    t0 = time.perf_counter()
    if dask:
        from icecore.montecarlo import distributed as D

        with D.local_client(2) as client:
            res = D.run_study(spec, client, flow=flow)
    else:
        res = runner.run_study(spec, flow=flow)
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    run_peak = _status_kib("VmHWM") if reset else peak
    fp = int(res.footprints.memory_usage(deep=True).sum())
    print(
        json.dumps(
            {
                "n": n,
                "dt": dt,
                "runner": "dask (client process)" if dask else "in-process",
                "base_peak_kib": base_peak,
                "base_rss_kib": base_rss,
                "peak_kib": peak,
                "run_peak_kib": run_peak,
                "footprint_bytes": fp,
                "wall_s": wall,
                "outcomes": res.outcome_counts(),
                "columns": len(res.footprints.columns),
            }
        )
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, nargs="+", default=[20_000, 100_000])
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument(
        "--dask",
        action="store_true",
        help="the Dask runner on a 2-worker LocalCluster (client process measured)",
    )
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.n[0], args.dt, args.dask)
        return
    print(
        f"memory_study: Table 3.2 case, dt = {args.dt:g} s, {'Dask runner' if args.dask else 'in-process runner'}, "
        f"one subprocess per study; {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}"
    )
    rows = []
    for n in args.n:
        cmd = [sys.executable, __file__, "--child", "--n", str(n), "--dt", str(args.dt)] + (
            ["--dask"] if args.dask else []
        )
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            print(p.stderr[-3000:])
            raise SystemExit(f"child for n = {n} failed")
        r = json.loads(p.stdout.strip().splitlines()[-1])
        rows.append(r)
    mib = 1024.0
    print(
        f"\n{'pieces':>8} {'ru_maxrss':>10} {'ready':>9} {'rss before':>11} {'run peak':>9} {'growth':>8} {'growth/piece':>13} "
        f"{'table/piece':>12} {'wall':>7}"
    )
    for r in rows:
        growth = max(0, r["run_peak_kib"] - r["base_rss_kib"])
        print(
            f"{r['n']:>8} {max(r['peak_kib'], r['base_peak_kib']) / mib:>8.1f}MB {r['base_peak_kib'] / mib:>7.1f}MB {r['base_rss_kib'] / mib:>9.1f}MB "
            f"{r['run_peak_kib'] / mib:>7.1f}MB {growth / mib:>6.1f}MB {growth * 1024 / r['n']:>11.0f} B "
            f"{r['footprint_bytes'] / r['n']:>10.0f} B {r['wall_s']:>6.1f}s"
        )
    print(
        "(ru_maxrss: the process's peak, max of ready and after; ready: its peak once kernels, flow and velocity tables were ready; run peak: "
        "the peak during the study alone (VmHWM reset before it); growth = run peak - rss before)"
    )
    if len(rows) >= 2:
        a, b = rows[0], rows[-1]
        ga, gb = (max(0, r["run_peak_kib"] - r["base_rss_kib"]) * 1024 for r in (a, b))
        slope = (gb - ga) / (b["n"] - a["n"])  # bytes per extra piece
        table = b["footprint_bytes"] / b["n"]
        fit = b["base_rss_kib"] * 1024 + gb + slope * (1_000_000 - b["n"])
        bound = b["base_rss_kib"] * 1024 + gb + max(slope, 2 * table) * (1_000_000 - b["n"])
        print(
            f"\nthe study's peak grows {slope:.0f} B per extra piece between N = {a['n']} and {b['n']}; extrapolated to "
            f"10^6 pieces: {fit / 2**20:.0f} MB (linear fit), {bound / 2**20:.0f} MB (bound: two copies of the "
            f"{table:.0f} B/piece table, the chunks and their concatenation); the table itself is {table * 1e6 / 2**20:.0f} MB"
        )


if __name__ == "__main__":
    # a --child run prints one JSON line for its parent: no probe there
    with nullcontext() if "--child" in sys.argv else probed():
        main()
