"""The ``icecore`` command: ``validate | run | reproduce | sweep | bench | sensitivity | calibrate``."""

from __future__ import annotations

import argparse
import sys
import time


def _validate(args: argparse.Namespace) -> int:
    from icecore.validation import format_table, run_all

    t0 = time.perf_counter()
    print(
        "icecore validate: flow solver against independent references"
        + (" (quick)" if args.quick else ""),
        flush=True,
    )
    rows = run_all(quick=args.quick)
    print(format_table(rows))
    print(f"\n{len(rows)} comparisons in {time.perf_counter() - t0:.1f} s")
    return 0


def _bar(desc: str, total: int, unit: str = "piece"):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, dynamic_ncols=True, leave=True)


def _progress_bar(desc: str):
    """A progress callback (done, total) that drives a tqdm bar, and a closer."""
    state = {"bar": None}

    def cb(done: int, total: int) -> None:
        if state["bar"] is None:
            state["bar"] = _bar(desc, total)
        bar = state["bar"]
        bar.update(done - bar.n)

    def close() -> None:
        if state["bar"] is not None:
            state["bar"].close()

    return cb, close


def _study_from_args(args: argparse.Namespace):
    from icecore.specs import SpecError, StudySpec, load_toml

    spec = load_toml(args.spec, StudySpec) if args.spec else StudySpec()
    changes = {}
    if args.n is not None:
        changes["n_trajectories"] = args.n
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.dt is not None:
        changes["dt"] = args.dt
    shape = getattr(args, "shape", None)
    if shape is not None and shape != spec.plate.shape:
        from icecore.specs import PIECE_SPECS

        # the shape's own defaults (the TOML's piece is another shape's)
        changes["plate"] = PIECE_SPECS[shape]()
    if args.aoa is not None or args.sweep is not None:
        data = spec.model_dump(exclude_none=True)
        if args.aoa is not None:
            data["flow"]["aoa_deg"] = args.aoa
        if args.sweep is not None:
            if spec.aircraft is not None:
                raise SpecError(
                    "--sweep sets the wing-alone study's wing; an aircraft's surfaces carry "
                    "their own sweep (StudySpec.aircraft in the TOML)"
                )
            data["wing"]["sweep_deg"] = args.sweep
        data.update(changes)
        return StudySpec(**data)
    return spec.replace(**changes) if changes else spec


def _run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from icecore.montecarlo.runner import run_study
    from icecore.warmup import warmup

    spec = _study_from_args(args)
    out = Path(args.out)
    line = spec.shed.line
    along = f" along {line.start:g}-{line.end:g} m, {line.distribution}" if line is not None else ""
    body = (
        f"sweep {spec.wing.sweep_deg:g} deg{along.replace(' along', ', shed along')}"
        if spec.aircraft is None
        else f"aircraft {spec.aircraft.name!r} (shed from {spec.shed_surface_name!r}{along}, {spec.velocity_model} field)"
    )
    print(
        f"icecore run: {spec.n_trajectories} pieces, AOA {spec.flow.aoa_deg:g} deg, {body}, dt {spec.dt:g} s -> {out}",
        flush=True,
    )
    t = warmup()
    print(f"kernels ready in {t:.1f} s", flush=True)
    cb, close = _progress_bar("trajectories")
    try:
        res = run_study(
            spec,
            progress=cb,
            threads=args.threads,
            chunk_size=args.chunk_size,
            results_dir=out,
            resume=args.resume,
        )
    finally:
        close()
    counts = res.outcome_counts()
    print(", ".join(f"{k}: {v}" for k, v in counts.items()) + f"  ({res.timings['total_s']:.1f} s)")
    summary = res.stats()
    ny, bz = summary.get("normal_y"), summary.get("binormal_z")
    if ny is not None:
        print(f"P(Y): normal mean {ny.mean:.3f} m, std {ny.std:.3f} m")
    if bz is not None:
        for name in ("function1", "function2"):
            f = getattr(bz, name)
            if f is not None:
                print(f"P(Z) {name}: mean {f.mean:.3f} m, std {f.std:.3f} m")
    ing = summary.get("ingestion")
    if ing is not None:
        print(
            f"ingestion probability {ing.p:.4f} (95% {ing.method}: {ing.low:.4f} - {ing.high:.4f}), {ing.k}/{ing.n}"
        )
    if spec.aircraft is not None or args.energy_threshold is not None:
        _print_risk(res, out, args.energy_threshold)
    by_station = _write_station_risk(res, out, args.energy_threshold)
    if not args.no_figures:
        from icecore import plots

        wing = spec.wing if spec.aircraft is None else False
        figures = [
            ("footprints", plots.footprint_figure(res, wing=wing, inlet=spec.inlet)),
            ("pdf_y", plots.pdf_figure({"y": res.plane_coordinates()[0]}, axis="y")),
            ("pdf_z", plots.pdf_figure({"z": res.plane_coordinates()[1]}, axis="z")),
        ]
        if by_station is not None:
            figures.append(("risk_by_station", plots.risk_map_figure(by_station)))
        for name, fig in figures:
            plots.save_figure(fig, out / f"{name}.html", png=False)
    res.footprints.to_csv(out / "footprints.csv", index=False)
    print(f"results in {out}/ (footprints.parquet, footprints.csv, meta.json, figures)")
    return 0


