"""``icecore sensitivity`` and ``icecore calibrate`` (registered by :mod:`icecore.ui.cli`)."""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from icecore.progress import format_duration

__all__ = ["add_parsers", "format_duration"]

SOBOL_REFERENCE_N = 256
REFERENCE_WORKERS = 64


def _base_spec(args: argparse.Namespace):
    from icecore.specs import SpecError, StudySpec, load_toml

    if args.spec:
        try:
            spec = load_toml(args.spec, StudySpec)
        except OSError as exc:
            raise SpecError(f"cannot read spec file {args.spec!r}: {exc.strerror or exc}") from None
    else:
        spec = StudySpec()
    changes = {}
    if args.pieces is not None:
        changes["n_trajectories"] = args.pieces
    if args.seed is not None:
        changes["seed"] = args.seed
    return spec.replace(**changes) if changes else spec


def _factors(args: argparse.Namespace, spec):
    from icecore.sensitivity.factors import default_factors_path, load_factors

    path = args.factors or default_factors_path()
    fs = load_factors(path, spec)
    if getattr(args, "only", None):
        fs = fs.subset(args.only)
    return fs, path


def _bar(desc: str, total: int, unit: str):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, dynamic_ncols=True, leave=True)


def figures_seconds(n_figures: int, png: bool = True) -> float:
    """Projected seconds to write ``n_figures`` report figures: with PNGs, one exporter
    start and a render each (:data:`icecore.plots.PNG_START_S`, ``PNG_FIGURE_S``); the
    HTML alone is negligible."""
    from icecore.plots import PNG_FIGURE_S, PNG_START_S

    return PNG_START_S + n_figures * PNG_FIGURE_S if png and n_figures else 0.0


def projection_lines(spec, factors, design, specs, proj, png: bool = True) -> list[str]:
    """What the design costs here, and what a Sobol' design of base 256 would cost here and
    on a 64-worker Dask cluster; the report's figures (``png``: their PNGs too) are in
    both totals (they are written here, after the studies)."""
    from icecore.sensitivity import sensitivity_outputs
    from icecore.sensitivity.design import make_design, n_runs
    from icecore.sensitivity.report import report_figure_count
    from icecore.sensitivity.studies import count_flows, sample_specs

    flows = count_flows(specs)
    n_figs = report_figure_count(len(sensitivity_outputs(spec)))
    figs_s = figures_seconds(n_figs, png)
    lines = [
        f"design: {design.method}, {'r' if design.method == 'morris' else 'base N'} = {design.n}, {len(factors)} factors -> "
        f"{design.n_runs} studies of {spec.n_trajectories} pieces, {flows} distinct flow(s); "
        f"{n_figs} figures{' with PNGs' if png else ' (HTML only)'}",
        f"measured here: {proj.piece_s * 1e3:.2f} ms a piece on {proj.cores} core(s), {proj.flow_s:.1f} s a new flow "
        "(panel solve + fast-field table)"
        + (f"; figures ~{format_duration(figs_s)} (one PNG exporter for all)" if png else ""),
        f"projected wall time of this design: {format_duration(proj.local(design.n_runs, flows) + figs_s)} here "
        f"({proj.cores} cores), "
        f"{format_duration(proj.cluster(design.n_runs, flows, REFERENCE_WORKERS) + figs_s)} on a "
        f"{REFERENCE_WORKERS}-worker Dask cluster",
    ]
    ref = make_design(factors, "sobol", SOBOL_REFERENCE_N, seed=design.seed)
    ref_flows = count_flows(sample_specs(spec, factors, ref.X))
    runs = n_runs("sobol", SOBOL_REFERENCE_N, len(factors))
    lines.append(
        f"Sobol' base {SOBOL_REFERENCE_N} with these factors: {runs} studies, {ref_flows} distinct flow(s): "
        f"{format_duration(proj.local(runs, ref_flows) + figs_s)} on {proj.cores} cores, "
        f"{format_duration(proj.cluster(runs, ref_flows, REFERENCE_WORKERS) + figs_s)} on {REFERENCE_WORKERS} Dask workers "
        "(one core each, this machine's speed)"
    )
    return lines


