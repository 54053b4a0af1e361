"""Evaluate designs as footprint studies: one study per design row, common random numbers,
a results folder that survives a kill, in process or on a Dask cluster.

Common random numbers
---------------------
Every sample keeps the base spec's ``seed``, so piece *i* draws the same fourteen uniform
numbers in every sample (:mod:`icecore.montecarlo.sampling`); a factor that rescales a
random input (angle or speed range, span jitter) rescales the same draws.  The indices then
measure the factors, not the Monte-Carlo noise between samples; what noise remains (an
output changes discontinuously when a piece's outcome flips) shows in the index of the
``dummy`` factor, which enters nothing.

Results folder
--------------
::

    OUT/design.json                 the design (method, settings, factors TOML, X, base spec)
    OUT/samples/s-000000/           one icecore study per row (footprints.parquet, meta.json)
    OUT/samples/s-000000/statistics.json   its outputs, written last
    OUT/samples.parquet             X and every output (value and ``_se``), one row per sample
    OUT/indices.parquet, indices.csv, report.md, figures/

A sample whose ``statistics.json`` exists is not run again; a sample killed half-way is
finished from its saved chunks (the runner's own resume).  The runner's chunk files are
removed once a sample's study is saved (its footprints hold the same rows).
"""

from __future__ import annotations

import json
import math
import shutil
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from icecore._version import __version__
from icecore.cache import ByteLRU
from icecore.montecarlo.runner import chunk_dir, load_study, run_study
from icecore.sensitivity.design import Design
from icecore.sensitivity.factors import FactorError, FactorSet, loads_factors
from icecore.sensitivity.outputs import ALL_STATISTICS, study_statistics
from icecore.specs import SpecError, StudySpec, dumps_toml, loads_toml
from icecore.store import StoreError, atomic_write_bytes, read_json

__all__ = [
    "FlowCache",
    "sample_specs",
    "evaluate_specs",
    "flow_key",
    "Projection",
    "project_time",
    "open_design_dir",
    "read_design_dir",
    "count_flows",
    "stats_frame",
]

Progress = Callable[[int, int], None]
DESIGN_FORMAT = "icecore-sensitivity-1"


def flow_key(spec: StudySpec) -> str:
    """Samples with the same key share one flow solution and one fast-field table (the
    table depends on the plane and, where the spec has one, the release span range)."""
    y_range = getattr(spec, "release_y_range", None)
    # an aircraft study's flow is the aircraft's (its default wing field is not used)
    body = spec.wing if getattr(spec, "aircraft", None) is None else spec.aircraft
    return (
        body.model_dump_json()
        + spec.flow.model_dump_json()
        + f"|{spec.plane_x!r}|{spec.velocity_model}|{y_range!r}"
    )


def sample_specs(base: StudySpec, factors: FactorSet, X: np.ndarray) -> list[StudySpec]:
    """One spec per design row (all built, hence validated, before anything runs).

    Parameters
    ----------
    base : StudySpec
        The base spec (its ``seed`` is kept in every sample: common random numbers).
    factors : FactorSet
        The factors the columns of ``X`` set.
    X : (runs, len(factors)) array
        The design matrix (:attr:`Design.X`), factor values in the units of their spec
        fields.

    Returns
    -------
    list of StudySpec
        ``factors.apply(base, x)`` for every row ``x``, in row order.

    Raises
    ------
    FactorError
        The spec refuses a row's values (the message names the sample).
    """
    specs = []
    for i, x in enumerate(np.asarray(X, dtype=float)):
        try:
            specs.append(factors.apply(base, x))
        except FactorError as exc:
            raise FactorError(f"design sample {i}: {exc}") from None
    return specs


def _sample_dir(out: Path, i: int) -> Path:
    return out / "samples" / f"s-{i:06d}"


def _read_stats(folder: Path, spec: StudySpec) -> dict | None:
    f = folder / "statistics.json"
    if not f.is_file():
        return None
    info = read_json(f)
    if info.get("spec_toml") != dumps_toml(spec):
        raise StoreError(f"{f}: was written for a different spec; use another results folder")
    stats = info.get("statistics")
    if not isinstance(stats, dict):
        raise StoreError(f"{f}: no 'statistics' table")
    return {
        k: (
            float(v[0]) if v[0] is not None else math.nan,
            float(v[1]) if v[1] is not None else math.nan,
        )
        for k, v in stats.items()
    }


def _write_stats(folder: Path, spec: StudySpec, stats: dict, timings: dict) -> None:
    clean = {
        k: [None if not math.isfinite(v) else v, None if not math.isfinite(s) else s]
        for k, (v, s) in stats.items()
    }
    atomic_write_bytes(
        folder / "statistics.json",
        json.dumps(
            {
                "icecore_version": __version__,
                "spec_toml": dumps_toml(spec),
                "statistics": clean,
                "timings": timings,
            },
            indent=1,
        ).encode(),
    )


