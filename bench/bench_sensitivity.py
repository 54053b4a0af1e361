"""Morris screening throughput: 8 factors, r = 10 (90 studies of 500 pieces); prints numbers,
not pass/fail.

Reports, on the Table 3.2 case (``StudySpec`` defaults, or a spec file):

* the wall time of the whole screening (``icecore.sensitivity.run_sensitivity``, in
  process, no results folder, no report), against the issue's target of 2 minutes on this
  2-core machine;
* the overhead ratio: screening wall time / (studies x the time of one warm study of the
  base spec, flow already tabulated): what the driver (spec building, statistics, SALib)
  costs beyond the trajectories themselves;
* the projected wall time of the same screening and of a Sobol' design of base 256 over the
  same factors, here and on a 64-worker Dask cluster (``icecore sensitivity`` prints the
  same lines before it starts).

The default 8 factors are the model constants and release inputs of the default factor set
(``k_dm, cn_scale, cp_offset, contact_distance, shed_offset, angle_range, speed_range,
plate_mass``): none changes the flow, so one flow solution and fast-field table serve all
90 studies (built before the clock starts, reported apart).  ``--factors aoa speed ...``
times another choice; every distinct AOA/speed level pair then adds a flow.

Usage::

    python bench/bench_sensitivity.py [spec.toml] [--r 10] [--pieces 500] [--factors NAME ...] [--dask]
"""

from __future__ import annotations

import argparse
import time

from _probe import probed

DEFAULT_8 = [
    "k_dm",
    "cn_scale",
    "cp_offset",
    "contact_distance",
    "shed_offset",
    "angle_range",
    "speed_range",
    "plate_mass",
]
TARGET_S = 120.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("spec", nargs="?")
    ap.add_argument("--r", type=int, default=10)
    ap.add_argument("--pieces", type=int, default=500)
    ap.add_argument("--factors", nargs="+", default=DEFAULT_8)
    ap.add_argument(
        "--dask",
        action="store_true",
        help="run the studies on a 2-worker local Dask cluster instead",
    )
    args = ap.parse_args()

    from icecore.montecarlo.runner import run_study
    from icecore.sensitivity import default_factors, make_design, run_sensitivity, sample_specs
    from icecore.sensitivity.cli import format_duration, projection_lines
    from icecore.sensitivity.studies import FlowCache, project_time
    from icecore.specs import StudySpec, load_toml
    from icecore.warmup import warmup

    base = (load_toml(args.spec, StudySpec) if args.spec else StudySpec()).replace(
        n_trajectories=args.pieces
    )
    factors = default_factors(base).subset(args.factors)
    print(f"kernels ready in {warmup():.1f} s")
    print(
        f"case: {base.wing.n_chord} x {base.wing.n_span} panels, dt {base.dt:g} s, {args.pieces} pieces a study, "
        f"velocity model {base.velocity_model}; factors: {', '.join(factors.names)}"
    )
    t = time.perf_counter()
    proj, sol = project_time(base, probe_pieces=200)
    print(f"flow solve + fast-field table: {proj.flow_s:.1f} s (not in the screening's time below)")
    design = make_design(factors, "morris", args.r)
    specs = sample_specs(base, factors, design.X)
    for line in projection_lines(base, factors, design, specs, proj):
        print("  " + line)
    best_one = min(_timed(lambda: run_study(base, flow=sol)) for _ in range(2))
    print(
        f"one warm study of the base spec: {best_one:.2f} s ({args.pieces / best_one:.0f} pieces/s)"
    )
    cache = FlowCache()
    cache.put(base, sol)
    t = time.perf_counter()
    res = run_sensitivity(
        base, factors, "morris", args.r, flow_cache=cache, report=False, dask=args.dask
    )
    wall = time.perf_counter() - t
    n = design.n_runs
    print(
        f"Morris, {len(factors)} factors, r = {args.r}: {n} studies of {args.pieces} pieces in {format_duration(wall)} "
        f"({wall / n:.2f} s a study){' on Dask' if args.dask else ''}; target {TARGET_S:.0f} s: ratio {wall / TARGET_S:.2f}"
    )
    print(f"overhead ratio (screening / {n} x one warm base study): {wall / (n * best_one):.2f}")
    print(f"distinct flows in the design: {res.info['flows']}")
    for o in ("z_std", "struck_fraction"):
        d = res.indices[res.indices["output"] == o].sort_values("mu_star", ascending=False).head(3)
        print(
            f"  top mu* for {o}: "
            + ", ".join(f"{r.factor} {r.mu_star:.3g}" for r in d.itertuples())
        )


def _timed(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


if __name__ == "__main__":
    with probed():
        main()
