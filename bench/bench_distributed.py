"""Dask runner throughput against the in-process runner; prints numbers, not pass/fail.

Reports, on the thesis's Table 3.2 case (``StudySpec`` defaults but ``n`` and ``dt``):

* trajectories per second of the in-process runner (``runner.run_study``) on 1 and 2
  kernel threads, and of ``distributed.run_study`` on a loopback ``LocalCluster`` of 1 and
  2 single-threaded workers, for each way of getting the flow to the workers
  (``flow_on = client | cluster | workers``);
* the overhead ratio: Dask wall time / in-process wall time for the same number of cores
  (1 worker vs 1 thread, 2 workers vs 2 threads), trajectories only (kernels warm, flow
  solved and its velocity tables built), and the whole call (flow included);
* the projected time for 10^6 pieces at the measured rate, and at the spec's default dt
  (rate measured on a smaller sample).

Warm runs are repeated (``--repeat``) and the fastest is kept: this machine is shared.
Each cluster is new, so a ``flow_on`` mode cannot profit from a flow another mode left in a
worker's cache.  The first Dask call on each cluster warms the workers (numba cache loads,
about 1 s) and that is reported apart.  All results are checked bitwise against the
in-process run.

Usage::

    python bench/bench_distributed.py [--n 3000] [--dt 1e-3] [--chunk-size 150] [--velocity-model fast]
"""

from __future__ import annotations

import argparse
import os
import time

from _probe import probed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=3000)
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--chunk-size", type=int, default=150)
    ap.add_argument(
        "--velocity-model", choices=["fast", "exact"], default=None, help="default: the spec's"
    )
    ap.add_argument("--modes", nargs="+", default=["client", "cluster", "workers"])
    ap.add_argument(
        "--repeat",
        type=int,
        default=3,
        help="timed repeats of each warm run; the fastest is reported (shared machine)",
    )
    args = ap.parse_args()

    import numba
    import pandas as pd

    from icecore.montecarlo import distributed as D
    from icecore.montecarlo import runner
    from icecore.specs import StudySpec
    from icecore.warmup import warmup

    changes = {"n_trajectories": args.n, "dt": args.dt, "seed": 1}
    if args.velocity_model:
        changes["velocity_model"] = args.velocity_model
    spec = StudySpec(**changes)
    print(
        f"bench_distributed: Table 3.2 case, N = {spec.n_trajectories}, dt = {spec.dt:g} s, velocity model "
        f"{spec.velocity_model}, chunks of {args.chunk_size}; {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}"
    )
    print(f"warmup (this process): {warmup():.2f} s")

    t0 = time.perf_counter()
    flow = D._prime_flow(runner.flow_for(spec), spec)
    flow_s = time.perf_counter() - t0
    print(f"flow solve + velocity tables (once per flow): {flow_s:.2f} s")

    rows = []
    inproc = {}
    ref = None
    for threads in (1, 2):
        if threads > numba.config.NUMBA_NUM_THREADS:
            continue
        walls = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            res = runner.run_study(spec, threads=threads, chunk_size=args.chunk_size, flow=flow)
            walls.append(time.perf_counter() - t0)
            ref = res.footprints if ref is None else ref
            pd.testing.assert_frame_equal(res.footprints, ref, check_exact=True)
        wall = min(walls)
        inproc[threads] = wall
        rows.append(
            (
                f"in-process, {threads} thread(s)",
                threads,
                wall,
                wall + flow_s,
                spec.n_trajectories / wall,
                "",
            )
        )

    for workers in (1, 2):
        for mode in args.modes:
            t_start = time.perf_counter()
            with D.local_client(workers) as client:
                start_s = time.perf_counter() - t_start
                warm = D.warm_workers(client)
                runner._FLOW_CACHE.clear()  # "client" mode solves the flow again here, like a fresh process
                t0 = time.perf_counter()
                res = D.run_study(spec, client, chunk_size=args.chunk_size, flow_on=mode)
                total = time.perf_counter() - t0
                pd.testing.assert_frame_equal(res.footprints, ref, check_exact=True)
                # the same study again: flows are cached where the mode keeps them (workers) or
                # travel again (client: broadcast; cluster: one task + transfers)
                walls = []
                for _ in range(args.repeat):
                    t0 = time.perf_counter()
                    D.run_study(
                        spec,
                        client,
                        chunk_size=args.chunk_size,
                        flow_on=mode,
                        flow=flow if mode == "client" else None,
                    )
                    walls.append(time.perf_counter() - t0)
                again = min(walls)
            rows.append(
                (
                    f"dask {workers} worker(s), flow_on={mode}",
                    workers,
                    again,
                    total,
                    spec.n_trajectories / again,
                    f"cluster start {start_s:.1f} s, warm {max(warm.values()):.2f} s",
                )
            )

    print(f"\n{'runner':<38} {'cores':>5} {'traj s':>8} {'call s':>8} {'traj/s':>9}  notes")
    for name, cores, traj_s, call_s, rate, note in rows:
        print(f"{name:<38} {cores:>5} {traj_s:>8.2f} {call_s:>8.2f} {rate:>9.0f}  {note}")
    print(
        f"(traj s: fastest of {args.repeat} warm calls, flow already solved where the mode keeps it; call s: the first call "
        "on a new cluster, flow solve and table build included)"
    )

    print("\noverhead ratio (dask wall / in-process wall, same cores; < 1 is faster):")
    for name, cores, traj_s, call_s, _rate, _note in rows:
        if name.startswith("dask") and cores in inproc:
            print(
                f"  {name:<36} trajectories {traj_s / inproc[cores]:.2f}   whole first call {call_s / (inproc[cores] + flow_s):.2f}"
            )

    best2 = max(
        (r for r in rows if r[1] == 2 and r[0].startswith("dask")), key=lambda r: r[4], default=None
    )
    if best2:
        rate = best2[4]
        print(
            f"\nprojected 10^6 pieces at dt = {spec.dt:g} s: {1e6 / rate / 60:.1f} min on 2 workers ({best2[0]}); "
            f"{1e6 / (rate / 2 * 32) / 60:.1f} min on 32 single-threaded workers at the same per-worker rate"
        )
    default_dt = StudySpec().dt
    if default_dt != spec.dt:
        small = spec.replace(n_trajectories=max(200, spec.n_trajectories // 5), dt=default_dt)
        t0 = time.perf_counter()
        runner.run_study(small, threads=2, chunk_size=args.chunk_size, flow=flow)
        rate_d = small.n_trajectories / (time.perf_counter() - t0)
        print(
            f"at the default dt = {default_dt:g} s (in-process, 2 threads, N = {small.n_trajectories}): {rate_d:.0f} traj/s -> "
            f"10^6 pieces in {1e6 / rate_d / 60:.1f} min on 2 cores, {1e6 / (rate_d / 2 * 32) / 60:.1f} min on 32"
        )


if __name__ == "__main__":
    with probed():
        main()
