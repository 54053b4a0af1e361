"""Monte-Carlo studies on a Dask cluster.

:func:`run_study` runs one footprint study and :func:`~icecore.montecarlo.sweep.run_sweep`
(in :mod:`icecore.montecarlo.sweep`) an AOA x sweep x N grid
on a ``dask.distributed`` cluster.  Every chunk of pieces is one task that calls
:func:`icecore.montecarlo.runner.run_chunk` on a worker with one kernel thread, so the
footprints are **bitwise identical** to the in-process
:func:`icecore.montecarlo.runner.run_study` for the same spec and seed, whatever the
number of workers or the chunk size (each piece draws from its own ``SeedSequence``
stream and is integrated alone).

How it works
------------
* **Client.**  ``client=None`` starts a private ``LocalCluster`` on the loopback interface
  (``n_workers`` processes, one thread each, no dashboard) and closes it afterwards; a
  ``distributed.Client`` runs on that cluster; a string is a scheduler address
  (``"tcp://host:8786"``) or the path of a scheduler file (``.json``).
* **Kernels.**  Before the first task every worker runs :func:`icecore.warmup` through a
  worker plugin (:class:`WarmupPlugin`, also run on workers that join later): one worker
  per host first, so that it writes numba's on-disk cache, then the rest, which load it.
  Kernels are compiled (or loaded) once per worker process, never inside a task.
* **Flow.**  ``flow_on="client"`` (default) solves the panel flow once in this process,
  builds the velocity tables the pieces fly through (``velocity_model="fast"``: a
  tabulated field, ~5 s and ~34 MB for the thesis wing; ``"exact"``: small edge tables)
  and broadcasts the ``FlowSolution`` to every worker.  The tables do not pickle: each
  worker tabulates the field again, combined from the flow basis that travels with the
  solution (its strengths), so its values are the process's to the bit.
  ``flow_on="cluster"`` solves in one task on a worker (the sweeps' flows are then built
  in parallel, and workers fetch them from each other instead of from the client);
  ``flow_on="workers"`` lets every worker solve and tabulate it itself, once
  (``flow_for`` caches it per process).  Only ``"client"`` is bitwise the in-process
  runner: on a worker the basis's dense solve runs on one BLAS thread (Dask's nanny sets
  ``OPENBLAS_NUM_THREADS=1``), which moves the doublets by ~7e-15 and the crossings by
  ~3e-15 m; ``bench/bench_distributed.py`` times the three.
* **Tasks.**  Chunks of >= 64 pieces (a task costs ~2 ms of scheduling, a 64-piece chunk
  30-100 ms of flying at dt = 1e-3), about eight per worker for load balance, at most 1024.
  At most ``3 x (worker threads)`` chunks are in flight: results are gathered as they
  finish (``as_completed``), so neither the workers nor the scheduler hold a large study.
* **Memory.**  Only footprints are kept: one row of 33 numbers per piece (257 bytes);
  no paths are recorded.  10^6 pieces hold ~250 MB on the client.
* **Results folder.**  With ``results_dir`` every finished chunk is written there as it
  arrives (``chunks/chunk-XXXXXXXXXX.parquet``, atomically), in exactly the layout of the
  in-process runner: a run killed half-way is finished by ``run_study(...,
  resume=True)`` here, by ``icecore run --resume`` or by the in-process runner, and the
  final footprints are identical to an uninterrupted run.
* **Sweeps share N.**  :func:`~icecore.montecarlo.sweep.run_sweep` flies ``max(n)`` pieces once per (aoa, sweep)
  pair and gives the case of ``n`` pieces the first ``n`` rows: piece *i* is the same
  piece in every study of the same seed, so the first ``n`` pieces of a study of N *are*
  the study of n (bitwise).  All cases' chunks share one task queue, so small cases do not
  leave workers idle.
* **Trust.**  Dask moves tasks and results between the client and the workers with
  pickle: connect only to a scheduler you control (use TLS, ``tls://``, on a shared
  network).  Files are never unpickled: results folders are Parquet and JSON, specs TOML.

Running on an existing Dask cluster
-----------------------------------
Every machine needs the same Python environment with icecore installed
(``pip install -e ".[dask]"`` or a wheel); nothing else is shipped to the workers.

By hand (one scheduler, any number of workers; give each worker one thread, icecore's
tasks are single-threaded numba kernels, and as many worker processes as cores)::

    dask-scheduler --host 0.0.0.0 --port 8786                  # on the head node
    dask-worker tcp://HEAD:8786 --nworkers 16 --nthreads 1     # on each compute node
    icecore sweep spec.toml --aoa 0 5 10 --sweep 0 30 --n 5000 \\
        --scheduler tcp://HEAD:8786 --out sweep-results

or from Python::

    from distributed import Client
    from icecore.montecarlo.distributed import run_study
    from icecore.montecarlo.sweep import run_sweep
    with Client("tcp://HEAD:8786") as client:
        res = run_study(spec, client=client, results_dir="run1")
        cases = run_sweep(spec, aoa_deg=[0, 5, 10], sweep_deg=[0, 30], n=[500, 5000],
                          client=client, out_dir="sweep1")

On a Slurm cluster with ``dask-jobqueue`` (``pip install dask-jobqueue``)::

    from dask_jobqueue import SLURMCluster
    from distributed import Client
    cluster = SLURMCluster(cores=16, processes=16, memory="32GB", walltime="02:00:00",
                           job_extra_directives=["--partition=compute"],
                           job_script_prologue=["source ~/venvs/icecore/bin/activate",
                                                "export NUMBA_CACHE_DIR=$TMPDIR/numba"])
    cluster.scale(jobs=4)                      # 4 nodes x 16 single-threaded workers
    with Client(cluster) as client:
        cases = run_sweep(spec, aoa_deg=[0, 5, 10], sweep_deg=[0, 30], n=[5000],
                          client=client, out_dir="sweep1")

(``processes == cores`` gives one thread per worker.)  A node-local ``NUMBA_CACHE_DIR``
avoids many nodes writing one cache on a shared file system.  With ``results_dir`` /
``out_dir`` on a shared disk a job that hits its wall time is finished by running the same
call again with ``resume=True`` (``icecore sweep ... --resume``).
"""

