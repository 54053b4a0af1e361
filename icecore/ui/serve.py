"""Serving icecore to many users from one process (the Streamlit app as a shared server).

Nothing here imports Streamlit: the app's pages (``pages/_cache.py``, ``pages/_run.py``)
wire these pieces to widgets, and they are tested as plain Python.

* :class:`CostModel` projects what a run costs before it starts: pieces x steps x the
  measured seconds a step, plus what is not cached yet: the panel solve of a new flow,
  the fast-field set-up of a new geometry, the first fills of a new field.  It starts
  from priors measured on a 2-core machine and learns the server's own pace, a wing's
  and an aircraft's apart, from every finished run.
* :class:`RunGate` lets at most ``slots`` heavy runs compute at once, first come first
  served; the others wait and can read their place in the queue.
* :class:`Flights` runs each computation once in a background thread, however many
  sessions ask for the same key at the same time (they all wait on the one flight), and
  cancels it between chunks when the last session waiting for it leaves (a Cancel button,
  a rerun, a closed tab).  A cancelled or failed flight stores nothing.
* :class:`ByteLRU` (from :mod:`icecore.cache`, re-exported) is a cache bounded by the
  bytes of its entries (:func:`deep_nbytes`), least recently used evicted first.
* :func:`offline_commands` gives the ``icecore run`` / ``icecore sweep --scheduler`` /
  ``icecore sensitivity`` command lines for a run that is over the server's budget.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass, field
from typing import Any

from icecore.cache import ByteLRU, deep_nbytes, format_bytes
from icecore.progress import format_duration

__all__ = [
    "deep_nbytes",
    "ByteLRU",
    "CostModel",
    "Projection",
    "Pace",
    "BODY_KINDS",
    "body_kind",
    "RunGate",
    "Flight",
    "Flights",
    "heavy_run_slots",
    "offline_commands",
    "format_duration",
    "format_bytes",
]

DEFAULT_RUN_BUDGET_S = 120.0


# --------------------------------------------------------------------------- cost
@dataclass(frozen=True)
class Projection:
    """What a run is projected to cost (seconds) and of what: the flights, and for each
    flow not cached its panel solve (``flow_s``), its fast-field table's set-up
    (``field_s``) and the first flights' fills of that table (``fill_s``)."""

    total_s: float
    pieces: int = 0
    steps_per_piece: float = 0.0
    step_s: float = 0.0
    trajectories_s: float = 0.0
    flows: int = 0
    flow_s: float = 0.0
    field_s: float = 0.0
    parts: dict = field(default_factory=dict)
    fill_s: float = 0.0
    tables: int = 0

    def over(self, budget_s: float | None) -> bool:
        """True when the projection exceeds ``budget_s`` (None: no cap)."""
        return budget_s is not None and not self.total_s <= budget_s

    def describe(self) -> str:
        """What the projection counts, one part per kind of work (markdown-free text)."""
        out = []
        if self.pieces:
            out.append(
                f"{self.pieces:,} pieces x ~{self.steps_per_piece:,.0f} steps x "
                f"{self.step_s * 1e6:.3g} µs a step = {format_duration(self.trajectories_s)}"
            )
        if self.flows:
            out.append(
                f"{self.flows} new flow{'s' if self.flows > 1 else ''}: "
                f"panel solve {format_duration(self.flow_s)}"
            )
        if self.field_s or self.fill_s:
            what = []
            if self.field_s:
                what.append(f"set-up {format_duration(self.field_s)}")
            if self.fill_s:
                what.append(f"first fills {format_duration(self.fill_s)}")
            n = max(1, self.tables)
            out.append(f"{n} new fast-field table{'s' if n > 1 else ''}: " + " + ".join(what))
        return "; ".join(out) or "nothing to compute"


#: The united aircraft mesh over its components' panels (the union's cut triangles, the
#: body panels split along the wakes, less what the bodies trim away): 9,432 / 8,080 on
#: ``aft_engine_jet()``, 7,454 / 6,912 on ``thesis_wing_body()`` (whose 10 m wing loses
#: more of its panels to the body).
UNION_PANEL_FACTOR = 1.2

#: The kinds of body a :class:`CostModel` keeps its own paces for: a wing alone, and an
#: aircraft (whose pieces pass several bodies, a costlier step and table).
BODY_KINDS = ("wing", "aircraft")