def _print_risk(res, out, threshold) -> None:
    """What the pieces hit, per component and engine (``res.risk()``), printed and written
    as ``risk_outcomes.csv``, ``risk_energy.csv`` and ``risk_ingestion.csv``."""
    risk = res.risk(energy_threshold=threshold)
    pct = int(round(100 * risk.level))
    for r in risk.outcomes.itertuples():
        if r.k or r.component == "all":
            where = "" if r.component == "all" else f" {r.component}"
            print(
                f"P({r.outcome}{where}) = {r.p:.4f} ({pct}% {risk.method}: {r.low:.4f} - {r.high:.4f}), {r.k}/{r.n}"
            )
    for r in risk.energy.itertuples():
        if r.impacts and r.component == "all":
            line = f"{r.outcome} energy: median {r.median_J:.3g} J, 95th percentile {r.p95_J:.3g} J, max {r.max_J:.3g} J"
            if threshold is not None:
                line += (
                    f"; above {threshold:g} J: {r.frac_above:.3f} of them ({r.above}/{r.impacts})"
                )
            print(line)
    for name, table in (
        ("outcomes", risk.outcomes),
        ("energy", risk.energy),
        ("ingestion", risk.ingestion),
    ):
        table.to_csv(out / f"risk_{name}.csv", index=False)


def _write_station_risk(res, out, threshold):
    """The risk map along a shed line (``res.risk(by="station")``, 10 equal bins), written
    as ``risk_by_station.csv``; None (nothing written) for a study without a shed line."""
    if res.spec.shed.line is None or not len(res.footprints):
        return None
    table = res.risk(by="station", bins=10, energy_threshold=threshold)
    table.to_csv(out / "risk_by_station.csv", index=False)
    print(f"risk along the shed line: risk_by_station.csv ({table['station_lo'].nunique()} bins)")
    return table


def _reproduce(args: argparse.Namespace) -> int:
    from icecore.reproduce import reproduce
    from icecore.warmup import warmup

    warmup()
    bars = {}

    def progress(label: str, done: int, total: int) -> None:
        if label not in bars:
            # reproduce reports its studies by piece, then its report's figures
            bars[label] = _bar(label, total, "figure" if label == "figures" else "piece")
        bars[label].update(done - bars[label].n)

    try:
        report = reproduce(args.out, quick=args.quick, png=not args.no_png, progress=progress)
    finally:
        for b in bars.values():
            b.close()
    print(f"report: {report}")
    return 0


# ----------------------------------------------------------------------------- sweep
def _sweep_base(args: argparse.Namespace):
    from icecore.specs import SpecError, StudySpec, load_toml

    if args.spec:
        try:
            spec = load_toml(args.spec, StudySpec)
        except OSError as exc:
            raise SpecError(f"cannot read spec file {args.spec!r}: {exc.strerror or exc}") from None
        except UnicodeDecodeError as exc:
            raise SpecError(
                f"spec file {args.spec!r} is not UTF-8 text ({exc.reason} at byte {exc.start})"
            ) from None
    else:
        spec = StudySpec()
    changes = {k: v for k, v in (("seed", args.seed), ("dt", args.dt)) if v is not None}
    return spec.replace(**changes) if changes else spec


def _on_cluster(args: argparse.Namespace, out, run, close):
    """``run(client)`` on ``--scheduler`` (or a local cluster, client None), its failures as
    :class:`SpecError` (an unreachable scheduler, a worker that died: ``--resume``)."""
    from icecore.montecarlo import distributed as dist
    from icecore.specs import SpecError

    if args.workers < 1:
        raise SpecError(f"--workers = {args.workers}: must be >= 1")
    if not args.connect_timeout > 0:
        raise SpecError(f"--connect-timeout = {args.connect_timeout}: must be > 0 s")
    try:
        client = (
            dist.connect(args.scheduler, timeout=args.connect_timeout) if args.scheduler else None
        )
        try:
            return run(client)
        finally:
            if client is not None:
                client.close()
    except OSError as exc:  # the scheduler is unreachable or went away; a folder cannot be written
        raise SpecError(str(exc).splitlines()[0] if str(exc) else type(exc).__name__) from None
    except Exception as exc:
        if type(exc).__name__ != "KilledWorker":
            raise
        raise SpecError(
            f"a Dask worker died running a chunk ({str(exc).splitlines()[0][:200]}); the finished chunks are in "
            f"{out}/: run the same command with --resume"
        ) from None
    finally:
        close()


