"""Fast vs exact field velocity for trajectories (issue 7), Table 3.2 case.

    python bench/bench_fast_field.py [--n 1000]

Prints: fast-field set-up time and memory; trajectories per second at the default dt for
1 and 2 threads, fast and exact in the same run; the measured error of the fast field on
the points the trajectories actually visit; the N = 5,000 study end to end on a new wing
(flow solve, fast field and trajectories, kernels warm); and a 500-piece study on a solved
flow, what the app does after a click once the flow is cached.
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np
from _probe import probed

from icecore.flow.basis import clear_basis_cache
from icecore.flow.fastfield import build_fast_field
from icecore.flow.solver import solve_flow
from icecore.montecarlo.runner import _FLOW_CACHE, flow_for, run_study
from icecore.montecarlo.sampling import sample
from icecore.particle.trajectory import simulate_batch
from icecore.specs import StudySpec, WingSpec


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1000)
    args = ap.parse_args()
    spec = StudySpec(n_trajectories=args.n)
    sol = flow_for(spec)
    yr = spec.release_y_range
    # the first build tabulates the flow basis's unit solutions (a second would only
    # combine them: docs/solver.md), so time the first, the kernels warmed on a small wing
    small = solve_flow(WingSpec(n_chord=10, n_span=3), spec.flow)
    build_fast_field(small, spec.plane_x, y_range=yr)
    t = time.perf_counter()
    fast = build_fast_field(sol, spec.plane_x, y_range=yr)
    setup = time.perf_counter() - t
    sol.cache.fast[sol.fast_field_key(spec.plane_x, 1e-3, yr)] = fast
    print(
        f"fast field: set-up {setup:.2f} s, {fast.nbytes / 1e6:.1f} MB, {fast.info['nodes']} + {fast.info.get('cluster_nodes', 0)} nodes, "
        f"{fast.info['clusters']} clusters (the whole-body levels fill as the pieces read them)"
    )
    # the pieces' first flight fills the whole-body cells they read: fill them before the
    # rates are timed, so that both thread counts fly on the same tables
    run_study(spec)
    run_study(spec.replace(n_trajectories=8, velocity_model="exact"))
    print(
        f"\n| threads | model | trajectories/s (dt = {spec.dt:g} s, N = {args.n}) | fast / exact |\n|---:|---|---:|---:|"
    )
    for threads in (1, 2):
        rates = {}
        for model in ("exact", "fast"):
            t = time.perf_counter()
            run_study(spec.replace(velocity_model=model), threads=threads)
            rates[model] = args.n / (time.perf_counter() - t)
        for model in ("exact", "fast"):
            ratio = f"{rates['fast'] / rates['exact']:.1f}x" if model == "fast" else ""
            print(f"| {threads} | {model} | {rates[model]:.0f} | {ratio} |", flush=True)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    ic = sample(spec, 0, 200)
    b = simulate_batch(
        sol,
        spec.plate,
        ic.position,
        ic.velocity,
        ic.euler_deg,
        ic.omega,
        dt=spec.dt,
        paths=True,
        record_every=1,
        y_range=yr,
    )
    pts = np.vstack([b.path(i)[:, 1:4] for i in range(b.n)])
    pts = pts[~sol.inside(pts)]
    err = np.abs(fast.velocity(pts) - sol.velocity(pts)).max(axis=1) / sol.flow.speed
    for c in fast.coverage():
        print(
            f"whole-body level h = {c['h']:g} m: {c['filled']:.1%} of its cells tabulated, "
            f"{c['flagged']:.1%} of those flagged, {c['wake_exact']:.1%} summing the wake"
        )
    print(
        f"\nerror on {len(pts)} trajectory points: max {err.max():.2e} U, median {np.median(err):.1e} U (contract {fast.tol:g} U)"
    )
    t = time.perf_counter()
    run_study(spec.replace(n_trajectories=500, seed=2))
    print(
        f"\n500 pieces on the solved flow (the app after a click, flow cached): {time.perf_counter() - t:.2f} s"
    )
    big = spec.replace(n_trajectories=5000)
    # a new wing: solve, tabulate and fly (the flow, its basis and the basis's tables gone)
    _FLOW_CACHE.clear()
    clear_basis_cache()
    t = time.perf_counter()
    res = run_study(big)
    print(
        f"\nTable 3.2 study on a new wing, N = 5000, dt = {big.dt:g} s, fast field, 2 threads: {time.perf_counter() - t:.1f} s end to end "
        f"(flow {res.timings['flow_s']:.2f} s, fast field {res.timings.get('field_s', float('nan')):.2f} s); outcomes {res.outcome_counts()}"
    )


if __name__ == "__main__":
    with probed():
        main()