def _finish_sample(
    spec: StudySpec, folder: Path | None, flow=None, threads: int | None = None
) -> tuple[dict, dict]:
    """Run (or finish, or read back) one sample's study; its statistics and timings."""
    if folder is not None:
        got = _read_stats(folder, spec)
        if got is not None:
            return got, {}
        if (folder / "meta.json").is_file():
            try:
                res = load_study(folder)
            except (StoreError, FileNotFoundError):
                res = None
            if res is not None and res.complete and res.spec == spec:
                stats = study_statistics(res)
                _write_stats(folder, spec, stats, res.timings)
                return stats, res.timings
    # the design's own progress counts the studies: no bar per study
    res = run_study(
        spec, threads=threads, results_dir=folder, resume=True, flow=flow, progress=False
    )
    stats = study_statistics(res)
    if folder is not None:
        _write_stats(folder, spec, stats, res.timings)
        shutil.rmtree(
            chunk_dir(folder), ignore_errors=True
        )  # footprints.parquet holds the same rows
    return stats, res.timings


def _dask_task(spec_toml: str, folder: str | None) -> tuple[dict, dict]:
    spec = loads_toml(spec_toml, StudySpec)
    return _finish_sample(spec, Path(folder) if folder else None, threads=1)


class _FlowCache:
    """The last few flow solutions (with their fast-field tables) of an evaluation: a
    :class:`~icecore.cache.ByteLRU` of ``size`` entries (no byte budget: the flows are
    also in the runner's byte-bounded cache, this only keeps the few an evaluation is
    using from being evicted there)."""

    def __init__(self, size: int = 2):
        self.size = size
        self.items = ByteLRU("sensitivity flows", max_entries=size, sizeof=lambda _: 0)

    def put(self, spec: StudySpec, sol) -> None:
        """Keep an already solved flow (with its tables) for the samples that share it."""
        self.items.put(flow_key(spec), sol)

    def get(self, spec: StudySpec):
        from icecore.montecarlo.runner import flow_for

        # on a miss, the runner's per-process cache; run_study builds (and caches on it)
        # the fast-field table
        return self.items.get_or_compute(flow_key(spec), lambda: flow_for(spec))


FlowCache = _FlowCache


def evaluate_specs(
    specs: Sequence[StudySpec],
    out_dir: str | Path | None = None,
    *,
    progress: Progress | None = None,
    threads: int | None = None,
    client=None,
    dask: bool = False,
    n_workers: int = 2,
    cancel: threading.Event | Callable[[], bool] | None = None,
    flow_cache: _FlowCache | None = None,
) -> pd.DataFrame:
    """Statistics of every spec's study, one row per spec in order (``NAME`` and
    ``NAME_se`` columns for every statistic of :data:`~icecore.sensitivity.outputs.ALL_STATISTICS`).

    In process the samples run grouped by flow (one flow solve and fast-field table per
    distinct wing and flow); with ``dask=True`` (or a ``client``: a ``distributed.Client``
    or a scheduler address) every sample is one task on a single-threaded worker.  With
    ``out_dir`` each finished sample is kept there and not run again.

    Parameters
    ----------
    specs : sequence of StudySpec
        One spec per sample (:func:`sample_specs`).
    out_dir : str or path-like, optional
        The design's results folder; sample ``i`` is kept in ``samples/s-00000i/`` (see
        the module's layout).  ``None``: nothing is written.
    progress : callable(done, total), optional
        Called with the samples finished (those read back from ``out_dir`` included)
        before the first run and after each sample.
    threads : int, optional
        Kernel threads of the in-process runs (default: all cores).
    client : distributed.Client or str, optional
        A Dask client or scheduler address (or scheduler-file path); runs on the cluster.
    dask : bool, default False
        Run on a private ``LocalCluster`` of ``n_workers`` workers (when no ``client``).
    n_workers : int, default 2
        Workers of that local cluster.
    cancel : threading.Event or callable, optional
        Checked before each in-process sample and after each Dask sample; when set the
        evaluation stops.
    flow_cache : FlowCache, optional
        The in-process flow cache to use (e.g. one holding the flow of
        :func:`project_time`); default a new two-entry cache.

    Returns
    -------
    pandas.DataFrame
        One row per spec, in order; ``NAME`` and ``NAME_se`` (value and standard error)
        columns for every statistic some sample has (:func:`stats_frame`), in the units of
        :mod:`icecore.sensitivity.outputs`.

    Raises
    ------
    RuntimeError
        When ``cancel`` is set before every sample finished (the finished ones are kept in
        ``out_dir``).
    """
    n = len(specs)
    out = Path(out_dir) if out_dir is not None else None
    folders = [(_sample_dir(out, i) if out is not None else None) for i in range(n)]
    is_cancelled = (
        cancel.is_set if isinstance(cancel, threading.Event) else (cancel or (lambda: False))
    )
    stats: list[dict | None] = [None] * n
    done = 0
    # finished samples first (cheap), so progress and resume are honest
    todo = []
    for i, spec in enumerate(specs):
        got = _read_stats(folders[i], spec) if folders[i] is not None else None
        if got is not None:
            stats[i] = got
            done += 1
        else:
            todo.append(i)
    if progress:
        progress(done, n)
    todo.sort(key=lambda i: (flow_key(specs[i]), i))
    if todo and (dask or client is not None):
        done = _evaluate_dask(
            specs, folders, todo, stats, done, progress, client, n_workers, is_cancelled
        )
    else:
        cache = flow_cache or _FlowCache()
        for i in todo:
            if is_cancelled():
                break
            flow = cache.get(specs[i])
            stats[i], _ = _finish_sample(specs[i], folders[i], flow=flow, threads=threads)
            done += 1
            if progress:
                progress(done, n)
    if any(s is None for s in stats):
        raise RuntimeError(
            f"cancelled after {done} of {n} samples"
            + (f"; the finished ones are in {out}" if out else "")
        )
    return stats_frame(stats)  # type: ignore[arg-type]