def _envelope(args: argparse.Namespace) -> int:
    """``icecore envelope``: one study per AOA x speed x shed line x piece size, on a Dask
    cluster or in this process; one folder per case and ``envelope.csv``."""
    import time
    from pathlib import Path

    import pandas as pd

    from icecore.montecarlo import sweep
    from icecore.specs import SpecError

    base = _sweep_base(args)
    if args.n is not None:
        base = base.replace(n_trajectories=args.n)
    lines = None
    if args.line:
        lines = []
        for text in args.line:
            try:
                a, b = (float(v) for v in text.split(":"))
            except ValueError:
                raise SpecError(f"--line {text!r}: must be START:END, span stations in m") from None
            lines.append((a, b))
    specs = sweep.envelope_specs(base, args.aoa, args.speed, lines, args.size)
    out = Path(args.out)
    n_all = sum(s.n_trajectories for s in specs.values())
    where = (
        "this process"
        if args.in_process
        else (args.scheduler or f"a local cluster of {args.workers} worker(s) on 127.0.0.1")
    )
    print(f"icecore envelope: {len(specs)} cases, {n_all:,} pieces on {where} -> {out}", flush=True)
    t0 = time.perf_counter()

    def run(client):
        return sweep.run_envelope(
            base, args.aoa, args.speed, lines, args.size, client, in_process=args.in_process,
            progress=cb, chunk_size=args.chunk_size, n_workers=args.workers, out_dir=out,
            resume=args.resume, flow_on=args.flow_on,
        )  # fmt: skip

    cb, close = _progress_bar("trajectories")
    if args.in_process:
        try:
            _, summary = run(None)
        finally:
            close()
    else:
        _, summary = _on_cluster(args, out, run, close)
    wall = time.perf_counter() - t0
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(
            summary.drop(columns=["folder"]).to_string(
                index=False, float_format=lambda v: f"{v:.4g}"
            )
        )
    print(
        f"{len(summary)} cases, {n_all:,} pieces in {wall:.1f} s ({1e3 * wall / max(n_all, 1):.3f} ms a piece) "
        f"in {out}/ (one folder per case; envelope.csv)"
    )
    return 0


def _sweep(args: argparse.Namespace) -> int:
    """``icecore sweep``: every AOA x sweep x N case on a Dask cluster, one results folder
    per case and ``summary.csv``."""
    from pathlib import Path

    base = _sweep_base(args)
    from icecore.montecarlo import sweep

    aoas = args.aoa if args.aoa else [base.flow.aoa_deg]
    sweeps = args.sweep if args.sweep else [base.wing.sweep_deg]
    ns = args.n if args.n else [base.n_trajectories]
    out = Path(args.out)
    where = args.scheduler or f"a local cluster of {args.workers} worker(s) on 127.0.0.1"
    print(
        f"icecore sweep: AOA {' '.join(f'{a:g}' for a in aoas)} deg x sweep {' '.join(f'{s:g}' for s in sweeps)} deg "
        f"x N {' '.join(str(n) for n in ns)}, dt {base.dt:g} s on {where} -> {out}",
        flush=True,
    )

    def run(client):
        return sweep.run_sweep(
            base,
            aoas,
            sweeps,
            ns,
            client,
            progress=cb,
            chunk_size=args.chunk_size,
            n_workers=args.workers,
            out_dir=out,
            resume=args.resume,
            flow_on=args.flow_on,
        )

    cb, close = _progress_bar("trajectories")
    results = _on_cluster(args, out, run, close)
    import pandas as pd

    summary = sweep.sweep_summary(results)
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(
            summary.drop(columns=["folder"]).to_string(
                index=False, float_format=lambda v: f"{v:.4f}"
            )
        )
    print(
        f"{len(results)} cases in {out}/ (one folder per case: footprints.parquet, meta.json; summary.csv)"
    )
    return 0


