"""What the app computes once per server process and shares between sessions, and the
rules that keep one user from taking the server (:mod:`icecore.ui.serve` does the work).

* kernels: compiled (or loaded from numba's cache) once, behind a spinner;
* flow solutions: :data:`FLOWS`, keyed on the TOML text of the study's whole geometry
  (its wing, or its aircraft: :func:`body_of`) and of its flow (one object
  shared by every session: FlowSolution is read-only once built, and its fast-field table
  is built under a lock); the expensive part, the panel solve, is keyed on the geometry
  alone: :data:`BASES` holds each wing's flow basis (:class:`icecore.FlowBasis`, the
  unit free-stream solutions), so a new angle of attack or speed is combined from it
  without a solve;
* studies: :data:`STUDIES`, keyed on the study spec's TOML text without the inlet (which
  only changes the post-processing), so moving between pages, or coming back to a case
  already run by anyone, is instant;
* statistics and trajectory samples of those studies: :data:`RESULTS`.

Every cache is bounded in **bytes** (``ICECORE_STUDY_CACHE_MB``, ``ICECORE_FLOW_CACHE_MB``,
``ICECORE_BASIS_CACHE_MB``,
``ICECORE_RESULT_CACHE_MB``, or ``[icecore]`` ``study_cache_mb`` ... in
``.streamlit/secrets.toml``), least recently used evicted first.  A study larger than
its cache's whole budget is shown to the session that ran it and offered as a download,
never stored.

Runs: each projected by :data:`COST` before it starts, refused above
:func:`run_budget_s` (``ICECORE_RUN_BUDGET_S``, default 120 s; ``ICECORE_SINGLE_USER=1``
lifts it), run in a background thread through :data:`GATE` (at most
``ICECORE_HEAVY_RUNS`` at once, default one per two cores) and shared by every session
that asks for the same study at the same time (:data:`FLIGHTS`).
"""

from __future__ import annotations

import os
import threading
import time
import weakref
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import plotly.graph_objects as go
import pyarrow as pa
import streamlit as st

import icecore as ic
from icecore.flow.basis import BASIS_CACHE, basis_key, cached_basis, uses_basis
from icecore.montecarlo.sampling import field_region
from icecore.specs import StudySpec, dumps_toml, loads_toml
from icecore.ui.serve import (
    DEFAULT_RUN_BUDGET_S,
    ByteLRU,
    CostModel,
    Flight,
    Flights,
    RunGate,
    deep_nbytes,
    heavy_run_slots,
)

SPINNER_TEXT = "Compiling the flow and trajectory kernels (first start only)…"

_TRUE = {"1", "true", "yes", "on"}


def _secret(name: str):
    """``[icecore] name`` from ``.streamlit/secrets.toml`` (None when absent)."""
    try:
        section = st.secrets.get("icecore")
    except Exception:  # noqa: BLE001 - no secrets file, or one that does not parse
        return None
    if section is None:
        return None
    try:
        return section.get(name)
    except AttributeError:
        return None


def setting(env: str, name: str, default):
    """A server setting: the environment variable ``env``, else ``[icecore] name`` in
    ``.streamlit/secrets.toml``, else ``default``."""
    v = os.environ.get(env)
    if v is not None and v.strip() != "":
        return v
    v = _secret(name)
    return default if v is None else v


def single_user() -> bool:
    """True when the server runs for one user (``ICECORE_SINGLE_USER=1`` or
    ``single_user = true``): no run budget."""
    v = setting("ICECORE_SINGLE_USER", "single_user", False)
    return str(v).strip().lower() in _TRUE if not isinstance(v, bool) else v


def run_budget_s() -> float | None:
    """The longest projected run the server starts, seconds (None in single-user mode)."""
    if single_user():
        return None
    try:
        v = float(setting("ICECORE_RUN_BUDGET_S", "run_budget_s", DEFAULT_RUN_BUDGET_S))
    except (TypeError, ValueError):
        v = DEFAULT_RUN_BUDGET_S
    return v if v > 0 else DEFAULT_RUN_BUDGET_S


def _mb(env: str, name: str, default: float) -> float:
    try:
        return float(setting(env, name, default)) * 1e6
    except (TypeError, ValueError):
        return default * 1e6


