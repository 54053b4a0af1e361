"""Many studies through one task queue: AOA x sweep x N grids (:func:`run_sweep`) and
envelopes over AOA x speed x shed line x piece size (:func:`run_envelope`), on a Dask
cluster (:mod:`icecore.montecarlo.distributed`) or, for an envelope, in this process.

With the flow basis a new AOA or speed solves nothing, and with one fast field per lifting
surface a new shed line tabulates only the cells its pieces reach: an envelope's cost is
its flights.  Every case is bitwise the study of its own spec.
"""

from __future__ import annotations

import itertools
import math
import threading
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Literal

import pandas as pd
from distributed import Client

from icecore.montecarlo.distributed import (
    Progress,
    _cancel_fn,
    _check_chunk,
    _check_flow_on,
    _client_for,
    _execute,
    _prepare_case,
    _worker_threads,
    default_chunk_size,
    warm_workers,
)
from icecore.montecarlo.result import StudyResult
from icecore.montecarlo.runner import run_study as run_in_process
from icecore.particle.trajectory import OUTCOME_NAMES
from icecore.progress import progress_callback, progress_close, progress_stage
from icecore.specs import SpecError, StudySpec
from icecore.specs.shed import ShedLineSpec
from icecore.stats.risk import proportion_interval

__all__ = [
    "run_sweep",
    "sweep_summary",
    "case_name",
    "run_envelope",
    "envelope_specs",
    "envelope_summary",
    "run_cases",
    "ENVELOPE_KEYS",
]


def run_cases(
    specs: dict,
    labels: dict,
    dirs: dict,
    client,
    n_workers: int,
    chunk_size: int | None,
    resume: bool,
    progress,
    is_cancelled: Callable[[], bool],
    flow_on: str,
) -> tuple[dict, dict[str, float], float]:
    """Fly several studies' chunks through one task queue on a Dask cluster (the engine of
    :func:`run_sweep` and :func:`run_envelope`).

    Parameters
    ----------
    specs : dict
        Case key -> :class:`StudySpec`, each validated.
    labels : dict
        Case key -> what the progress shows while its flow and field are set up.
    dirs : dict
        Case key -> its results folder, or None.
    client, n_workers, chunk_size, resume, flow_on :
        As for :func:`~icecore.montecarlo.distributed.run_study`.
    progress : callable or None
        A :func:`~icecore.progress.progress_callback`.
    is_cancelled : callable
        True to stop (the chunks in flight finish).

    Returns
    -------
    cases : dict
        Case key -> its case (``prefix()`` gives its footprints so far, ``flow`` its flow).
    warm : dict
        Worker -> its kernels' warm-up seconds.
    elapsed : float
        Seconds the flights took, all cases together.
    """
    steps = 2 + len(specs)
    progress_stage(progress, "connecting to the cluster", 0, steps)
    with _client_for(client, n_workers) as cl:
        progress_stage(progress, "warming the workers' kernels", 1, steps)
        warm = warm_workers(cl)
        n_all = sum(sp.n_trajectories for sp in specs.values())
        chunk = chunk_size or default_chunk_size(n_all, _worker_threads(cl))
        cases = {}
        what = "flow and field of" if flow_on == "client" else "case"  # else built in the tasks
        for i, (key, sp) in enumerate(specs.items()):
            progress_stage(
                progress, f"{what} {labels[key]} ({i + 1} of {len(specs)})", 2 + i, steps
            )
            cases[key] = _prepare_case(sp, chunk, dirs[key], resume, None, flow_on)
        t1 = time.perf_counter()
        _execute(cl, list(cases.values()), progress, is_cancelled, flow_on)
    return cases, warm, time.perf_counter() - t1


def case_name(aoa_deg: float, sweep_deg: float, n: int) -> str:
    """Folder name of a sweep case, e.g. ``aoa5_sweep30_n200``.

    Parameters
    ----------
    aoa_deg : float
        Angle of attack, degrees (written with up to 12 significant digits).
    sweep_deg : float
        Sweep angle, degrees.
    n : int
        Study size (trajectories).

    Returns
    -------
    str
        ``f"aoa{aoa_deg:.12g}_sweep{sweep_deg:.12g}_n{n}"``.
    """
    return f"aoa{float(aoa_deg):.12g}_sweep{float(sweep_deg):.12g}_n{int(n)}"