def _cluster_arguments(s) -> None:
    """The seed, time step and Dask options that ``sweep`` and ``envelope`` share."""
    s.add_argument("--seed", type=int, help="random seed of every case (default: the spec's, 1)")
    s.add_argument("--dt", type=float, help="time step, s")
    s.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="a running Dask scheduler, tcp://host:8786, or its scheduler file "
        "(default: start a local cluster)",
    )
    s.add_argument(
        "--workers",
        type=int,
        default=2,
        help="local-cluster worker processes, one thread each (default 2)",
    )
    s.add_argument(
        "--chunk-size", type=int, help="pieces per task (default: ~8 tasks per worker, 64 .. 1024)"
    )
    s.add_argument(
        "--flow-on",
        choices=["client", "cluster", "workers"],
        default="client",
        help="solve the flow (and its velocity tables) here and broadcast it (default), in one task per case "
        "on the cluster, or on each worker",
    )
    s.add_argument(
        "--connect-timeout",
        type=float,
        default=30.0,
        help="seconds to wait for --scheduler (default 30)",
    )


def _add_envelope_parser(sub) -> None:
    e = sub.add_parser(
        "envelope",
        help="one study per AOA x speed x shed line x piece size, on Dask or in process (envelope.csv)",
        description="Fly the study of a TOML spec (or the defaults) for every angle of attack x speed x "
        "shed line x piece size: each case N pieces (-n, default the spec's), on a local Dask cluster "
        "(--workers), a running scheduler (--scheduler) or in this process (--in-process). The flow "
        "basis makes a new AOA or speed cost no panel solve, and one fast field per lifting surface "
        "serves every shed line: the cost is the flights. Writes one folder per case and envelope.csv "
        "(outcome counts and the probability of ingestion with its 95%% interval per case).",
    )
    e.add_argument("spec", nargs="?", help="StudySpec TOML file (default: thesis Table 3.2 case)")
    e.add_argument("--aoa", type=float, nargs="+", metavar="DEG", help="angles of attack, deg")
    e.add_argument("--speed", type=float, nargs="+", metavar="M_S", help="flight speeds, m/s")
    e.add_argument(
        "--line",
        nargs="+",
        metavar="START:END",
        help="shed lines along the shed surface's leading edge, span stations in m (default: the spec's)",
    )
    e.add_argument(
        "--size",
        type=float,
        nargs="+",
        metavar="K",
        help="factors on the plate's length, width and thickness at the same density (default 1)",
    )
    e.add_argument("-n", "--n", type=int, help="pieces per case (default: the spec's)")
    e.add_argument(
        "--in-process", action="store_true", help="run the cases here, one after another (no Dask)"
    )
    _cluster_arguments(e)
    e.add_argument("--out", default="envelope", help="results folder (default: envelope)")
    e.add_argument("--resume", action="store_true", help="finish an envelope interrupted in --out")
    e.set_defaults(func=_envelope)


def _add_sweep_parser(sub) -> None:
    s = sub.add_parser(
        "sweep",
        help="run a study for every AOA x sweep x N on a Dask cluster (one folder per case + summary.csv)",
        description="Run the study of a TOML spec (or the Table 3.2 defaults) for every angle of attack x "
        "sweep x N on a Dask cluster: a local cluster on 127.0.0.1 (--workers), or a running "
        "scheduler (--scheduler tcp://host:8786). N shares pieces: max(N) pieces fly once per "
        "(AOA, sweep) and the case of N takes the first N.",
    )
    s.add_argument("spec", nargs="?", help="StudySpec TOML file (default: thesis Table 3.2 case)")
    s.add_argument(
        "--aoa",
        type=float,
        nargs="+",
        metavar="DEG",
        help="angles of attack, deg (default: the spec's)",
    )
    s.add_argument(
        "--sweep",
        type=float,
        nargs="+",
        metavar="DEG",
        help="leading-edge sweeps, deg (default: the spec's)",
    )
    s.add_argument(
        "-n",
        "--n",
        type=int,
        nargs="+",
        metavar="N",
        help="numbers of pieces (default: the spec's)",
    )
    _cluster_arguments(s)
    s.add_argument("--out", default="sweep", help="results folder (default: sweep)")
    s.add_argument(
        "--resume", action="store_true", help="finish a sweep that was interrupted in --out"
    )
    s.set_defaults(func=_sweep)