from __future__ import annotations

import hashlib
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import pandas as pd

try:
    from distributed import Client, LocalCluster, as_completed
    from distributed.comm import get_address_host
    from distributed.diagnostics.plugin import WorkerPlugin
except ImportError as exc:  # pragma: no cover - dask is an optional dependency
    raise ImportError(
        "icecore.montecarlo.distributed needs dask.distributed: pip install 'icecore[dask]'"
    ) from exc

from icecore.flow.solution import FlowSolution
from icecore.montecarlo import runner as _runner
from icecore.montecarlo.runner import (  # noqa: F401  (MIN_CHUNK, MAX_CHUNK, default_chunk_size: re-exported)
    MAX_CHUNK,
    MIN_CHUNK,
    StudyResult,
    default_chunk_size,
    flow_for,
    footprint_frame,
    read_chunk,
    run_chunk,
)
from icecore.montecarlo.sampling import field_region, sample
from icecore.progress import progress_callback, progress_close, progress_stage
from icecore.specs import SpecError, StudySpec, dumps_toml
from icecore.store import write_parquet

__all__ = [
    "run_study",
    "local_client",
    "connect",
    "warm_workers",
    "WarmupPlugin",
    "default_chunk_size",
]

Progress = Callable[[int, int], None]

CONNECT_TIMEOUT_S = 30.0