def _unique(values, what: str, cast) -> list:
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
        values = [values]
    out = []
    for v in values:
        if isinstance(v, bool):
            raise SpecError(f"{what} = {v!r}: must be a number")
        try:
            c = cast(v)
        except (TypeError, ValueError, OverflowError):
            raise SpecError(f"{what} = {v!r}: must be a number") from None
        if cast is int and c != v:
            raise SpecError(f"{what} = {v!r}: must be an integer")
        if c not in out:
            out.append(c)
    if not out:
        raise SpecError(f"{what}: give at least one value")
    return out


def run_sweep(
    base: StudySpec,
    aoa_deg=None,
    sweep_deg=None,
    n=None,
    client: Client | str | None = None,
    *,
    progress: Progress | None = None,
    chunk_size: int | None = None,
    n_workers: int = 2,
    out_dir: str | Path | None = None,
    resume: bool = False,
    cancel: threading.Event | Callable[[], bool] | None = None,
    flow_on: Literal["client", "cluster", "workers"] = "client",
) -> dict[tuple[float, float, int], StudyResult]:
    """Run ``base`` for every (angle of attack, sweep, number of pieces) on a Dask cluster.

    Parameters
    ----------
    base : StudySpec
        Everything but the swept values (wing, plate, seed, dt, ...).
    aoa_deg, sweep_deg : float or list of float, optional
        ``FlowSpec.aoa_deg`` and ``WingSpec.sweep_deg`` values (default: the base's).
    n : int or list of int, optional
        Study sizes (default: ``base.n_trajectories``).  ``max(n)`` pieces fly once per
        (aoa, sweep); the case of ``n`` pieces is their first ``n`` (bitwise the study of
        ``n``: piece i is the same piece in every study of one seed).
    client, chunk_size, n_workers, cancel, flow_on :
        As for :func:`run_study`; all cases' chunks share one task queue.
    progress : callable(done, total), True, False or None
        Pieces finished over all (aoa, sweep) pairs (``total = pairs x max(n)``); ``True``
        or ``None`` as for :func:`run_study` (a bar, with a set-up step per pair).
    out_dir : path, optional
        One results folder per case, :func:`case_name` (``aoa5_sweep30_n200``), readable
        with :func:`icecore.load_study`, and ``summary.csv`` (:func:`sweep_summary`).  The
        ``max(n)`` folder of each pair is also its run folder (chunks written as they
        finish); ``resume=True`` finishes an interrupted sweep.

    Returns
    -------
    dict
        ``(aoa_deg, sweep_deg, n) -> StudyResult``, in grid order (aoa, then sweep, then n).
        With ``cancel`` set, only the cases whose pieces all flew.

    Raises
    ------
    SpecError
        A grid value out of range (checked for every case before anything runs).
    """
    if not isinstance(base, StudySpec):
        raise SpecError(f"base must be a StudySpec, got {type(base).__name__}")
    t0 = time.perf_counter()
    aoas = _unique(base.flow.aoa_deg if aoa_deg is None else aoa_deg, "aoa_deg", float)
    sweeps = _unique(base.wing.sweep_deg if sweep_deg is None else sweep_deg, "sweep_deg", float)
    ns = sorted(_unique(base.n_trajectories if n is None else n, "n", int))
    n_max = ns[-1]
    flow_on = _check_flow_on(flow_on)
    chunk_size = _check_chunk(chunk_size)
    is_cancelled = _cancel_fn(cancel)
    specs: dict[tuple[float, float], StudySpec] = {}
    for a in aoas:
        for s in sweeps:
            data = base.model_dump(exclude_none=True)
            data["flow"]["aoa_deg"] = a
            data["wing"]["sweep_deg"] = s
            data["n_trajectories"] = n_max
            specs[(a, s)] = StudySpec(**data)  # validates every case first
            for k in ns[:-1]:
                StudySpec(**{**data, "n_trajectories": k})
    names = [case_name(a, s, k) for a in aoas for s in sweeps for k in ns]
    if len(set(names)) != len(names):
        raise SpecError(
            "aoa_deg / sweep_deg values too close to tell apart in folder names (12 significant digits)"
        )
    out = Path(out_dir) if out_dir is not None else None
    progress = progress_callback(progress, "Sweep")
    labels = {k: f"AOA {k[0]:g}°, sweep {k[1]:g}°" for k in specs}
    dirs = {k: out / case_name(*k, n_max) if out else None for k in specs}
    cases, warm, elapsed = run_cases(
        specs, labels, dirs, client, n_workers, chunk_size, resume, progress, is_cancelled, flow_on
    )
    results: dict[tuple[float, float, int], StudyResult] = {}
    for (a, s), case in cases.items():
        footprints, complete = case.prefix()
        for k in ns:
            if len(footprints) < k:
                continue
            sp = case.spec if k == n_max else case.spec.replace(n_trajectories=k)
            fp = footprints if k == n_max else footprints.iloc[:k].reset_index(drop=True)
            timings = {
                "flow_s": case.flow_s,
                "trajectories_s": elapsed,
                "total_s": time.perf_counter() - t0,
                "warmup_s": max(warm.values(), default=0.0),
                "workers": len(warm),
                "shared_with_n": n_max,
            }
            res = StudyResult(sp, fp, True, timings, case.flow)
            results[(a, s, k)] = res
            if out is not None:
                res.save(out / case_name(a, s, k))
    if out is not None and results:
        from icecore.store import atomic_write_bytes

        atomic_write_bytes(out / "summary.csv", sweep_summary(results).to_csv(index=False).encode())
    progress_close(progress)
    return results