def _evaluate_dask(
    specs, folders, todo, stats, done, progress, client, n_workers, is_cancelled
) -> int:
    from distributed import as_completed

    from icecore.montecarlo import distributed as dist

    def run(cl) -> int:
        nonlocal done
        dist.warm_workers(cl)
        threads = max(1, int(sum(cl.nthreads().values())))
        queue = list(todo)
        futures = {}

        def submit(k: int) -> None:
            for _ in range(k):
                if not queue:
                    return
                i = queue.pop(0)
                folder = str(folders[i]) if folders[i] is not None else None
                fut = cl.submit(
                    _dask_task,
                    dumps_toml(specs[i]),
                    folder,
                    pure=False,
                    key=f"icecore-sample-{i}-{time.time_ns()}",
                )
                futures[fut] = i

        submit(3 * threads)
        ac = as_completed(list(futures))
        for fut in ac:
            i = futures.pop(fut)
            stats[i], _ = fut.result()
            done += 1
            if progress:
                progress(done, len(specs))
            if is_cancelled():
                for f in futures:
                    f.cancel()
                break
            before = set(futures)
            submit(1)
            for f in set(futures) - before:
                ac.add(f)
        return done

    if client is None:
        with dist.local_client(n_workers) as cl:
            return run(cl)
    if isinstance(client, str):
        cl = dist.connect(client)
        try:
            return run(cl)
        finally:
            cl.close()
    return run(client)


def stats_frame(stats: Sequence[dict]) -> pd.DataFrame:
    """Rows of ``{name: (value, se)}`` as a table with ``name`` and ``name_se`` columns."""
    names = [s for s in ALL_STATISTICS if any(s in row for row in stats)]
    data = {}
    for name in names:
        data[name] = [row.get(name, (math.nan, math.nan))[0] for row in stats]
        data[name + "_se"] = [row.get(name, (math.nan, math.nan))[1] for row in stats]
    return pd.DataFrame(data)


# ------------------------------------------------------------------ design folder
def open_design_dir(out: Path, design: Design, base: StudySpec, resume: bool) -> None:
    """Write ``design.json`` into a new folder, or check that a resumed folder holds the
    same design and base spec."""
    out.mkdir(parents=True, exist_ok=True)
    f = out / "design.json"
    info = {
        "format": DESIGN_FORMAT,
        "icecore_version": __version__,
        **design.settings(),
        "factors_toml": design.factors.to_toml(),
        "base_spec_toml": dumps_toml(base),
        "X": design.X.tolist(),
    }
    if f.exists():
        if not resume:
            raise SpecError(
                f"{out} already holds a design; pass resume (--resume) to finish it, or choose another folder"
            )
        old = read_json(f, limit=500_000_000)
        if old.get("format") != DESIGN_FORMAT:
            raise StoreError(f"{f}: not an icecore sensitivity design")
        same = (
            old.get("method") == design.method
            and old.get("n") == design.n
            and old.get("base_spec_toml") == info["base_spec_toml"]
            and old.get("factors_toml") == info["factors_toml"]
            and np.array_equal(np.asarray(old.get("X"), dtype=float), design.X)
        )
        if not same:
            raise SpecError(
                f"{out}: the saved design differs (method, n, factors, base spec or samples); resume needs the same one"
            )
        return
    atomic_write_bytes(f, json.dumps(info).encode())