# ==================================================================== clients and workers
@contextmanager
def local_client(n_workers: int = 2, **cluster_kwargs) -> Iterator[Client]:
    """A client on a private ``LocalCluster`` bound to 127.0.0.1: ``n_workers`` processes
    with one thread each, no dashboard.  Closed on exit.  Numba's on-disk kernel cache is
    filled here (:func:`icecore.warmup`) before the workers start.

    Parameters
    ----------
    n_workers : int, default 2
        Worker processes (one thread each); must be >= 1.
    **cluster_kwargs
        Passed to ``LocalCluster`` (e.g. ``memory_limit``), overriding the defaults above.

    Yields
    ------
    distributed.Client
        A client on the cluster; client and cluster are closed when the ``with`` block
        exits.

    Raises
    ------
    SpecError
        ``n_workers`` < 1.
    """
    n_workers = int(n_workers)
    if n_workers < 1:
        raise SpecError(f"n_workers = {n_workers}: must be >= 1")
    from icecore.warmup import warmup

    warmup()  # fill numba's on-disk cache here, so the workers load it rather than race to write it
    # No dashboard; the scheduler's small HTTP server (health, metrics) on a free loopback port.
    opts = dict(
        n_workers=n_workers,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
    )
    opts.update(cluster_kwargs)
    with LocalCluster(**opts) as cluster, Client(cluster) as client:
        yield client


def connect(address: str, timeout: float = CONNECT_TIMEOUT_S) -> Client:
    """A client on a running scheduler: ``"tcp://host:port"`` (or ``tls://``...) or the
    path of a scheduler file written by ``dask-scheduler --scheduler-file``.

    Parameters
    ----------
    address : str
        Scheduler address (``"tcp://host:8786"``, ``"tls://..."``) or the path of a
        scheduler file (a name ending in ``.json`` without ``://``).  Surrounding white
        space is ignored.
    timeout : float, default 30.0
        Seconds to wait for the scheduler (:data:`CONNECT_TIMEOUT_S`).

    Returns
    -------
    distributed.Client
        A connected client; the caller closes it.

    Raises
    ------
    SpecError
        ``address`` is empty, not a string, or not a Dask address.
    FileNotFoundError
        ``address`` names a scheduler file that does not exist.
    OSError
        The scheduler cannot be reached within ``timeout`` seconds (the message names it).
    """
    if not isinstance(address, str) or not address.strip():
        raise SpecError(
            f"scheduler = {address!r}: must be an address like tcp://host:8786 or a scheduler file"
        )
    address = address.strip()
    is_file = address.endswith(".json") and "://" not in address
    if is_file and not Path(address).is_file():
        raise FileNotFoundError(f"scheduler file {address!r} does not exist")
    try:
        if is_file:
            return Client(scheduler_file=address, timeout=timeout)
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        raise OSError(
            f"cannot reach the Dask scheduler at {address!r} within {timeout:g} s ({type(exc).__name__}: {exc})"
        ) from None
    except ValueError as exc:  # malformed address ("unknown address scheme", ...)
        raise SpecError(f"scheduler = {address!r}: not a Dask scheduler address ({exc})") from None


@contextmanager
def _client_for(client, n_workers: int, timeout: float = CONNECT_TIMEOUT_S) -> Iterator[Client]:
    if client is None:
        with local_client(n_workers) as c:
            yield c
    elif isinstance(client, str):
        c = connect(client, timeout)
        try:
            yield c
        finally:
            c.close()
    else:
        yield client


_WORKER_WARMUP_S: float | None = None


def _warm_here() -> float:
    """Run :func:`icecore.warmup` once in this (worker) process; the seconds it took."""
    global _WORKER_WARMUP_S
    if _WORKER_WARMUP_S is None:
        from icecore.warmup import warmup

        _WORKER_WARMUP_S = warmup()
    return _WORKER_WARMUP_S


def _warm_report() -> float | None:
    return _WORKER_WARMUP_S


class WarmupPlugin(WorkerPlugin):
    """Runs :func:`icecore.warmup` when a worker starts (or when the plugin is registered),
    so no task ever compiles a kernel."""

    name = "icecore-warmup"

    def setup(self, worker) -> None:
        """Warm this worker process (once; later calls return at once).

        Parameters
        ----------
        worker : distributed.Worker
            The worker the plugin is set up on (Dask's plugin hook; not used).
        """
        _warm_here()