def sweep_summary(results: dict[tuple[float, float, int], StudyResult]) -> pd.DataFrame:
    """One row per case: ``aoa_deg, sweep_deg, n``, the outcome counts, and the mean and
    standard deviation (ddof = 1; NaN with fewer than two crossings) of the crossing y and
    z, m, and the case folder name.

    Parameters
    ----------
    results : dict
        ``(aoa_deg, sweep_deg, n) -> StudyResult``, as returned by :func:`run_sweep`.

    Returns
    -------
    pandas.DataFrame
        Columns ``aoa_deg, sweep_deg, n``, the piece counts ``crossed, struck, timeout,
        diverged, ingested``, ``mean_y, std_y, mean_z, std_z`` (m; the mean NaN with no
        crossing) and ``folder`` (:func:`case_name`); one row per case, in the order of
        ``results``.
    """
    rows = []
    for (a, s, k), res in results.items():
        crossed = res.crossed
        y, z = crossed["y"].to_numpy(), crossed["z"].to_numpy()
        row = {"aoa_deg": a, "sweep_deg": s, "n": k, **res.outcome_counts()}
        row.update(
            {
                "mean_y": float(y.mean()) if y.size else math.nan,
                "std_y": float(y.std(ddof=1)) if y.size > 1 else math.nan,
                "mean_z": float(z.mean()) if z.size else math.nan,
                "std_z": float(z.std(ddof=1)) if z.size > 1 else math.nan,
                "folder": case_name(a, s, k),
            }
        )
        rows.append(row)
    cols = [
        "aoa_deg",
        "sweep_deg",
        "n",
        *OUTCOME_NAMES[1:],
        "mean_y",
        "std_y",
        "mean_z",
        "std_z",
        "folder",
    ]
    return pd.DataFrame(rows, columns=cols)


#: What an envelope case's key holds, in order (:func:`run_envelope`).
ENVELOPE_KEYS = ("aoa_deg", "speed", "line_start", "line_end", "size")


#: The length fields of the piece specs that an envelope's size factor scales.
_LENGTHS = ("length", "width", "thickness", "diameter")


