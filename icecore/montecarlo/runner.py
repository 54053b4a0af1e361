"""Monte-Carlo footprint studies: solve the flow once, release the pieces chunk by chunk.

Chunks run one after another, each in parallel over its pieces (the kernels' ``prange``);
between chunks the runner reports progress, checks for cancellation and, with a results
folder, writes the finished chunk to disk so that a killed run can be resumed.  Every piece
is a row of :attr:`StudyResult.footprints`, whatever its outcome.
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from icecore._version import __version__
from icecore.cache import ByteLRU, env_budget
from icecore.flow.solution import FlowSolution
from icecore.flow.solver import solve_flow
from icecore.montecarlo.result import (  # noqa: F401  (StudyResult, load_study, read_chunk: re-exported)
    CHUNK_HINT,
    COLUMNS,
    IMPACT_COLUMNS,
    IMPACT_DEFAULTS,
    LEGACY_COLUMNS,
    SOURCE_COLUMNS,
    TEXT_COLUMNS,
    StudyResult,
    check_footprints,
    load_study,
    read_chunk,
)
from icecore.montecarlo.sampling import InitialConditions, field_region, sample
from icecore.particle.impacts import inlet_faces
from icecore.particle.trajectory import OUTCOME_NAMES, simulate_batch
from icecore.progress import progress_callback, progress_close, progress_stage
from icecore.specs import SpecError, StudySpec, dumps_toml, loads_toml
from icecore.store import StoreError, atomic_write_bytes, read_json, write_parquet

__all__ = ["StudyResult", "run_study", "load_study", "flow_for", "footprint_frame"]

Progress = Callable[[int, int], None]

#: The flow solutions of this process's studies (with their fast-field tables), bounded in
#: bytes (``ICECORE_PROCESS_FLOW_CACHE_MB``, default 1000; an aircraft flow with its tables
#: is hundreds of MB), least recently used evicted first, the newest always kept.
_FLOW_CACHE = ByteLRU(
    "study flows",
    env_budget("ICECORE_PROCESS_FLOW_CACHE_MB", 1000),
    sizeof=lambda sol: sol.nbytes,
    keep_newest=True,
)


def flow_for(spec: StudySpec) -> FlowSolution:
    """The flow solution of a study's wing (or aircraft) and flow (built once per process
    and cached in ``_FLOW_CACHE``, bounded by its flows' bytes,
    ``ICECORE_PROCESS_FLOW_CACHE_MB`` (default 1000), least recently used evicted first,
    the newest always kept).

    The expensive part is keyed on the geometry, not on the flow: ``solve_flow`` combines
    a chordwise-wake flow from the body's cached flow basis
    (:func:`icecore.flow.basis.flow_basis`, solved once per body and wake settings), so a
    study at a new angle of attack or speed (a sweep, a sensitivity factor) costs no panel
    solve; what stays per flow here is the solution with its fast-field tables."""
    body = spec.wing if spec.aircraft is None else spec.aircraft
    key = body.model_dump_json() + spec.flow.model_dump_json()
    sol = _FLOW_CACHE.get_or_compute(key, lambda: solve_flow(body, spec.flow))
    # a flow's tables grow as pieces reach new cells: measure it again on every use
    _FLOW_CACHE.refresh(key)
    return sol


def impact_columns(ic: InitialConditions, batch, mesh=None) -> dict[str, np.ndarray]:
    """The :data:`IMPACT_COLUMNS` of a batch: what each strike hit (``batch.panel``, the
    component of that panel of ``mesh``) and how hard (speed, normal speed along the
    panel's outward normal, positive into the surface, and 1/2 m v^2)."""
    n = batch.outcome.shape[0]
    panel = getattr(batch, "panel", None)
    panel = np.full(n, -1, dtype=np.int64) if panel is None else np.asarray(panel, np.int64)
    hit = panel >= 0
    vel = batch.final_state[:, 3:6]
    speed = np.where(hit, np.linalg.norm(vel, axis=1), 0.0)
    normal = np.zeros(n)
    names = np.full(n, "", dtype=object)
    if mesh is not None and hit.any():
        normal[hit] = -np.einsum("ij,ij->i", vel[hit], mesh.normals[panel[hit]])
        names[hit] = np.asarray(mesh.component_names, dtype=object)[mesh.component[panel[hit]]]
    return {
        "component": names,
        "panel": panel,
        "impact_speed": speed,
        "impact_normal_speed": normal,
        "impact_energy": 0.5 * ic.masses * speed * speed,
    }


def footprint_frame(ic: InitialConditions, batch, mesh=None) -> pd.DataFrame:
    """One row per piece: its event (crossing, strike, ingestion, time-out, last finite
    state), what it hit and its initial conditions.  ``x, y, z, t, u .. r`` are at the
    event, so a crossed piece has ``x = plane_x`` and its crossing point in ``y, z``, and a
    struck one its centroid at first contact (within ``contact_distance`` of the surface);
    ``outcome`` says which event.  ``mesh``: the flow's mesh, which names the component
    of each strike (:data:`IMPACT_COLUMNS`)."""
    st = batch.final_state
    data = {
        "piece": ic.piece,
        "outcome": pd.Categorical.from_codes(
            batch.outcome.astype(np.int64), categories=list(OUTCOME_NAMES)
        ),
        "x": st[:, 0],
        "y": st[:, 1],
        "z": st[:, 2],
        "t": batch.final_t,
        "u": st[:, 3],
        "v": st[:, 4],
        "w": st[:, 5],
        "qw": st[:, 6],
        "qx": st[:, 7],
        "qy": st[:, 8],
        "qz": st[:, 9],
        "p": st[:, 10],
        "q": st[:, 11],
        "r": st[:, 12],
        "steps": batch.steps.astype(np.int64),
        "x0": ic.position[:, 0],
        "y0": ic.position[:, 1],
        "z0": ic.position[:, 2],
        "u0": ic.velocity[:, 0],
        "v0": ic.velocity[:, 1],
        "w0": ic.velocity[:, 2],
        "roll0": ic.euler_deg[:, 0],
        "pitch0": ic.euler_deg[:, 1],
        "yaw0": ic.euler_deg[:, 2],
        "p0": ic.omega[:, 0],
        "q0": ic.omega[:, 1],
        "r0": ic.omega[:, 2],
        "length": ic.sizes[:, 0],
        "width": ic.sizes[:, 1],
        "thickness": ic.sizes[:, 2],
        "mass": ic.masses,
        "source": np.full(len(ic.piece), ic.source, dtype=object),
        "shed_station": ic.station,
        **impact_columns(ic, batch, mesh),
    }
    frame = pd.DataFrame(data, columns=COLUMNS)
    # text whatever the length (an empty object column would stay object on pandas 3)
    for c in TEXT_COLUMNS:
        frame[c] = frame[c].astype(str)
    return frame


def fly_pieces(
    spec: StudySpec,
    start: int,
    stop: int,
    flow: FlowSolution | None = None,
    threads: int | None = None,
    paths: bool = False,
    record_every: int = 10,
):
    """Initial conditions and :class:`~icecore.particle.trajectory.BatchResult` of pieces
    ``start .. stop - 1`` of a study, flown with the study's settings and its fast field
    (the one call behind every runner and every path sample)."""
    flow = flow or flow_for(spec)
    check_release(spec, flow)
    ic = sample(spec, start, stop)
    batch = simulate_batch(
        flow,
        spec.plate,
        ic.position,
        ic.velocity,
        ic.euler_deg,
        ic.omega,
        dt=spec.dt,
        t_end=spec.t_end,
        plane_x=spec.plane_x,
        contact_distance=spec.contact_distance,
        threads=threads,
        sizes=ic.sizes,
        masses=ic.masses,
        paths=paths,
        record_every=record_every,
        velocity_model=spec.velocity_model,
        **field_region(spec),
    )
    return ic, batch


def check_release(spec: StudySpec, flow: FlowSolution) -> None:
    """Refuse an aircraft study whose pieces would start inside a body (a shed station at a
    wing root inside the fuselage, say): :class:`~icecore.specs.SpecError` naming
    ``shed`` and the component.  The shed point, both ends of the span jitter and
    :data:`~icecore.montecarlo.sampling.LINE_CHECK_POINTS` stations along a shed line
    are tested against the flow's closed surface (the strike test's own inside test).
    Then :func:`check_engines`."""
    if spec.aircraft is None:
        return
    from icecore.montecarlo.sampling import release_points, release_stations
    from icecore.particle.kernels.events import inside_body
    from icecore.particle.trajectory import nearest_panels, panel_boxes

    mesh = flow.mesh
    body = np.ascontiguousarray(mesh.corners, dtype=np.float64)
    stations = release_stations(spec)
    for k, p in enumerate(release_points(spec)):
        if inside_body(p[0], p[1], p[2], body):
            j = nearest_panels(p[None, :], body, panel_boxes(body))
            name = mesh.component_names[mesh.component[j[0]]]
            if stations.size:
                where = f"on {spec.shed_surface_name!r} at span station {stations[k]:.4g} m"
            elif spec.shed.point is not None:
                where = "(shed.point)"
            else:
                where = f"on {spec.shed_surface_name!r} at station_x = {spec.shed.station_x}"
            raise SpecError(
                f"StudySpec.shed: the release point ({p[0]:.4g}, {p[1]:.4g}, {p[2]:.4g}) m "
                f"{where} lies inside the aircraft's surface (next to {name!r}): choose a "
                "station clear of it"
            )
    check_engines(spec, mesh)


def check_engines(spec: StudySpec, mesh) -> None:
    """Refuse an aircraft study with an engine that cannot ingest: a nacelle (or a
    mirrored nacelle's copy) with no inlet-face panels left in the flow's united surface
    (``mesh.info["face"] == 1``), because its fan face lies inside another body.  Every
    aircraft study reports the ingestion of each engine (:meth:`StudyResult.risk`), so
    :class:`~icecore.specs.SpecError` names the nacelle's entry in
    ``AircraftSpec.components``."""
    from icecore.specs import NacelleSpec

    ac = spec.aircraft
    if ac is None or not ac.nacelles:
        return
    face = inlet_faces(mesh)
    with_face = {mesh.component_names[c] for c in np.unique(mesh.component[face])}
    for k, c in enumerate(ac.components):
        if not isinstance(c, NacelleSpec):
            continue
        for name in [f"{c.name}_r", f"{c.name}_l"] if c.mirror else [c.name]:
            if name not in with_face:
                raise SpecError(
                    f"AircraftSpec.components[{k}] (nacelle {name!r}): the engine has no inlet "
                    "face in the aircraft's united surface (its fan face lies inside another "
                    "body), so no piece could be ingested: move the nacelle clear of the "
                    "other components"
                )


def run_chunk(
    spec: StudySpec,
    start: int,
    stop: int,
    flow: FlowSolution | None = None,
    threads: int | None = None,
) -> pd.DataFrame:
    """Footprints of pieces ``start .. stop - 1`` (the unit of work of every runner)."""
    flow = flow or flow_for(spec)
    return footprint_frame(*fly_pieces(spec, start, stop, flow, threads), flow.mesh)


#: Fewest pieces in a default chunk: a Dask task costs ~2 ms of scheduling (under 2 % of a
#: 64-piece chunk) and an in-process chunk keeps both cores' ``prange`` busy.
MIN_CHUNK = 64
#: Most pieces in a default chunk (memory in flight, progress, cancellation latency).
MAX_CHUNK = 1024


def default_chunk_size(n: int, workers: int = 1) -> int:
    """Pieces per chunk for a study of ``n``, shared by both runners: at least 20 chunks (so
    progress is reported every few per cent) and about eight per Dask worker (load
    balance), clipped to [:data:`MIN_CHUNK`, :data:`MAX_CHUNK`].  The in-process runner
    runs one chunk at a time over all kernel threads, so it counts as one worker.  Results
    never depend on the chunk size.

    Parameters
    ----------
    n : int
        Pieces (trajectories) in the study.
    workers : int, default 1
        Dask worker threads (values below 1 count as 1).

    Returns
    -------
    int
        ``ceil(n / max(20, 8 * workers))`` clipped to [``MIN_CHUNK``, ``MAX_CHUNK``] =
        [64, 1024].
    """
    per = max(20, 8 * max(1, int(workers)))
    return int(min(max(MIN_CHUNK, math.ceil(n / per)), MAX_CHUNK))


def chunk_dir(results_dir: Path) -> Path:
    """Where a run keeps its finished chunks (shared by the in-process and Dask runners)."""
    return results_dir / "chunks"


def prepare_results_dir(
    spec: StudySpec, results_dir: Path, chunk_size: int, resume: bool
) -> tuple[int, dict[int, Path]]:
    """Create or reopen a run's results folder: returns the chunk size to use (the saved
    one when resuming) and the chunks already on disk, by first piece."""
    results_dir.mkdir(parents=True, exist_ok=True)
    manifest = results_dir / "run.json"
    done: dict[int, Path] = {}
    if manifest.exists():
        if not resume:
            raise SpecError(
                f"{results_dir} already holds a run; pass resume=True (icecore run --resume) or choose another folder"
            )
        info = read_json(manifest)
        if (
            not isinstance(info.get("spec_toml"), str)
            or not isinstance(info.get("chunk_size"), int)
            or info["chunk_size"] < 1
        ):
            raise StoreError(f"{manifest}: not an icecore run manifest (spec_toml, chunk_size)")
        try:
            saved = loads_toml(info["spec_toml"], StudySpec)
        except SpecError as exc:
            raise StoreError(f"{manifest}: {exc}") from None
        if saved != spec:
            raise SpecError(
                f"{results_dir}: the saved run has a different spec; resume needs the same spec"
            )
        chunk_size = int(info["chunk_size"])
        for f in sorted(chunk_dir(results_dir).glob("chunk-*.parquet")):
            try:
                start = int(f.stem.split("-")[1])
            except (IndexError, ValueError):
                raise StoreError(f"{f}: not a chunk file icecore wrote") from None
            done[start] = f
    else:
        atomic_write_bytes(
            manifest,
            json.dumps(
                {
                    "spec_toml": dumps_toml(spec),
                    "chunk_size": chunk_size,
                    "icecore_version": __version__,
                }
            ).encode(),
        )
    chunk_dir(results_dir).mkdir(exist_ok=True)
    return chunk_size, done


def run_study(
    spec: StudySpec,
    progress: Progress | bool | None = None,
    *,
    threads: int | None = None,
    chunk_size: int | None = None,
    cancel: threading.Event | Callable[[], bool] | None = None,
    results_dir: str | Path | None = None,
    resume: bool = False,
    flow: FlowSolution | None = None,
) -> StudyResult:
    """Run a Monte-Carlo footprint study.

    Parameters
    ----------
    spec : StudySpec
        The study: the wing or aircraft, flow, piece, shed point, sampling, collection
        plane (``plane_x``, m), number of pieces, seed, time step ``dt`` and flight time
        ``t_end`` (s).
    progress : callable(done, total), True, False or None
        A callable is called after the flow solve and the fast field's set-up
        (``done = 0``) and after every chunk.  ``True`` draws a ``tqdm.auto`` bar (a widget
        in Jupyter) with the set-up steps; ``None`` (default) does so in an interactive
        session only (:mod:`icecore.progress`); ``False`` reports nothing.
    threads : int, optional
        Kernel threads (default: all cores).  Results do not depend on it.
    chunk_size : int, optional
        Pieces per chunk (default :func:`default_chunk_size`).  Results do not depend on it.
    cancel : threading.Event or callable, optional
        Checked between chunks; when set, the run stops and returns the finished pieces
        with ``complete=False``.
    results_dir : path, optional
        Write each finished chunk there (atomically) and the final study at the end
        (:meth:`StudyResult.save`, read back by :func:`load_study`); with
        ``resume=True`` chunks already there are read back instead of re-run.
    resume : bool, default False
        Continue a run that ``results_dir`` already holds (a killed or cancelled one):
        its chunks are read back, the rest are run, with the chunk size saved there.  The
        spec must equal the saved one (:class:`SpecError` otherwise); without ``resume``
        a folder that holds a run raises :class:`SpecError`.  The result is the same as
        an uninterrupted run's.
    flow : FlowSolution, optional
        A flow already solved for ``spec.wing`` (or ``spec.aircraft``) and ``spec.flow``
        (default: solved here, from the cached flow basis where it can be).

    Returns
    -------
    StudyResult
        ``footprints`` (a :class:`pandas.DataFrame`, one row per piece in piece order:
        ``outcome`` ``"crossed"``, ``"struck"``, ``"timeout"``, ``"diverged"`` or
        ``"ingested"``; the crossing or event point ``x, y, z`` (m) at time ``t`` (s),
        the velocity ``u, v, w`` (m/s) there and the initial conditions),
        ``complete`` (False when cancelled), ``timings`` (s: ``flow_s``, ``field_s``,
        ``trajectories_s``, ``total_s``) and ``flow``; :meth:`StudyResult.stats` and
        :meth:`StudyResult.risk` summarise it.

    Raises
    ------
    SpecError
        A ``chunk_size`` below 1, or a ``results_dir`` that holds another run.

    See Also
    --------
    icecore.montecarlo.distributed.run_study : the same study on a Dask cluster.

    Examples
    --------
    >>> import icecore as ic
    >>> spec = ic.StudySpec(wing=ic.WingSpec.thesis_mesh(), n_trajectories=20)
    >>> res = ic.run_study(spec, progress=False)
    >>> len(res.footprints), res.complete
    (20, True)
    >>> res.outcome_counts()["crossed"] + res.outcome_counts()["struck"]
    20
    """
    t0 = time.perf_counter()
    progress = progress_callback(progress, "Study")
    n = spec.n_trajectories
    chunk = default_chunk_size(n) if chunk_size is None else int(chunk_size)
    if chunk < 1:
        raise SpecError(f"chunk_size = {chunk}: must be >= 1")
    done: dict[int, Path] = {}
    rdir = Path(results_dir) if results_dir is not None else None
    if rdir is not None:
        chunk, done = prepare_results_dir(spec, rdir, chunk, resume)
    progress_stage(progress, "solving the flow", 0, 2)
    flow = flow or flow_for(spec)
    t_flow = time.perf_counter() - t0
    if spec.velocity_model == "fast":
        progress_stage(progress, "tabulating the flow field (fast velocity model)", 1, 2)
        # built once per flow, plane and release region, cached on the flow
        flow.fast_field(spec.plane_x, **field_region(spec))
    t_field = time.perf_counter() - t0 - t_flow
    is_cancelled = (
        cancel.is_set if isinstance(cancel, threading.Event) else (cancel or (lambda: False))
    )
    frames: list[pd.DataFrame] = []
    finished = 0
    if progress:
        progress(0, n)
    complete = True
    for start in range(0, n, chunk):
        stop = min(n, start + chunk)
        if start in done:
            frame = read_chunk(done[start], start, stop, spec)
        else:
            if is_cancelled():
                complete = False
                break
            frame = run_chunk(spec, start, stop, flow, threads)
            if rdir is not None:
                write_parquet(frame, chunk_dir(rdir) / f"chunk-{start:010d}.parquet")
        frames.append(frame)
        finished = stop
        if progress:
            progress(finished, n)
    footprints = (
        pd.concat(frames, ignore_index=True)
        if frames
        else footprint_frame(sample(spec, 0, 0), empty_batch())
    )
    total = time.perf_counter() - t0
    timings = {
        "flow_s": t_flow,
        "field_s": t_field,
        "trajectories_s": total - t_flow - t_field,
        "total_s": total,
    }
    result = StudyResult(spec, footprints, complete, timings, flow)
    if rdir is not None and complete:
        result.save(rdir)
    progress_close(progress)
    return result


def empty_batch():
    """A batch record of zero pieces (the footprints of an empty or cancelled run)."""
    from types import SimpleNamespace

    return SimpleNamespace(
        final_state=np.empty((0, 13)),
        outcome=np.empty(0, np.int8),
        final_t=np.empty(0),
        steps=np.empty(0, np.int64),
    )