def read_design_dir(out: Path) -> tuple[Design, StudySpec]:
    """The design and base spec saved by :func:`open_design_dir`."""
    info = read_json(Path(out) / "design.json", limit=500_000_000)
    if info.get("format") != DESIGN_FORMAT:
        raise StoreError(f"{out}/design.json: not an icecore sensitivity design")
    base = loads_toml(info["base_spec_toml"], StudySpec)
    factors = loads_factors(info["factors_toml"], base)
    X = np.asarray(info["X"], dtype=float)
    return Design(
        factors,
        info["method"],
        int(info["n"]),
        X,
        int(info.get("levels", 4)),
        int(info.get("seed", 0)),
    ), base


# ------------------------------------------------------------------ projected time
@dataclass(frozen=True)
class Projection:
    """Measured costs of one study of the base spec on this machine, and what a design costs.

    ``piece_s``: seconds per piece with all local cores (``cores``); ``flow_s``: flow solve
    and fast-field table for one new flow; ``pieces``: pieces per sample."""

    piece_s: float
    flow_s: float
    pieces: int
    cores: int

    def local(self, runs: int, flows: int) -> float:
        """Wall seconds in process: every run's pieces, plus one flow per distinct flow.

        Parameters
        ----------
        runs : int
            Samples (studies of ``pieces`` pieces) in the design.
        flows : int
            Distinct flows among them (:func:`count_flows`).

        Returns
        -------
        float
            ``runs * pieces * piece_s + flows * flow_s``, s.
        """
        return runs * self.pieces * self.piece_s + flows * self.flow_s

    def cluster(self, runs: int, flows: int, workers: int, task_overhead_s: float = 0.005) -> float:
        """Wall seconds on ``workers`` single-threaded Dask workers of this machine's core
        speed: each worker runs ``ceil(runs / workers)`` samples at one core
        (``cores x piece_s`` a piece) and solves each distinct flow it meets once, at one
        core (``cores x flow_s``, pessimistic: the table build is partly parallel).

        Parameters
        ----------
        runs : int
            Samples in the design.
        flows : int
            Distinct flows among them (:func:`count_flows`); a worker solves at most one
            per sample it runs.
        workers : int
            Single-threaded Dask workers (>= 1).
        task_overhead_s : float, default 0.005
            Scheduling cost of one task, s.

        Returns
        -------
        float
            Projected wall time, s.
        """
        per_worker = math.ceil(runs / workers)
        flows_per_worker = min(flows, per_worker)
        one_core = self.cores
        return (
            per_worker * (self.pieces * self.piece_s * one_core + task_overhead_s)
            + flows_per_worker * self.flow_s * one_core
        )


def project_time(
    base: StudySpec, probe_pieces: int = 200, threads: int | None = None
) -> tuple[Projection, object]:
    """Time one fresh flow (solve + fast-field table) and ``probe_pieces`` pieces of the
    base spec here; returns the :class:`Projection` and the flow (reuse it).

    Parameters
    ----------
    base : StudySpec
        The base spec; its wing and flow are solved and a study of its first
        ``probe_pieces`` pieces is run (in process, nothing written).
    probe_pieces : int, default 200
        Pieces of the probe study (1 to ``base.n_trajectories``).
    threads : int, optional
        Kernel threads (default: all cores); also the ``cores`` of the projection.

    Returns
    -------
    projection : Projection
        Seconds per piece and per new flow on this machine, ``base.n_trajectories``
        pieces per sample.
    flow : FlowSolution
        The solved flow of ``base`` (with its fast-field table built), to pass on.
    """
    import os

    from icecore.flow.solver import solve_flow

    t0 = time.perf_counter()
    sol = solve_flow(base.wing, base.flow)
    solve_s = time.perf_counter() - t0
    n = max(1, min(int(probe_pieces), base.n_trajectories))
    probe = base.replace(n_trajectories=n)
    res = run_study(
        probe, flow=sol, threads=threads
    )  # builds the fast-field table on the fresh flow
    flow_s = solve_s + res.timings.get("flow_s", 0.0) + res.timings.get("field_s", 0.0)
    piece_s = res.timings.get("trajectories_s", res.timings["total_s"]) / n
    cores = int(threads or os.cpu_count() or 1)
    return Projection(piece_s, flow_s, base.n_trajectories, cores), sol


def count_flows(specs: Sequence[StudySpec]) -> int:
    """How many distinct flows (flow solutions and fast-field tables) ``specs`` need.

    Parameters
    ----------
    specs : sequence of StudySpec
        The samples' specs.

    Returns
    -------
    int
        The number of distinct flow keys: specs share a flow when their wing (or aircraft),
        flow, plane position, velocity model and release span range are the same.
    """
    return len({flow_key(s) for s in specs})