def _sized(spec: StudySpec, k: float) -> StudySpec:
    """``spec`` with every length of its piece scaled by ``k`` at the same density (a given
    mass, or the plate's default, by k³)."""
    if k == 1.0:
        return spec
    p = spec.plate
    fields = type(p).model_fields
    changes = {n: getattr(p, n) * k for n in _LENGTHS if n in fields}
    if getattr(p, "mass", None) is not None or (
        "mass" in fields and getattr(p, "density", None) is None and getattr(p, "ice", None) is None
    ):
        changes["mass"] = p.mass_kg * k**3
    return spec.replace(plate=p.replace(**changes))


def envelope_specs(base: StudySpec, aoa_deg=None, speed=None, lines=None, size=None) -> dict:
    """The studies of an envelope, every one validated before anything runs.

    Parameters
    ----------
    base : StudySpec
        Everything the envelope does not vary (wing or aircraft, seed, N, dt, ...).
    aoa_deg, speed : float or list of float, optional
        ``FlowSpec.aoa_deg`` (deg) and ``FlowSpec.speed`` (m/s) values (default: the
        base's).
    lines : list of (start, end), optional
        Shed lines along the shed surface's leading edge, span stations in m, each a
        uniform :class:`~icecore.specs.ShedLineSpec` (default: the base's line, or its
        station).
    size : float or list of float, optional
        Factors on the plate's length, width and thickness, at the same density (the mass
        by the cube; default 1).

    Returns
    -------
    dict
        ``(aoa_deg, speed, line_start, line_end, size) -> StudySpec`` in grid order
        (``line_start``/``line_end`` NaN for the base's station).

    Raises
    ------
    SpecError
        A value out of range, naming it.
    """
    aoas = _unique(base.flow.aoa_deg if aoa_deg is None else aoa_deg, "aoa_deg", float)
    speeds = _unique(base.flow.speed if speed is None else speed, "speed", float)
    sizes = _unique(1.0 if size is None else size, "size", float)
    for k in sizes:
        if not 0.05 <= k <= 20.0:
            raise SpecError(f"size = {k:g}: must be within [0.05, 20] (a factor on the plate)")
    if lines is None:
        line = base.shed.line
        spans = [(line.start, line.end) if line else (float("nan"), float("nan"))]
    else:
        spans = []
        for item in lines:
            try:
                a, b = (float(v) for v in item)
            except (TypeError, ValueError):
                raise SpecError(f"lines: {item!r} must be a (start, end) pair, m") from None
            if (a, b) not in spans:
                spans.append((a, b))
        if not spans:
            raise SpecError("lines: give at least one (start, end) pair")
    specs = {}
    for a, u, (y0, y1), k in itertools.product(aoas, speeds, spans, sizes):
        sp = base.replace(flow=base.flow.replace(aoa_deg=a, speed=u))
        if lines is not None:
            sp = sp.replace(shed=sp.shed.replace(line=ShedLineSpec(start=y0, end=y1)))
        specs[(a, u, y0, y1, k)] = _sized(sp, k)
    return specs