def _sensitivity(args: argparse.Namespace) -> int:
    from icecore.sensitivity import run_sensitivity, sensitivity_outputs
    from icecore.sensitivity.design import make_design
    from icecore.sensitivity.studies import FlowCache, project_time, sample_specs
    from icecore.specs import SpecError
    from icecore.warmup import warmup

    spec = _base_spec(args)
    factors, fpath = _factors(args, spec)
    design = make_design(factors, args.method, args.n, levels=args.levels, seed=args.design_seed)
    specs = sample_specs(spec, factors, design.X)
    out = Path(args.out)
    print(
        f"icecore sensitivity: {args.method} over {len(factors)} factors from {fpath} -> {out}",
        flush=True,
    )
    print(f"kernels ready in {warmup():.1f} s", flush=True)
    proj, sol = project_time(spec, probe_pieces=min(200, spec.n_trajectories), threads=args.threads)
    for line in projection_lines(spec, factors, design, specs, proj, png=not args.no_png):
        print(line, flush=True)
    if args.dry_run:
        return 0
    if args.workers < 1:
        raise SpecError(f"--workers = {args.workers}: must be >= 1")
    cache = FlowCache()
    cache.put(spec, sol)
    bar = _bar("studies", design.n_runs, "study")
    # the report's figures (seconds each with PNGs) get a bar of their own once the
    # studies are done, so the studies bar does not sit full while they are written
    fig_bar = []

    def figure_progress(done: int, total: int) -> None:
        if not fig_bar:
            bar.close()
            fig_bar.append(_bar("figures", total, "figure"))
        fig_bar[0].update(done - fig_bar[0].n)

    t0 = time.perf_counter()
    try:
        res = run_sensitivity(
            spec,
            factors,
            args.method,
            args.n,
            levels=args.levels,
            seed=args.design_seed,
            out_dir=out,
            resume=args.resume,
            progress=lambda d, n: bar.update(d - bar.n),
            threads=args.threads,
            client=args.scheduler,
            dask=args.dask or bool(args.scheduler),
            n_workers=args.workers,
            png=not args.no_png,
            flow_cache=cache,
            figure_progress=figure_progress,
        )
    finally:
        bar.close()
        for b in fig_bar:
            b.close()
    print(f"{design.n_runs} studies in {format_duration(time.perf_counter() - t0)}")
    key = "mu_star" if args.method == "morris" else "ST"
    for o in sensitivity_outputs(spec):
        if o in set(res.indices["output"]):
            d = res.indices[res.indices["output"] == o].sort_values(key, ascending=False).head(3)
            print(
                f"  {o:17s} top {key}: "
                + ", ".join(f"{r.factor} {getattr(r, key):.3g}" for r in d.itertuples())
            )
    print(f"results in {out}/ (samples.parquet, indices.parquet, indices.csv, report.md, figures/)")
    return 0


def _calibrate(args: argparse.Namespace) -> int:
    from icecore.sensitivity.calibrate import calibrate, load_targets, thesis_targets_path
    from icecore.warmup import warmup

    spec = _base_spec(args)
    factors, fpath = _factors(args, spec)
    factors = factors.subset(args.fit)
    tpath = args.targets or thesis_targets_path()
    targets = load_targets(tpath)
    out = Path(args.out)
    print(
        f"icecore calibrate: fit {', '.join(factors.names)} (ranges from {fpath}) to {len(targets.targets)} statistics of "
        f"{tpath} with {spec.n_trajectories} pieces a study -> {out}",
        flush=True,
    )
    print(f"kernels ready in {warmup():.1f} s", flush=True)
    total = 1 + args.n_start + args.maxfev
    bar = _bar("evaluations", total, "study")
    best = [math.inf]

    def progress(k: int, chi2: float, values: dict) -> None:
        best[0] = min(best[0], chi2)
        bar.set_postfix_str(f"chi2 {chi2:.3g} (best {best[0]:.3g})")
        bar.update(1)

    try:
        res = calibrate(
            spec,
            factors,
            targets,
            out_dir=out,
            n_start=args.n_start,
            maxfev=args.maxfev,
            seed=args.design_seed,
            weights=args.weights,
            progress=progress,
            threads=args.threads,
        )
    finally:
        bar.close()
    print(res.summary())
    print(
        f"results in {out}/ (report.md, calibration.json, residuals.csv, evaluations.parquet, calibrated_spec.toml); "
        "CALIBRATED values: no default was changed"
    )
    return 0


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", nargs="?", help="StudySpec TOML file (default: thesis Table 3.2 case)")
    p.add_argument(
        "--factors",
        help="factors TOML file (default: icecore's documented default set, default_factors.toml)",
    )
    p.add_argument(
        "--pieces", type=int, help="pieces per study (default: the spec's n_trajectories)"
    )
    p.add_argument(
        "--seed",
        type=int,
        help="piece seed, the same in every study (common random numbers; default: the spec's)",
    )
    p.add_argument(
        "--design-seed",
        type=int,
        default=0,
        help="seed of the SALib design / the calibration's start points (default 0)",
    )
    p.add_argument("--threads", type=int, help="kernel threads in process (default: all cores)")


