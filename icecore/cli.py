"""The ``icecore`` command: ``validate | run | reproduce | sweep | bench``."""
from __future__ import annotations

import argparse
import sys
import time


def _validate(args: argparse.Namespace) -> int:
    from icecore.validation import format_table, run_all

    t0 = time.perf_counter()
    print("icecore validate: flow solver against independent references" + (" (quick)" if args.quick else ""), flush=True)
    rows = run_all(quick=args.quick)
    print(format_table(rows))
    print(f"\n{len(rows)} comparisons in {time.perf_counter() - t0:.1f} s")
    return 0


def _bar(desc: str, total: int):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="piece", dynamic_ncols=True, leave=True)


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
    from icecore.specs import StudySpec, load_toml

    spec = load_toml(args.spec, StudySpec) if args.spec else StudySpec()
    changes = {}
    if args.n is not None:
        changes["n_trajectories"] = args.n
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.dt is not None:
        changes["dt"] = args.dt
    if args.aoa is not None or args.sweep is not None:
        data = spec.model_dump(exclude_none=True)
        if args.aoa is not None:
            data["flow"]["aoa_deg"] = args.aoa
        if args.sweep is not None:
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
    print(f"icecore run: {spec.n_trajectories} pieces, AOA {spec.flow.aoa_deg:g} deg, sweep {spec.wing.sweep_deg:g} deg, dt {spec.dt:g} s -> {out}", flush=True)
    t = warmup()
    print(f"kernels ready in {t:.1f} s", flush=True)
    cb, close = _progress_bar("trajectories")
    try:
        res = run_study(spec, progress=cb, threads=args.threads, results_dir=out, resume=args.resume)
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
        print(f"ingestion probability {ing.p:.4f} (95% {ing.method}: {ing.low:.4f} - {ing.high:.4f}), {ing.k}/{ing.n}")
    if not args.no_figures:
        from icecore import plots

        for name, fig in (("footprints", plots.footprint_figure(res, wing=spec.wing, inlet=spec.inlet)),
                          ("pdf_y", plots.pdf_figure({"y": res.plane_coordinates()[0]}, axis="y")),
                          ("pdf_z", plots.pdf_figure({"z": res.plane_coordinates()[1]}, axis="z"))):
            plots.save_figure(fig, out / f"{name}.html", png=False)
    res.footprints.to_csv(out / "footprints.csv", index=False)
    print(f"results in {out}/ (footprints.parquet, footprints.csv, meta.json, figures)")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from icecore.reproduce import reproduce
    from icecore.warmup import warmup

    warmup()
    bars = {}

    def progress(label: str, done: int, total: int) -> None:
        if label not in bars:
            bars[label] = _bar(label, total)
        bars[label].update(done - bars[label].n)

    try:
        report = reproduce(args.out, quick=args.quick, png=not args.no_png, progress=progress)
    finally:
        for b in bars.values():
            b.close()
    print(f"report: {report}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="icecore", description="Ice-shedding trajectories and footprint maps.")
    sub = p.add_subparsers(dest="command", required=True)
    v = sub.add_parser("validate", help="compare the flow solver with independent references, print a table")
    v.add_argument("--quick", action="store_true", help="test-suite mesh sizes (seconds instead of a minute)")
    v.set_defaults(func=_validate)

    r = sub.add_parser("run", help="run a footprint study from a TOML spec (or the Table 3.2 defaults) and flags")
    r.add_argument("spec", nargs="?", help="StudySpec TOML file (default: thesis Table 3.2 case)")
    r.add_argument("--out", default="results", help="results folder (default: results)")
    r.add_argument("-n", "--n", type=int, help="number of trajectories")
    r.add_argument("--aoa", type=float, help="angle of attack, deg")
    r.add_argument("--sweep", type=float, help="leading-edge sweep, deg")
    r.add_argument("--seed", type=int)
    r.add_argument("--dt", type=float, help="time step, s")
    r.add_argument("--threads", type=int, help="kernel threads (default: all cores)")
    r.add_argument("--resume", action="store_true", help="finish a run that was interrupted in --out")
    r.add_argument("--no-figures", action="store_true")
    r.set_defaults(func=_run)

    rp = sub.add_parser("reproduce", help="re-run the thesis's chapter 3.2 studies and write a comparison report")
    rp.add_argument("--out", default="reproduce", help="report folder (default: reproduce)")
    rp.add_argument("--quick", action="store_true", help="N = 500 / 100 instead of 5000 / 500 (a smoke test)")
    rp.add_argument("--no-png", action="store_true", help="HTML figures only")
    rp.set_defaults(func=_reproduce)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ValueError as exc:  # SpecError and friends: a clear message, no traceback
        print(f"icecore: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("icecore: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