def warm_workers(client: Client) -> dict[str, float]:
    """Compile (or load from numba's cache) the kernels on every worker, and on workers that
    join later.  One worker per host goes first, so a cold cache is written once per host;
    then :class:`WarmupPlugin` is registered for the rest and for workers that join later.

    Parameters
    ----------
    client : distributed.Client
        A client on the cluster to warm.

    Returns
    -------
    dict of str to float
        The first warm-up time of each warm worker, s, keyed by worker address (workers
        warmed before keep their first time).
    """
    workers = list(client.nthreads())  # every worker (scheduler_info() may list only a few)
    report = client.run(_warm_report) if workers else {}
    cold = [addr for addr in workers if report.get(addr) is None]
    first_per_host: dict[str, str] = {}
    for addr in cold:
        first_per_host.setdefault(get_address_host(addr), addr)
    if first_per_host:
        client.run(_warm_here, workers=list(first_per_host.values()))
    if cold or not workers:  # the plugin also warms the rest, and workers that join later
        client.register_plugin(WarmupPlugin(), name=WarmupPlugin.name)
        report = client.run(_warm_report)
    return {k: float(v) for k, v in report.items() if v is not None}


def _worker_threads(client: Client) -> int:
    try:
        return max(1, int(sum(client.nthreads().values())))
    except Exception:  # pragma: no cover - a scheduler hiccup must not stop a run
        return 1


# ==================================================================== tasks
def _prime_flow(flow: FlowSolution, spec: StudySpec) -> FlowSolution:
    """Build the velocity tables the pieces will use (cached on the solution): the
    in-process flow's, and what :attr:`StudyResult.flow` holds (they do not pickle; a
    worker rebuilds them, from the flow's basis, to the bit)."""
    if spec.velocity_model == "fast":
        flow.fast_field(spec.plane_x, **field_region(spec))
    else:
        flow.exact_field()
    return flow


def _flow_task(spec: StudySpec) -> FlowSolution:
    """Task of ``flow_on="cluster"``: solve (and prime) the flow on a worker."""
    return _prime_flow(flow_for(spec), spec)


def _chunk_task(spec: StudySpec, start: int, stop: int, flow: FlowSolution | None) -> pd.DataFrame:
    """One task: the footprints of pieces ``start .. stop - 1`` on one kernel thread."""
    return run_chunk(spec, start, stop, flow if flow is not None else flow_for(spec), threads=1)


def _spec_token(spec: StudySpec) -> str:
    return hashlib.sha1(dumps_toml(spec).encode()).hexdigest()[:16]


@dataclass
class _Case:
    """One study being run: its spec, chunking, finished chunks and optional results folder."""

    spec: StudySpec
    chunk: int
    rdir: Path | None
    flow: FlowSolution | None = None
    flow_ref: object = None  # what the tasks get: a Future of the scattered flow, or None
    frames: dict[int, pd.DataFrame] = field(default_factory=dict)
    token: str = ""
    flow_s: float = 0.0

    @property
    def n(self) -> int:
        return self.spec.n_trajectories

    def starts(self) -> range:
        return range(0, self.n, self.chunk)

    def stop(self, start: int) -> int:
        return min(self.n, start + self.chunk)

    def prefix(self) -> tuple[pd.DataFrame, bool]:
        """Footprints of the finished chunks from piece 0 on, and whether that is all."""
        parts = []
        for start in self.starts():
            f = self.frames.get(start)
            if f is None:
                break
            parts.append(f)
        complete = len(parts) == len(self.starts())
        if parts:
            return pd.concat(parts, ignore_index=True), complete
        return footprint_frame(sample(self.spec, 0, 0), _runner.empty_batch()), complete


def _open_results_dir(
    spec: StudySpec, rdir: Path, chunk: int, resume: bool
) -> tuple[int, dict[int, pd.DataFrame]]:
    """The runner's results-folder protocol (same run.json and chunk files, same checks:
    :func:`~icecore.montecarlo.runner.prepare_results_dir` and
    :func:`~icecore.montecarlo.runner.read_chunk`)."""
    chunk, done = _runner.prepare_results_dir(spec, rdir, chunk, resume)
    n = spec.n_trajectories
    frames = {
        start: read_chunk(path, start, min(n, start + chunk), spec)
        for start, path in done.items()
        if start % chunk == 0 and 0 <= start < n
    }
    return chunk, frames