def _wing_panels(wing) -> int:
    return int(
        wing.n_chord * wing.n_span * (2 if wing.mirror else 1)
        + (2 * wing.n_chord if wing.close_tips else 0)
    )


def aircraft_panels(aircraft) -> int:
    """Panels of an :class:`~icecore.specs.AircraftSpec`'s united mesh, estimated from its
    components' panel counts without meshing it (times :data:`UNION_PANEL_FACTOR`)."""
    n = 0
    for c in aircraft.components:
        twice = 2 if getattr(c, "mirror", False) else 1
        if c.kind == "surface":
            n += _wing_panels(c.wing) * twice
        elif c.kind == "fuselage":
            n += c.n_axial * c.n_around
        else:
            n += c.n_meridian * c.n_around * twice
    return int(round(UNION_PANEL_FACTOR * n))


def _panels_of(spec) -> int:
    """Body panels of a study's (or flow's) wing or aircraft (:func:`aircraft_panels`);
    the largest mesh the specs allow when the body is neither."""
    from icecore.specs import MAX_PANELS, AircraftSpec

    if isinstance(spec, AircraftSpec):
        return aircraft_panels(spec)
    if getattr(spec, "aircraft", None) is not None:
        return aircraft_panels(spec.aircraft)
    wing = getattr(spec, "wing", spec)
    if wing is None:
        return int(MAX_PANELS)
    try:
        return _wing_panels(wing)
    except AttributeError:
        return int(MAX_PANELS)


def body_kind(spec) -> str:
    """The kind of body a spec is of, for its :class:`Pace`.

    Parameters
    ----------
    spec : StudySpec, AircraftSpec, WingSpec or FlowSpec-carrying spec

    Returns
    -------
    str
        ``"aircraft"`` for an :class:`~icecore.specs.AircraftSpec` or a study of one,
        ``"wing"`` otherwise (:data:`BODY_KINDS`).
    """
    from icecore.specs import AircraftSpec

    if isinstance(spec, AircraftSpec) or getattr(spec, "aircraft", None) is not None:
        return "aircraft"
    return "wing"


@dataclass
class Pace:
    """The measured paces of one kind of body (:data:`BODY_KINDS`).

    ``fast_step_s``: seconds per piece-step with the fast (tabulated) field, all cores, its
    fills apart, and per body panel where ``fast_per_panel`` (an aircraft: a piece near
    its bodies sums their clusters, so the step grows with the panels: 10-20 ns a panel
    on the small test aircraft and on ``aft_engine_jet()``); ``exact_step_panel_s``: seconds per piece-step per body panel with the
    exact panel sum; ``flight_ratio``: a piece's mean time of flight over its transit
    time (the shed point to the plane at the free-stream speed); ``field_s_per_panel``: a
    new geometry's fast-field set-up, per body panel; ``fill_s_per_panel``: the fills of
    a flow's first flights on a new fast field (the cells its pieces reach first), per
    body panel."""

    fast_step_s: float
    exact_step_panel_s: float
    flight_ratio: float
    field_s_per_panel: float
    fill_s_per_panel: float
    fast_per_panel: bool = False


#: The prior of an iterative panel solve, seconds per panel^2: aft_engine_jet()'s 9,310
#: panels (its flow basis, every unit free stream) solved in 42 s on the shared 2-core
#: machine at probe scale 0.41.
ITER_S_PER_N2 = 45.0 / 9310**2

# The priors, measured on the shared 2-core machine (busy: a fresh server errs on the slow
# side): the default wing (1,008 panels, probe 0.46) set up its field in 1.5 s and filled
# 4.4 s during 500 first flights of 13 us a step, flights of 0.69 transits;
# aft_engine_jet() (9,310 panels, probe 0.64) set up in 9.0 s and filled 17.4 s during
# 1,000 first flights along its whole leading edge, and then flew 92 us a step (about
# 10 ns a step per panel; the small test aircraft 12 us at 664 panels, 18 ns); the
# aircraft's priors are these times 1.5.
_PRIORS = {
    "wing": dict(
        fast_step_s=1.3e-5,
        exact_step_panel_s=5.5e-7,
        flight_ratio=0.7,
        field_s_per_panel=1.5e-3,
        fill_s_per_panel=4.4e-3,
    ),
    "aircraft": dict(
        fast_step_s=1.5e-8,
        exact_step_panel_s=9.0e-7,
        flight_ratio=0.7,
        field_s_per_panel=1.5e-3,
        fill_s_per_panel=2.8e-3,
        fast_per_panel=True,
    ),
}