#: Footprint tables of finished studies (~260 bytes a piece): 1 GB by default.
STUDIES = ByteLRU("studies", _mb("ICECORE_STUDY_CACHE_MB", "study_cache_mb", 1000))
#: Flow solutions with their fast-field tables (~35 MB each on the default mesh).
FLOWS = ByteLRU("flows", _mb("ICECORE_FLOW_CACHE_MB", "flow_cache_mb", 1000))
#: Flow bases, one per wing and wake geometry (every AOA and speed of it without a solve):
#: the process's own basis cache, so the app and ``run_study`` share one; its budget reads
#: ``[icecore] basis_cache_mb`` too when ``ICECORE_BASIS_CACHE_MB`` is not set.
BASES = BASIS_CACHE
BASES.budget_bytes = lambda: _mb("ICECORE_BASIS_CACHE_MB", "basis_cache_mb", 500)


def _result_nbytes(value) -> int:
    """Bytes of a statistics dict, a trajectory sample, an Arrow table or a Plotly figure
    (its JSON; twice that for a :class:`SharedFigure`, whose shared ``to_dict`` holds
    about as much again)."""
    if isinstance(value, go.Figure):
        n = len(value.to_json())
        return 2 * n if isinstance(value, SharedFigure) else n
    if isinstance(value, pa.Table):
        return int(value.nbytes)
    return deep_nbytes(value)


#: Statistics, trajectory samples and figures of cached studies.
RESULTS = ByteLRU(
    "statistics, samples and figures",
    _mb("ICECORE_RESULT_CACHE_MB", "result_cache_mb", 250),
    sizeof=_result_nbytes,
)
#: Projected cost of a run from the server's measured pace.
COST = CostModel()


def _slots() -> int:
    try:
        return max(1, int(setting("ICECORE_HEAVY_RUNS", "heavy_runs", heavy_run_slots())))
    except (TypeError, ValueError):
        return heavy_run_slots()


GATE = RunGate(_slots())
FLIGHTS = Flights(GATE)

_READY = threading.Event()


@st.cache_resource(show_spinner=False)
def _warmup_once() -> float:
    return float(ic.warmup())


def ensure_kernels() -> float | None:
    """Compile (or load) the kernels once per process, behind a spinner that says so."""
    if _READY.is_set():
        return None
    with st.spinner(SPINNER_TEXT, show_time=True):
        secs = _warmup_once()
    _READY.set()
    return secs


# --------------------------------------------------------------------------- flows
def body_of(spec: StudySpec):
    """What a study flies past: its aircraft (:class:`~icecore.specs.AircraftSpec`), or its
    wing for a wing-alone study; the flow caches key on the whole of it."""
    return spec.wing if spec.aircraft is None else spec.aircraft


def _flow_key(spec: StudySpec, aoa_deg: float | None = None) -> tuple[str, str]:
    flow = spec.flow if aoa_deg is None else spec.flow.replace(aoa_deg=float(aoa_deg))
    return dumps_toml(body_of(spec)), dumps_toml(flow)


def flow_key_of(spec: StudySpec) -> tuple[str, str]:
    """The key of a study's flow solution in :data:`FLOWS`."""
    return _flow_key(spec)


def _solve(key: tuple[str, str]):
    # the body's TOML names its kind: a [WingSpec] or an [AircraftSpec] table
    wing, flow = loads_toml(key[0]), loads_toml(key[1], ic.FlowSpec)
    if not uses_basis(wing, flow):  # a free-stream wake moves with the flow
        t0 = time.perf_counter()
        sol = ic.solve_flow(wing, flow, basis=False)
        COST.learn_flow(wing, flow_s=time.perf_counter() - t0)
        return sol

    t0 = time.perf_counter()
    basis, built = cached_basis(wing, flow)
    if built:
        COST.learn_flow(wing, flow_s=time.perf_counter() - t0)
    return basis.solution(flow)