def add_parsers(sub) -> None:
    s = sub.add_parser(
        "sensitivity",
        help="Morris or Sobol' sensitivity of the footprint statistics to uncertain factors",
        description="Sample a Morris (--n trajectories) or Sobol'/Saltelli (--n base samples, a power of 2) design "
        "over the factors of a TOML file, run one footprint study per sample with the same piece seed "
        "(common random numbers), and write indices with bootstrap CIs, a report and figures. Prints "
        "the projected wall time first. Resumable: each sample is a study in --out.",
    )
    _common(s)
    s.add_argument("--method", choices=["morris", "sobol"], default="morris")
    s.add_argument(
        "-n",
        "--n",
        type=int,
        default=10,
        help="Morris trajectories r, or the Sobol' base sample N (default 10)",
    )
    s.add_argument("--levels", type=int, default=4, help="Morris grid levels (even; default 4)")
    s.add_argument("--only", nargs="+", metavar="FACTOR", help="use only these factors of the file")
    s.add_argument("--out", default="sensitivity", help="results folder (default: sensitivity)")
    s.add_argument("--resume", action="store_true", help="finish a design interrupted in --out")
    s.add_argument(
        "--dask", action="store_true", help="run the studies on a local Dask cluster (--workers)"
    )
    s.add_argument(
        "--workers", type=int, default=2, help="local Dask workers, one thread each (default 2)"
    )
    s.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="a running Dask scheduler (tcp://host:8786 or a scheduler file)",
    )
    s.add_argument("--no-png", action="store_true", help="HTML figures only")
    s.add_argument(
        "--dry-run",
        action="store_true",
        help="print the design and its projected wall time, run nothing",
    )
    s.set_defaults(func=_sensitivity)

    c = sub.add_parser(
        "calibrate",
        help="fit chosen factors to target statistics (result labelled calibrated)",
        description="Fit factors (ranges from the factors file) to the statistics of a targets TOML file "
        "(default: the thesis's AOA 5 deg table) by minimising the misfit weighted by each "
        "statistic's standard error; common random numbers; Sobol' start points then Nelder-Mead. "
        "Writes a CALIBRATED result; never changes a default.",
    )
    _common(c)
    c.add_argument(
        "--targets", help="targets TOML file (default: thesis_aoa5_targets.toml, thesis 3.2.1)"
    )
    c.add_argument(
        "--fit",
        nargs="+",
        default=["k_dm", "cn_scale"],
        metavar="FACTOR",
        help="factors to fit (default: k_dm cn_scale)",
    )
    c.add_argument("--n-start", type=int, default=8, help="Sobol' start points (default 8)")
    c.add_argument(
        "--maxfev", type=int, default=60, help="Nelder-Mead evaluations at most (default 60)"
    )
    c.add_argument(
        "--weights",
        choices=["fixed", "local"],
        default="fixed",
        help="standard errors weighting the misfit: at the reference point (the spec's values; default) or at each point",
    )
    c.add_argument("--out", default="calibration", help="results folder (default: calibration)")
    c.set_defaults(func=_calibrate)