def _delegate(name: str):
    """A CostModel attribute that is the wing's pace ``name`` (the model's first kind)."""

    def get(self) -> float:
        return getattr(self.paces["wing"], name)

    def put(self, value: float) -> None:
        setattr(self.paces["wing"], name, float(value))

    return property(get, put, doc=f"The wing's ``{name}`` (:class:`Pace`).")


class CostModel:
    """Projected seconds of a run on this server, from measured paces.

    Each kind of body (:data:`BODY_KINDS`: a wing alone, an aircraft) has its own
    :class:`Pace`; the wing's is also read and set as the attributes ``fast_step_s``,
    ``exact_step_panel_s``, ``flight_ratio``, ``field_s_per_panel`` and
    ``fill_s_per_panel``.  Steps = flight time / dt, at most t_end / dt.  A panel solve
    is ``assemble_s``/``solve_s`` of a dense solve of ``ref_panels`` (scaled by panels^2
    / panels^3) or ``iter_s_per_n2`` an iterative (GMRES) solve per panel^2.  It is the
    one cost model: the wing, sweep, sensitivity and aircraft pages all project with it.

    A projection counts only what is not cached (:meth:`study`): a solved flow is not
    solved again, a geometry whose tables are set up is not set up again (a new angle of
    attack or speed of it fills only its own first cells).

    The priors are measured on a small shared 2-core machine (docs/developer/history.md
    lists the measurements), so a fresh server errs on the slow side; :meth:`learn_study`,
    :meth:`learn_flow` and :meth:`learn_solve` replace them with the server's own last
    measurements, for the kind of body measured."""

    fast_step_s = _delegate("fast_step_s")
    exact_step_panel_s = _delegate("exact_step_panel_s")
    flight_ratio = _delegate("flight_ratio")
    field_s_per_panel = _delegate("field_s_per_panel")
    fill_s_per_panel = _delegate("fill_s_per_panel")

    def __init__(
        self,
        fast_step_s: float | None = None,
        exact_step_panel_s: float | None = None,
        flight_ratio: float | None = None,
        ref_panels: int = 896,
        assemble_s: float = 0.25,
        solve_s: float = 0.2,
        field_s_per_panel: float | None = None,
        iter_s_per_n2: float = ITER_S_PER_N2,
        fill_s_per_panel: float | None = None,
        aircraft: dict | None = None,
    ):
        wing = dict(_PRIORS["wing"])
        given = dict(
            fast_step_s=fast_step_s,
            exact_step_panel_s=exact_step_panel_s,
            flight_ratio=flight_ratio,
            field_s_per_panel=field_s_per_panel,
            fill_s_per_panel=fill_s_per_panel,
        )
        wing.update({k: float(v) for k, v in given.items() if v is not None})
        self.paces = {
            "wing": Pace(**wing),
            "aircraft": Pace(**{**_PRIORS["aircraft"], **(aircraft or {})}),
        }
        self.ref_panels = int(ref_panels)
        self.assemble_s = float(assemble_s)
        self.solve_s = float(solve_s)
        self.iter_s_per_n2 = float(iter_s_per_n2)
        self.measured: dict[str, float] = {}
        self._lock = threading.Lock()

    def pace(self, spec) -> Pace:
        """The measured paces of the spec's kind of body.

        Parameters
        ----------
        spec : StudySpec, AircraftSpec or WingSpec

        Returns
        -------
        Pace
            This model's pace of :func:`body_kind` of ``spec`` (shared: learning changes it).
        """
        return self.paces[body_kind(spec)]

    # ------------------------------------------------------------------ pieces
    @staticmethod
    def _transit_s(spec) -> float:
        """The shed point to the plane at the free-stream speed (s): a wing's pieces
        leave near x = 0; an aircraft's shed x is the spec's own (:func:`_shed_x`)."""
        speed = float(spec.flow.speed)
        offset = float(getattr(getattr(spec, "shed", None), "offset", 0.0) or 0.0)
        chord = float(getattr(getattr(spec, "wing", None), "root_chord", 1.0) or 1.0)
        x0 = _shed_x(spec) if getattr(spec, "aircraft", None) is not None else 0.0
        return max(float(spec.plane_x) - x0 + offset, chord) / max(speed, 1e-9)

    def steps_per_piece(self, spec) -> float:
        flight = min(float(spec.t_end), self.pace(spec).flight_ratio * self._transit_s(spec))
        return max(1.0, flight / float(spec.dt))

    def step_s(self, spec) -> float:
        pace = self.pace(spec)
        if getattr(spec, "velocity_model", "fast") == "exact":
            return pace.exact_step_panel_s * _panels_of(spec)
        return pace.fast_step_s * (_panels_of(spec) if pace.fast_per_panel else 1)

    def pieces_s(self, spec, pieces: int | None = None, paths: bool = False) -> float:
        n = int(spec.n_trajectories if pieces is None else pieces)
        return n * self.steps_per_piece(spec) * self.step_s(spec) * (1.5 if paths else 1.0)

    # ------------------------------------------------------------------ flows
    @staticmethod
    def iterative(n_panels: int, flow=None) -> bool:
        """Whether a solve of ``n_panels`` under ``flow`` (a FlowSpec; None: dense) is
        iterative (``solver="iterative"``, or ``"auto"`` above the dense limit)."""
        from icecore.flow.linear import MAX_DENSE

        solver = getattr(flow, "solver", "direct")
        return solver == "iterative" or (solver == "auto" and n_panels > MAX_DENSE)

    def panel_solve_s(self, n_panels: int, flow=None) -> float:
        """A panel solve of ``n_panels``: dense, assembly ~ n^2 + LU ~ n^3; iterative ~ n^2
        (near-field assembly and GMRES, about quadratic on these sizes)."""
        n = max(1, int(n_panels))
        if self.iterative(n, flow):
            return self.iter_s_per_n2 * n**2
        r = n / self.ref_panels
        return self.assemble_s * r**2 + self.solve_s * r**3

    def flow_s(self, spec) -> float:
        """Panel solve of the spec's body (:meth:`panel_solve_s` of its panels and flow)."""
        return self.panel_solve_s(_panels_of(spec), getattr(spec, "flow", None))

    def field_s(self, spec) -> float:
        """A new geometry's fast-field set-up, s (about linear in panels).

        Parameters
        ----------
        spec : StudySpec

        Returns
        -------
        float
            Seconds; 0 for the exact velocity model (no table).
        """
        return self._per_panel_s(spec, "field_s_per_panel")

    def fill_s(self, spec) -> float:
        """The fills of a flow's first flights on a new fast field, s (about linear in
        panels).

        Parameters
        ----------
        spec : StudySpec

        Returns
        -------
        float
            Seconds; 0 for the exact velocity model (no table).
        """
        return self._per_panel_s(spec, "fill_s_per_panel")

    def _per_panel_s(self, spec, rate: str) -> float:
        """The fast field's ``rate`` (a :class:`Pace` field, s a panel) times the spec's
        panels; 0 for the exact velocity model (no table)."""
        if getattr(spec, "velocity_model", "fast") != "fast":
            return 0.0
        return getattr(self.pace(spec), rate) * _panels_of(spec)

    # ------------------------------------------------------------------ projections
    def study(
        self,
        spec,
        new_flow: bool = True,
        new_field: bool = True,
        pieces: int | None = None,
        paths: bool = False,
        tabulated: bool = False,
    ) -> Projection:
        """The projected cost of running ``spec``.

        Parameters
        ----------
        spec : StudySpec
        new_flow : bool, default True
            The flow needs a panel solve (then its table is new too).
        new_field : bool, default True
            The flow's fast field is not built yet: its first flights fill it.
        pieces : int, optional
            Pieces to fly (default: the spec's ``n_trajectories``).
        paths : bool, default False
            Record paths (the trajectories page's sample: 1.5 x the step).
        tabulated : bool, default False
            With ``new_field`` and no ``new_flow``: the geometry's tables are set up
            already (a new angle of attack or speed of a cached basis), so the field
            costs its fills alone.

        Returns
        -------
        Projection
        """
        n = int(spec.n_trajectories if pieces is None else pieces)
        traj = self.pieces_s(spec, n, paths)
        fl = self.flow_s(spec) if new_flow else 0.0
        fresh = new_flow or new_field
        fi = self.field_s(spec) if (new_flow or (new_field and not tabulated)) else 0.0
        fill = self.fill_s(spec) if fresh else 0.0
        return Projection(
            total_s=traj + fl + fi + fill,
            pieces=n,
            steps_per_piece=self.steps_per_piece(spec),
            step_s=self.step_s(spec),
            trajectories_s=traj,
            flows=int(bool(new_flow)),
            flow_s=fl,
            field_s=fi,
            fill_s=fill,
            tables=int(bool(fi or fill)),
        )

    def solve(self, spec) -> Projection:
        """The projected cost of the spec's panel solve alone (a page that solves a flow
        without flying pieces through it).

        Parameters
        ----------
        spec : StudySpec

        Returns
        -------
        Projection
            One new flow, its panel solve; no table, no pieces.
        """
        fl = self.flow_s(spec)
        return Projection(total_s=fl, flows=1, flow_s=fl)

    def many(
        self,
        specs: Sequence,
        is_new_flow: Callable[[Any], bool] | None = None,
        is_tabulated: Callable[[Any], bool] | None = None,
    ) -> Projection:
        """The projected cost of running ``specs`` one after another.

        Parameters
        ----------
        specs : sequence of StudySpec
        is_new_flow : callable, optional
            ``is_new_flow(spec)`` False: the spec's flow and its field are cached (only
            its flights count).  Default: every distinct flow is new.
        is_tabulated : callable, optional
            ``is_tabulated(spec)`` True: its geometry's tables are set up already, so a
            new flow of it costs its fills alone (no solve, no set-up).

        Returns
        -------
        Projection
            Each distinct flow (body, flow, plane, model) solved, set up and filled once.
        """
        seen: set[str] = set()
        traj = fl = fi = fill = 0.0
        flows = pieces = tables = 0
        for s in specs:
            traj += self.pieces_s(s)
            pieces += int(s.n_trajectories)
            body = s.wing if getattr(s, "aircraft", None) is None else s.aircraft
            k = (
                body.model_dump_json()
                + s.flow.model_dump_json()
                + f"|{s.plane_x!r}|{s.velocity_model}"
            )
            if k in seen:
                continue
            seen.add(k)
            if is_new_flow is None or is_new_flow(s):
                if is_tabulated is not None and is_tabulated(s):
                    fill += self.fill_s(s)
                else:
                    flows += 1
                    fl += self.flow_s(s)
                    fi += self.field_s(s)
                    fill += self.fill_s(s)
                tables += 1
        first = specs[0] if specs else None
        return Projection(
            total_s=traj + fl + fi + fill,
            pieces=pieces,
            steps_per_piece=self.steps_per_piece(first) if first is not None else 0.0,
            step_s=self.step_s(first) if first is not None else 0.0,
            trajectories_s=traj,
            flows=flows,
            flow_s=fl,
            field_s=fi,
            fill_s=fill,
            tables=tables,
        )

    # ------------------------------------------------------------------ learning
    def learn_study(
        self,
        spec,
        trajectories_s: float,
        steps_total: float,
        mean_t: float,
        fill_s: float = 0.0,
        new_field: bool = False,
    ) -> None:
        """Update the pace of the spec's kind of body from a finished run.

        Parameters
        ----------
        spec : StudySpec
        trajectories_s : float
            The run's flights, s (its fills included).
        steps_total : float
            RK4 steps over the ``spec.n_trajectories`` pieces.
        mean_t : float
            The pieces' mean flight time, s.
        fill_s : float, default 0
            Of ``trajectories_s``, the fast field's fills, s (``FastField.fill_stats``).
        new_field : bool, default False
            The run was its flow's first on a new fast field: ``fill_s`` is then the
            first fills' cost that :meth:`fill_s` projects.
        """
        if not (steps_total >= 1000 and trajectories_s > 0):
            return  # too small a run to say anything about the pace
        fill_s = min(max(0.0, float(fill_s)), float(trajectories_s))
        with self._lock:
            pace = self.pace(spec)
            per_step = (trajectories_s - fill_s) / steps_total
            if per_step > 0:
                if getattr(spec, "velocity_model", "fast") == "exact":
                    pace.exact_step_panel_s = per_step / max(1, _panels_of(spec))
                elif pace.fast_per_panel:
                    pace.fast_step_s = per_step / max(1, _panels_of(spec))
                else:
                    pace.fast_step_s = per_step
            if new_field and getattr(spec, "velocity_model", "fast") == "fast":
                pace.fill_s_per_panel = fill_s / max(1, _panels_of(spec))
            if math.isfinite(mean_t) and mean_t > 0:
                pace.flight_ratio = float(mean_t / self._transit_s(spec))
            self.measured["step_s"] = per_step
            self.measured["at"] = time.time()

    def learn_solve(self, n_panels: int, flow, seconds: float) -> None:
        """Update the solve cost of ``flow``'s regime from a measured panel solve."""
        n = max(1, int(n_panels))
        if not seconds > 0:
            return
        with self._lock:
            if self.iterative(n, flow):
                self.iter_s_per_n2 = seconds / n**2
                return
            # keep the split between assembly and solve, rescale both to the measurement
            r = n / self.ref_panels
            predicted = self.assemble_s * r**2 + self.solve_s * r**3
            if predicted > 0:
                self.assemble_s *= seconds / predicted
                self.solve_s *= seconds / predicted

    def learn_flow(self, spec, flow_s: float | None = None, field_s: float | None = None) -> None:
        """Update the flow costs from a measured panel solve and/or a new geometry's
        fast-field set-up (``spec``: a study, or the wing or aircraft spec)."""
        if flow_s is not None:
            self.learn_solve(_panels_of(spec), getattr(spec, "flow", None), flow_s)
        with self._lock:
            if field_s is not None and field_s > 0:
                self.pace(spec).field_s_per_panel = field_s / max(1, _panels_of(spec))