def flow_of(spec: StudySpec, aoa_deg: float | None = None, spinner: bool = True):
    """The flow solution of the spec's wing and flow (optionally at another AOA), solved
    once per process and kept in :data:`FLOWS`."""
    key = _flow_key(spec, aoa_deg)
    if spinner and key not in FLOWS:
        # a page's own solve (not inside a flight, which holds a slot already) takes a run
        # slot too, before the cache's per-key lock, so that the two never wait in a circle
        ticket = object()
        with st.spinner("Waiting for a run slot, then solving the panel flow…"):
            GATE.acquire(ticket)
            try:
                return FLOWS.get_or_compute(key, lambda: _solve(key))
            finally:
                GATE.release()
    return FLOWS.get_or_compute(key, lambda: _solve(key))


def is_new_flow(spec: StudySpec, aoa_deg: float | None = None) -> bool:
    """True when the flow (optionally at another AOA) needs a panel solve: neither it nor
    its geometry's basis is cached."""
    if _flow_key(spec, aoa_deg) in FLOWS:
        return False
    flow = spec.flow if aoa_deg is None else spec.flow.replace(aoa_deg=float(aoa_deg))
    body = body_of(spec)
    return not (uses_basis(body, flow) and basis_key(body, flow) in BASES)


def _field_args(spec: StudySpec) -> dict:
    """The arguments of the study's fast field (:meth:`FlowSolution.fast_field`)."""
    return {"plane_x": float(spec.plane_x), "tol": 1e-3, **field_region(spec)}


def is_new_field(spec: StudySpec) -> bool:
    """True when a run of ``spec`` would first build its flow's fast field (and fill its
    first cells)."""
    if spec.velocity_model != "fast":
        return False
    sol = FLOWS.peek(_flow_key(spec))
    return sol is None or not sol.has_fast_field(**_field_args(spec))


#: The geometries whose fast-field tables are set up in this process, by
#: :func:`_tables_key`: a new angle of attack or speed of one combines its tables from
#: the cached basis instead of tabulating them.
_TABULATED: set = set()


def _tables_key(spec: StudySpec):
    """What a fast field's set-up depends on: the geometry (its basis key), the plane and
    the release region; None for a flow without a basis (each is set up on its own)."""
    body = body_of(spec)
    if not uses_basis(body, spec.flow):
        return None
    args = _field_args(spec)
    region = tuple(
        (k, v.tobytes() if isinstance(v, np.ndarray) else v) for k, v in sorted(args.items())
    )
    return basis_key(body, spec.flow), region


def is_tabulated(spec: StudySpec) -> bool:
    """True when the spec's geometry has its fast-field tables set up (for another angle
    of attack or speed) and its basis is still cached: its field costs its fills alone."""
    key = _tables_key(spec)
    return key is not None and key in _TABULATED and key[0] in BASES


_FIELD_LOCK = threading.Lock()


def prepare_field(spec: StudySpec, sol, note: Callable[[str], None] | None = None) -> bool:
    """Build the tabulated flow field of the "fast" velocity model now (once per flow and
    plane, cached on the flow solution), so that its cost is announced, not hidden in
    the first chunk of trajectories.  Returns True when this call built it (the flow's
    first flights then fill its first cells)."""
    if spec.velocity_model != "fast":
        return False
    if sol.has_fast_field(**_field_args(spec)):
        return False
    if note:
        note(
            "Tabulating the flow field for the fast velocity model (once per wing, flow and plane)…"
        )
    with _FIELD_LOCK:  # two sessions asking for the same new field build it once
        if sol.has_fast_field(**_field_args(spec)):
            return False
        known = is_tabulated(spec)
        t0 = time.perf_counter()
        sol.fast_field(**_field_args(spec))
        if not known:  # a combination from tabulated unit fields is no set-up to learn
            COST.learn_flow(spec, field_s=time.perf_counter() - t0)
        key = _tables_key(spec)
        if key is not None:
            _TABULATED.add(key)
    FLOWS.refresh(_flow_key(spec))  # the solution grew by its table
    return True


# --------------------------------------------------------------------------- studies
#: id(spec) -> (weak reference to it, its study key): a page asks for the key of the same
#: spec a dozen times a run (0.2 ms of TOML each), and specs are immutable.
_KEYS: dict[int, tuple[weakref.ref, str]] = {}