def _execute(
    client: Client,
    cases: list[_Case],
    progress: Progress | None,
    cancel: Callable[[], bool],
    flow_on: str,
) -> bool:
    """Run every missing chunk of every case on the cluster; False if cancelled."""
    for c in cases:
        if c.flow_ref is not None or all(s in c.frames for s in c.starts()):
            continue
        if c.flow is not None:  # flow_on = "client" (or a flow given): solved here, broadcast once
            c.flow_ref = client.scatter(c.flow, broadcast=True, hash=False)
        elif flow_on == "cluster":  # one task per flow; workers fetch it from each other
            c.flow_ref = client.submit(
                _flow_task, c.spec, key=f"icecore-flow-{c.token}", pure=False
            )
    todo = [(c, s) for c in cases for s in c.starts() if s not in c.frames]
    total = sum(c.n for c in cases)
    done = sum(len(f) for c in cases for f in c.frames.values())
    if progress:
        progress(done, total)
    queue = iter(todo)
    ac = as_completed([], with_results=True, raise_errors=False)
    in_flight: dict[object, tuple[_Case, int]] = {}
    limit, checked = 3 * _worker_threads(client), time.monotonic()

    def submit_more() -> None:
        nonlocal limit, checked
        if time.monotonic() - checked > 2.0:  # adaptive clusters grow and shrink
            limit, checked = 3 * _worker_threads(client), time.monotonic()
        while len(in_flight) < max(4, limit):
            item = next(queue, None)
            if item is None:
                return
            c, s = item
            key = f"icecore-chunk-{c.token}-{s:010d}-{c.stop(s)}"
            fut = client.submit(_chunk_task, c.spec, s, c.stop(s), c.flow_ref, key=key, pure=False)
            in_flight[fut] = item
            ac.add(fut)

    try:
        if cancel():
            return False
        submit_more()
        for fut, frame in ac:
            c, s = in_flight.pop(fut)
            if fut.status != "finished":
                fut.result()  # re-raises the task's exception (SpecError travels intact)
                raise RuntimeError(
                    f"chunk {s} of a study ended as {fut.status}"
                )  # pragma: no cover
            del fut
            c.frames[s] = frame
            if c.rdir is not None:
                write_parquet(frame, _runner.chunk_dir(c.rdir) / f"chunk-{s:010d}.parquet")
            done += len(frame)
            if progress:
                progress(done, total)
            if cancel():
                return False
            submit_more()
        return True
    finally:
        if in_flight:
            client.cancel(list(in_flight))
            in_flight.clear()
        for c in cases:
            if c.flow_ref is not None and hasattr(c.flow_ref, "release"):
                c.flow_ref.release()
                c.flow_ref = None


def _cancel_fn(cancel) -> Callable[[], bool]:
    if cancel is None:
        return lambda: False
    if isinstance(cancel, threading.Event):
        return cancel.is_set
    if callable(cancel):
        return lambda: bool(cancel())
    raise SpecError(f"cancel = {cancel!r}: must be a threading.Event or a callable")


FLOW_ON = ("client", "cluster", "workers")


def _check_flow_on(flow_on: str) -> str:
    if flow_on not in FLOW_ON:
        raise SpecError(f"flow_on = {flow_on!r}: must be one of {FLOW_ON}")
    return flow_on


def _check_chunk(chunk_size) -> int | None:
    if chunk_size is None:
        return None
    if (
        isinstance(chunk_size, bool)
        or not isinstance(chunk_size, (int, np.integer))
        or chunk_size < 1
    ):
        raise SpecError(f"chunk_size = {chunk_size!r}: must be an integer >= 1")
    return int(chunk_size)


def _prepare_case(
    spec: StudySpec,
    chunk: int,
    rdir: Path | None,
    resume: bool,
    flow: FlowSolution | None,
    flow_on: str,
) -> _Case:
    frames: dict[int, pd.DataFrame] = {}
    if rdir is not None:
        chunk, frames = _open_results_dir(spec, rdir, chunk, resume)
    case = _Case(spec, chunk, rdir, frames=frames, token=_spec_token(spec))
    if (flow_on == "client" or flow is not None) and any(s not in frames for s in case.starts()):
        t0 = time.perf_counter()
        case.flow = _prime_flow(flow or flow_for(spec), spec)
        case.flow_s = time.perf_counter() - t0
    return case