#: id(spec) -> (weak reference to it, its shed x): a page projects the same spec several
#: times a rerun, and the shed point of a line needs its surface's section.
_SHED_X: dict[int, tuple[Any, float]] = {}


def _shed_x(spec) -> float:
    """x (m) of an aircraft study's shed point (its line's peak), in the aircraft frame."""
    import weakref

    hit = _SHED_X.get(id(spec))
    if hit is not None and hit[0]() is spec:
        return hit[1]
    from icecore.montecarlo.sampling import shed_point

    try:
        x = float(shed_point(spec)[0])
    except (ValueError, AttributeError):
        x = 0.0
    ident = id(spec)
    _SHED_X[ident] = (weakref.ref(spec, lambda _ref: _SHED_X.pop(ident, None)), x)
    return x


# --------------------------------------------------------------------------- fair sharing
def heavy_run_slots(cpu_count: int | None = None) -> int:
    """Heavy runs allowed at once: one per two cores (each run's kernels use every core),
    at least one."""
    import os

    n = os.cpu_count() if cpu_count is None else cpu_count
    return max(1, int(n or 1) // 2)


class RunGate:
    """At most ``slots`` holders at once; the others wait first come, first served."""

    def __init__(self, slots: int):
        self.slots = max(1, int(slots))
        self._cv = threading.Condition()
        self._queue: deque = deque()
        self.running = 0

    def acquire(
        self,
        ticket: object,
        cancel: threading.Event | None = None,
        on_position: Callable[[int], None] | None = None,
        poll_s: float = 0.1,
    ) -> bool:
        """Wait for a slot; ``on_position(k)`` is told the ticket's place among the waiting
        (1 = next).  Returns False (and leaves the queue) if ``cancel`` is set first."""
        with self._cv:
            self._queue.append(ticket)
            try:
                while True:
                    idx = self._queue.index(ticket)
                    free = self.slots - self.running
                    if idx < free:
                        self._queue.remove(ticket)
                        self.running += 1
                        return True
                    if cancel is not None and cancel.is_set():
                        self._queue.remove(ticket)
                        return False
                    if on_position is not None:
                        on_position(idx - free + 1)
                    self._cv.wait(poll_s)
            finally:
                self._cv.notify_all()

    def release(self) -> None:
        with self._cv:
            self.running = max(0, self.running - 1)
            self._cv.notify_all()

    @property
    def waiting(self) -> int:
        with self._cv:
            return len(self._queue)


class Flight:
    """One computation in flight, watched by one or more sessions."""

    def __init__(self, key: Hashable, label: str = ""):
        self.key = key
        self.label = label
        self.done = threading.Event()
        self.cancel = threading.Event()
        self.result: Any = None
        self.error: BaseException | None = None
        self.cancelled = False
        self.position = 0  # > 0: waiting for a run slot, this far back in the queue
        self.queued = True
        self.progress: tuple[int, int] = (0, 0)
        self.stage = "waiting for a run slot"
        self.watchers = 1
        self.started = time.perf_counter()
        self.info: dict = {}

    def report(self, done: int, total: int) -> None:
        """A ``progress(done, total)`` callback for the runners."""
        self.progress = (int(done), int(total))

    def fraction(self) -> float:
        d, n = self.progress
        return min(1.0, d / n) if n else 0.0


class Flights:
    """Computations run in background threads, one per key however many sessions ask,
    through a :class:`RunGate`.

    ``start(key, work)`` returns the flight of ``key``, joining the one in flight if there
    is one.  ``work(flight)`` runs once a slot is free; it should read ``flight.cancel``
    between chunks and return None when it stopped early (then ``flight.cancelled``).
    ``leave(flight)``: a session stops waiting; when the last one leaves, the flight is
    cancelled (in the queue, or between chunks)."""

    def __init__(self, gate: RunGate):
        self.gate = gate
        self._lock = threading.Lock()
        self._flights: dict[Hashable, Flight] = {}
        self.started = 0  # flights started (a session joining one does not count)

    def in_flight(self) -> list[Flight]:
        with self._lock:
            return list(self._flights.values())

    def start(self, key: Hashable, work: Callable[[Flight], Any], label: str = "") -> Flight:
        with self._lock:
            flight = self._flights.get(key)
            if flight is not None and not flight.cancel.is_set():
                flight.watchers += 1
                return flight
            flight = Flight(key, label)
            self._flights[key] = flight
            self.started += 1
        threading.Thread(
            target=self._body,
            args=(flight, work),
            name=f"icecore-run-{label or key!s:.40}",
            daemon=True,
        ).start()
        return flight

    def leave(self, flight: Flight) -> None:
        with self._lock:
            flight.watchers -= 1
            if flight.watchers <= 0 and not flight.done.is_set():
                flight.cancel.set()
                if self._flights.get(flight.key) is flight:
                    self._flights.pop(flight.key)  # a new request starts afresh

    def _body(self, flight: Flight, work: Callable[[Flight], Any]) -> None:
        try:

            def pos(k: int) -> None:
                flight.position = k

            if not self.gate.acquire(flight, flight.cancel, pos):
                flight.cancelled = True
                return
            flight.position = 0
            flight.queued = False
            flight.stage = "starting"
            try:
                result = work(flight)
            finally:
                self.gate.release()
            if result is None:
                flight.cancelled = True
            else:
                flight.result = result
        except BaseException as exc:  # noqa: BLE001 - handed to the sessions waiting
            flight.error = exc
        finally:
            with self._lock:
                if self._flights.get(flight.key) is flight:
                    self._flights.pop(flight.key)
            flight.done.set()


# --------------------------------------------------------------------------- offline
def offline_commands(
    spec_file: str = "icecore_study.toml",
    *,
    kind: str = "study",
    aoa: Sequence[float] | None = None,
    sweep: Sequence[float] | None = None,
    n: int | None = None,
    factors_file: str | None = None,
    method: str = "morris",
    r: int | None = None,
    levels: int | None = None,
    pieces: int | None = None,
) -> list[tuple[str, str]]:
    """(what, command line) pairs that run the same work outside the server: in process
    (``icecore run``) and on a Dask cluster (``icecore sweep --scheduler``), or the
    screening with ``icecore sensitivity``."""

    def nums(v):
        return " ".join(f"{float(x):g}" for x in v)

    if kind == "sensitivity":
        base = (
            f"icecore sensitivity {spec_file} --factors {factors_file or 'factors.toml'} "
            f"--method {method}"
            + (f" -n {r}" if r is not None else "")
            + (f" --levels {levels}" if levels is not None else "")
            + (f" --pieces {pieces}" if pieces is not None else "")
            + " --out sensitivity"
        )
        return [
            ("on this machine's cores, resumable", base),
            ("on a Dask cluster", base + " --scheduler tcp://SCHEDULER:8786"),
        ]
    sweep_args = (
        (f" --aoa {nums(aoa)}" if aoa else "")
        + (f" --sweep {nums(sweep)}" if sweep else "")
        + (f" -n {int(n)}" if n is not None else "")
    )
    if kind == "sweep":
        return [
            (
                "on a local Dask cluster",
                f"icecore sweep {spec_file}{sweep_args} --workers 2 --out sweep",
            ),
            (
                "on a running Dask scheduler",
                f"icecore sweep {spec_file}{sweep_args} --scheduler tcp://SCHEDULER:8786 --out sweep",
            ),
        ]
    return [
        ("in process, resumable with --resume", f"icecore run {spec_file} --out results"),
        (
            "on a running Dask scheduler",
            f"icecore sweep {spec_file} --scheduler tcp://SCHEDULER:8786 --out results",
        ),
    ]