def study_key(spec: StudySpec) -> str:
    """Cache key of a study: its spec's TOML without the inlet (post-processing only)."""
    hit = _KEYS.get(id(spec))
    if hit is not None and hit[0]() is spec:
        return hit[1]
    key = dumps_toml(spec.replace(inlet=None) if spec.inlet is not None else spec)
    ident = id(spec)
    _KEYS[ident] = (weakref.ref(spec, lambda _ref: _KEYS.pop(ident, None)), key)
    return key


def cached_study(spec: StudySpec):
    """The study of ``spec`` if it is in :data:`STUDIES`, else None."""
    try:
        return STUDIES.get(study_key(spec))
    except KeyError:
        return None


def study_by_key(key: str):
    """The cached study of a :func:`study_key` (``KeyError`` once it has been evicted)."""
    return STUDIES.get(key)


def projection(spec: StudySpec):
    """Projected cost of running ``spec`` now (nothing when it is cached)."""
    if study_key(spec) in STUDIES:
        return COST.study(spec, new_flow=False, new_field=False, pieces=0)
    return COST.study(
        spec,
        new_flow=is_new_flow(spec),
        new_field=is_new_field(spec),
        tabulated=is_tabulated(spec),
    )


def _study_work(key: str) -> Callable[[Flight], object]:
    """What a flight of the study ``key`` does (in its own thread, no Streamlit calls):
    solve or fetch the flow, build its table, fly the pieces chunk by chunk (stopping
    between chunks when cancelled) and store the finished study."""

    def work(flight: Flight):
        hit = STUDIES.peek(key)
        if hit is not None:
            return hit
        run_spec = loads_toml(key, StudySpec)
        t0 = time.perf_counter()
        flight.stage = "solving the flow"
        fkey = _flow_key(run_spec)
        sol = FLOWS.get_or_compute(fkey, lambda: _solve(fkey))

        def note(text: str) -> None:
            flight.stage = text

        new_field = prepare_field(run_spec, sol, note)
        t_field = time.perf_counter() - t0
        field = (
            sol.fast_field(**_field_args(run_spec)) if run_spec.velocity_model == "fast" else None
        )
        filled0 = field.fill_stats["fill_s"] if field is not None else 0.0
        flight.stage = "flying ice pieces"
        res = ic.run_study(run_spec, progress=flight.report, cancel=flight.cancel, flow=sol)
        if not res.complete:
            return None  # cancelled between chunks: nothing is stored
        f = res.footprints
        fill_s = (field.fill_stats["fill_s"] - filled0) if field is not None else 0.0
        COST.learn_study(
            run_spec,
            res.timings.get("trajectories_s", 0.0),
            float(f["steps"].sum()),
            float(f["t"].mean()) if len(f) else float("nan"),
            fill_s=fill_s,
            new_field=new_field,
        )
        timings = dict(res.timings)
        timings["field_s"] = t_field
        timings["fill_s"] = fill_s  # of trajectories_s
        timings["total_s"] = timings.get("total_s", 0.0) + t_field
        res = replace(res, flow=None, timings=timings)
        flight.info["stored"] = STUDIES.put(key, res)
        flight.info["nbytes"] = int(f.memory_usage(deep=True).sum())
        return res

    return work


def start_study(spec: StudySpec) -> Flight:
    """Start (or join) the flight of ``spec``'s study."""
    key = study_key(spec)
    return FLIGHTS.start(key, _study_work(key), label=f"study N={spec.n_trajectories}")


def wait(flight: Flight, update: Callable[[Flight], None], poll_s: float = 0.15):
    """Wait for a flight, calling ``update(flight)`` every ``poll_s`` (it draws the
    progress, and its Streamlit calls are where a Cancel click or a rerun interrupts the
    script); leaves the flight if the script is interrupted.  Returns the result, or None
    if the flight was cancelled; re-raises its error."""
    try:
        while not flight.done.wait(poll_s):
            update(flight)
    finally:
        if not flight.done.is_set():
            FLIGHTS.leave(flight)
    if flight.error is not None:
        raise flight.error
    return None if flight.cancelled else flight.result