# ==================================================================== public API
def run_study(
    spec: StudySpec,
    client: Client | str | None = None,
    *,
    progress: Progress | None = None,
    chunk_size: int | None = None,
    n_workers: int = 2,
    results_dir: str | Path | None = None,
    resume: bool = False,
    cancel: threading.Event | Callable[[], bool] | None = None,
    flow: FlowSolution | None = None,
    flow_on: Literal["client", "cluster", "workers"] = "client",
) -> StudyResult:
    """Run a footprint study on a Dask cluster (same result as the in-process runner).

    Parameters
    ----------
    spec : StudySpec
    client : distributed.Client, str or None
        The cluster: a client, a scheduler address / scheduler-file path, or None for a
        private ``LocalCluster`` on 127.0.0.1 with ``n_workers`` single-threaded workers.
    progress : callable(done, total), True, False or None
        A callable is called with ``done = `` pieces finished (those read back from
        ``results_dir`` included) before the first task and after each chunk.  ``True``
        draws a ``tqdm.auto`` bar (a widget in Jupyter) with the set-up steps (cluster,
        warm-up, flow and fast field); ``None`` (default) does so in an interactive session
        only (:mod:`icecore.progress`); ``False`` reports nothing.
    chunk_size : int, optional
        Pieces per task (default :func:`default_chunk_size`).  Results do not depend on it;
        a resumed run keeps the chunk size it was started with.
    results_dir, resume :
        As for :func:`icecore.montecarlo.runner.run_study` (same folder layout, so either
        runner can resume the other's run).
    cancel : threading.Event or callable, optional
        Checked after every chunk; when set the run stops (tasks in flight are cancelled)
        and returns the finished pieces from piece 0 on with ``complete=False``; finished
        chunks beyond them stay in ``results_dir`` for a resume.
    flow : FlowSolution, optional
        A flow already solved for ``spec``; broadcast to the workers.
    flow_on : "client", "cluster" or "workers"
        Solve the flow (and build its velocity tables) here and broadcast it; in one task
        on the cluster; or once on each worker.

    Returns
    -------
    StudyResult
        Footprints in piece order; ``timings`` has ``flow_s``, ``trajectories_s``,
        ``total_s``, ``warmup_s`` (slowest worker) and ``workers``.
    """
    if not isinstance(spec, StudySpec):
        raise SpecError(f"spec must be a StudySpec, got {type(spec).__name__}")
    t0 = time.perf_counter()
    flow_on = _check_flow_on(flow_on)
    chunk_size = _check_chunk(chunk_size)
    is_cancelled = _cancel_fn(cancel)
    rdir = Path(results_dir) if results_dir is not None else None
    progress = progress_callback(progress, "Study")
    progress_stage(progress, "connecting to the cluster", 0, 3)
    with _client_for(client, n_workers) as cl:
        progress_stage(progress, "warming the workers' kernels", 1, 3)
        warm = warm_workers(cl)
        workers = max(1, len(warm) or _worker_threads(cl))
        chunk = chunk_size or default_chunk_size(spec.n_trajectories, _worker_threads(cl))
        progress_stage(progress, "solving the flow and tabulating its field", 2, 3)
        case = _prepare_case(spec, chunk, rdir, resume, flow, flow_on)
        t1 = time.perf_counter()
        _execute(cl, [case], progress, is_cancelled, flow_on)
    footprints, complete = case.prefix()
    total = time.perf_counter() - t0
    timings = {
        "flow_s": case.flow_s,
        "trajectories_s": time.perf_counter() - t1,
        "total_s": total,
        "warmup_s": max(warm.values(), default=0.0),
        "workers": workers,
    }
    result = StudyResult(spec, footprints, complete, timings, case.flow)
    if rdir is not None and complete:
        result.save(rdir)
    progress_close(progress)
    return result