def run_envelope(
    base: StudySpec,
    aoa_deg=None,
    speed=None,
    lines=None,
    size=None,
    client: Client | str | None = None,
    *,
    in_process: bool = False,
    progress: Progress | bool | None = None,
    chunk_size: int | None = None,
    n_workers: int = 2,
    out_dir: str | Path | None = None,
    resume: bool = False,
    cancel: threading.Event | Callable[[], bool] | None = None,
    flow_on: Literal["client", "cluster", "workers"] = "client",
) -> tuple[dict, pd.DataFrame]:
    """Fly an envelope: one study of ``base.n_trajectories`` pieces for every angle of
    attack x speed x shed line x piece size (:func:`envelope_specs`), on a Dask cluster or,
    with ``in_process``, one after another here.

    Parameters
    ----------
    base, aoa_deg, speed, lines, size :
        As for :func:`envelope_specs`.
    client, chunk_size, n_workers, resume, cancel, flow_on :
        As for :func:`~icecore.montecarlo.distributed.run_study` (not used in process but
        ``chunk_size``, ``cancel`` and ``resume``).
    in_process : bool
        Run the cases in this process (:func:`icecore.run_study`), one after another.
    progress : callable(done, total), True, False or None
        Pieces finished over all cases.
    out_dir : path, optional
        One results folder per case (``case_000``, ... in grid order), readable with
        :func:`icecore.load_study`, and ``envelope.csv`` (:func:`envelope_summary`).

    Returns
    -------
    results : dict
        Case key (:data:`ENVELOPE_KEYS`) -> :class:`~icecore.montecarlo.result.StudyResult`.
    summary : pandas.DataFrame
        :func:`envelope_summary` of them.
    """
    if not isinstance(base, StudySpec):
        raise SpecError(f"base must be a StudySpec, got {type(base).__name__}")
    t0 = time.perf_counter()
    specs = envelope_specs(base, aoa_deg, speed, lines, size)
    names = {key: f"case_{i:03d}" for i, key in enumerate(specs)}
    out = Path(out_dir) if out_dir is not None else None
    dirs = {key: out / names[key] if out else None for key in specs}
    results: dict = {}
    if in_process:
        is_cancelled = _cancel_fn(cancel)
        cb = progress_callback(progress, "Envelope")
        total, done = sum(sp.n_trajectories for sp in specs.values()), 0
        for key, sp in specs.items():
            if is_cancelled():
                break
            each = None if cb is None else (lambda d, _n, before=done: cb(before + d, total))
            results[key] = run_in_process(
                sp, each or False, chunk_size=chunk_size, cancel=cancel, results_dir=dirs[key],
                resume=resume,
            )  # fmt: skip
            done += sp.n_trajectories
        progress_close(cb)
    else:
        flow_on = _check_flow_on(flow_on)
        chunk_size = _check_chunk(chunk_size)
        progress = progress_callback(progress, "Envelope")
        labels = {
            k: f"AOA {k[0]:g}°, {k[1]:g} m/s, line {k[2]:g}-{k[3]:g} m, size x{k[4]:g}"
            for k in specs
        }
        cases, warm, elapsed = run_cases(
            specs, labels, dirs, client, n_workers, chunk_size, resume, progress,
            _cancel_fn(cancel), flow_on,
        )  # fmt: skip
        for key, case in cases.items():
            footprints, complete = case.prefix()
            if not complete:
                continue
            timings = {
                "flow_s": case.flow_s,
                "trajectories_s": elapsed,
                "total_s": time.perf_counter() - t0,
                "warmup_s": max(warm.values(), default=0.0),
                "workers": len(warm),
            }
            results[key] = StudyResult(case.spec, footprints, True, timings, case.flow)
            if out is not None:
                results[key].save(dirs[key])
        progress_close(progress)
    summary = envelope_summary(results, names)
    if out is not None and results:
        from icecore.store import atomic_write_bytes

        atomic_write_bytes(out / "envelope.csv", summary.to_csv(index=False).encode())
    return results, summary


def envelope_summary(results: dict, names: dict | None = None) -> pd.DataFrame:
    """One row per envelope case: its key (:data:`ENVELOPE_KEYS`), N, the outcome counts,
    the probability of ingestion with its 95 % Wilson interval, and its folder.

    Parameters
    ----------
    results : dict
        Case key -> :class:`~icecore.montecarlo.result.StudyResult` (:func:`run_envelope`).
    names : dict, optional
        Case key -> folder name.

    Returns
    -------
    pandas.DataFrame
        Columns ``aoa_deg, speed, line_start, line_end, size, n``, ``crossed, struck,
        timeout, diverged, ingested``, ``p_ingested, p_low, p_high`` and ``folder``.
    """
    rows = []
    for key, res in results.items():
        counts = res.outcome_counts()
        n = len(res.footprints)
        lo, hi = proportion_interval(counts["ingested"], n)
        rows.append(
            {
                **dict(zip(ENVELOPE_KEYS, key)),
                "n": n,
                **counts,
                "p_ingested": counts["ingested"] / n if n else 0.0,
                "p_low": lo,
                "p_high": hi,
                "folder": (names or {}).get(key, ""),
            }
        )
    return pd.DataFrame(rows)