def run_study(
    spec: StudySpec,
    progress: Callable[[int, int], None] | None = None,
    note: Callable[[str], None] | None = None,
):
    """``ic.run_study`` through the cache and the run gate: returns (StudyResult,
    from_cache), or (None, False) when the run was cancelled."""
    hit = cached_study(spec)
    if hit is not None:
        return hit, True
    flight = start_study(spec)

    def update(f: Flight) -> None:
        if f.queued:
            if note:
                note(queue_text(f))
        elif f.progress[1]:
            if progress:
                progress(*f.progress)
        elif note:
            note(f.stage)

    res = wait(flight, update)
    return res, False


def queue_text(f: Flight) -> str:
    k = GATE.slots
    return (
        f"waiting for a run slot: {_ordinal(max(1, f.position))} in the queue "
        f"({k} heavy run{'s' if k > 1 else ''} at a time on this server, {time.perf_counter() - f.started:.0f} s)"
    )


def _ordinal(k: int) -> str:
    suffix = "th" if 10 <= k % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"{k}{suffix}"


# --------------------------------------------------------------------------- derived
def convergence_ns(n: int) -> tuple[int, ...]:
    """Study sizes for convergence curves: the thesis's N plus a log-spaced grid up to n."""
    grid = np.unique(np.geomspace(min(20, n), n, 30).astype(int)) if n >= 2 else np.array([n])
    thesis = [m for m in (50, 200, 500, 1000, 5000) if m <= n]
    return tuple(sorted({int(v) for v in grid} | set(thesis) | {int(n)}))


def stats_of(res, ns: tuple[int, ...]) -> dict:
    """``StudyResult.stats`` of a study, kept in :data:`RESULTS` while the study is cached
    (a study too large for the cache is summarised afresh each time)."""
    key = study_key(res.spec)
    if key not in STUDIES:
        with st.spinner("Fitting the distributions…"):
            return res.stats(ns=ns)
    skey = ("stats", key, tuple(ns))
    if skey in RESULTS:
        return RESULTS.get(skey)
    with st.spinner("Fitting the distributions…"):
        return RESULTS.get_or_compute(skey, lambda: res.stats(ns=ns))


class SharedFigure(go.Figure):
    """A figure shown to many sessions, never changed once built: its ``to_dict`` (which
    ``st.plotly_chart`` calls for every session that draws it: a deep copy and a base64
    pass over every array, ~2 ms a figure) is computed once and shared, read-only."""

    def to_dict(self) -> dict:
        shared = self.__dict__.get("_shared_dict")
        if shared is None:
            shared = self._shared_dict = super().to_dict()
        return shared


def figure_of(res, name: str, build: Callable[[], object]):
    """A figure of a study, built once and shared by every session showing that study
    (kept in :data:`RESULTS` while the study is cached; ``name`` says which figure and of
    what, e.g. the inlet drawn on it)."""
    return _of_study(res, ("figure", name), lambda: _shared(build()), build)


def _shared(fig: go.Figure) -> SharedFigure:
    # the new figure becomes a SharedFigure in place: a copy would validate every trace
    # again (~13 ms a figure)
    fig.__class__ = SharedFigure
    return fig


def table_of(res):
    """A study's footprint table as an Arrow table for ``st.dataframe``, converted once
    and shared by every session showing it (the pandas-to-Arrow conversion is ~3 ms a
    session for 500 pieces)."""
    return _of_study(
        res,
        ("table",),
        lambda: pa.Table.from_pandas(res.footprints, preserve_index=False),
        lambda: res.footprints,
    )


def _of_study(res, what: tuple, shared: Callable[[], object], alone: Callable[[], object]):
    """``shared()`` kept in :data:`RESULTS` under ``what`` while the study is cached (every
    session showing it gets the one object); ``alone()`` for a study not in the cache."""
    key = study_key(res.spec)
    if key not in STUDIES:
        return alone()
    return RESULTS.get_or_compute((what[0], key, *what[1:]), shared)


def study_stats(key: str, ns: tuple[int, ...]) -> dict:
    """``StudyResult.stats`` of a cached study (KeyError if it was evicted)."""
    return stats_of(STUDIES.get(key), ns)


def cache_summary() -> str:
    return " · ".join(c.summary() for c in (STUDIES, FLOWS, RESULTS))