def _bench(args: argparse.Namespace) -> int:
    """A quick benchmark of this machine (the full ones, with NumPy ratios, are in bench/)."""
    import numpy as np

    from icecore.flow.solver import solve_flow
    from icecore.montecarlo.runner import flow_for, run_study
    from icecore.specs import StudySpec, WingSpec
    from icecore.warmup import warmup

    print(f"kernels ready in {warmup():.1f} s")
    spec = StudySpec(n_trajectories=args.n)
    t = time.perf_counter()
    big = solve_flow(WingSpec(n_chord=60, n_span=30), spec.flow)
    print(
        f"flow, {big.mesh.n_panels} panels: {time.perf_counter() - t:.2f} s (assemble {big.timings['assemble_s']:.2f} s, solve {big.timings['solve_s']:.2f} s)"
    )
    sol = flow_for(spec)
    pts = np.random.default_rng(0).uniform((-1, 0, -2), (7, 5, 2), size=(20000, 3))
    sol.velocity(pts[:10])
    t = time.perf_counter()
    sol.velocity(pts)
    rate = len(pts) * sol.panels.n / (time.perf_counter() - t)
    print(f"field velocity, Table 3.2 wing: {rate / 1e6:.1f} M panel-point evaluations/s")
    t = time.perf_counter()
    sol.fast_field(spec.plane_x, y_range=spec.release_y_range)
    print(f"fast field set-up: {time.perf_counter() - t:.2f} s")
    for model in ("exact", "fast"):
        s = spec.replace(velocity_model=model)
        run_study(s.replace(n_trajectories=8))
        t = time.perf_counter()
        run_study(s)
        print(
            f"trajectories, {model} field, dt {s.dt:g} s: {args.n / (time.perf_counter() - t):.0f} /s"
        )
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``icecore`` argument parser with every subcommand (the CLI reference in the docs
    is generated from it)."""
    from icecore._version import __version__

    p = argparse.ArgumentParser(
        prog="icecore", description="Ice-shedding trajectories and footprint maps."
    )
    p.add_argument("--version", action="version", version=f"icecore {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    v = sub.add_parser(
        "validate", help="compare the flow solver with independent references, print a table"
    )
    v.add_argument(
        "--quick", action="store_true", help="test-suite mesh sizes (seconds instead of a minute)"
    )
    v.set_defaults(func=_validate)

    r = sub.add_parser(
        "run", help="run a footprint study from a TOML spec (or the Table 3.2 defaults) and flags"
    )
    r.add_argument("spec", nargs="?", help="StudySpec TOML file (default: thesis Table 3.2 case)")
    r.add_argument("--out", default="results", help="results folder (default: results)")
    r.add_argument("-n", "--n", type=int, help="number of trajectories")
    r.add_argument("--aoa", type=float, help="angle of attack, deg")
    r.add_argument("--sweep", type=float, help="leading-edge sweep, deg")
    r.add_argument(
        "--seed",
        type=int,
        help="random seed: the same seed gives the same pieces (default: the spec's, 1)",
    )
    r.add_argument("--dt", type=float, help="time step, s")
    r.add_argument(
        "--shape",
        choices=["plate", "chunk", "rod", "disc"],
        help="the ice piece: plate (the thesis's), chunk (a sphere), rod or disc, at the shape's "
        "defaults unless the spec's piece is that shape (set sizes in the TOML's [StudySpec.plate])",
    )
    r.add_argument("--threads", type=int, help="kernel threads (default: all cores)")
    r.add_argument(
        "--resume", action="store_true", help="finish a run that was interrupted in --out"
    )
    r.add_argument(
        "--chunk-size",
        type=int,
        help="pieces per chunk written to --out (default: the runner's; a resumed run keeps its own)",
    )
    r.add_argument(
        "--energy-threshold",
        type=float,
        help="J: report the fraction of impacts above it (risk tables; always for an aircraft)",
    )
    r.add_argument(
        "--no-figures",
        action="store_true",
        help="skip the HTML figures (footprints, pdf_y, pdf_z, risk_by_station); the tables are written",
    )
    r.set_defaults(func=_run)

    rp = sub.add_parser(
        "reproduce", help="re-run the thesis's chapter 3.2 studies and write a comparison report"
    )
    rp.add_argument("--out", default="reproduce", help="report folder (default: reproduce)")
    rp.add_argument(
        "--quick", action="store_true", help="N = 500 / 100 instead of 5000 / 500 (a smoke test)"
    )
    rp.add_argument("--no-png", action="store_true", help="HTML figures only")
    rp.set_defaults(func=_reproduce)

    b = sub.add_parser("bench", help="a quick benchmark of this machine (full benchmarks: bench/)")
    b.add_argument("-n", "--n", type=int, default=500, help="trajectories per timing")
    b.set_defaults(func=_bench)

    _add_sweep_parser(sub)
    _add_envelope_parser(sub)
    from icecore.sensitivity.cli import add_parsers as _add_sensitivity_parsers

    _add_sensitivity_parsers(sub)  # icecore sensitivity | calibrate
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, OSError) as exc:  # SpecError, AirfoilError, a missing file: one clear line
        print(f"icecore: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("icecore: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
