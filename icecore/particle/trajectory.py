"""Ice-piece trajectories through the panel flow: the public API over the jitted kernels.

:func:`simulate_trajectory` flies one piece and keeps its path; :func:`simulate_batch`
flies many in parallel and keeps one event record per piece (optionally decimated paths).
``flow`` is a solved :class:`~icecore.flow.solution.FlowSolution` (panel flow about the
wing, which the pieces can strike) or a bare :class:`~icecore.specs.FlowSpec` (a uniform
free stream with no body).

Outcomes (int8 codes, :data:`OUTCOME_NAMES`):

=====  ==========  ===============================================================
code   name        meaning / where the event record is
=====  ==========  ===============================================================
1      crossed     the centroid crossed x = plane_x going downstream; the record is
                   the crossing, located inside the step on the cubic Hermite path
2      struck      the centroid came within ``contact_distance`` of the wing or
                   entered it; the record is the first point within the contact
                   shell (located inside the step), i.e. at the surface, not inside
3      timeout     t_end reached first; the record is the final state
4      diverged    non-finite state, |omega| dt > pi, or speed above
                   10 U_inf + |v_0| + g t_end; the record is the last finite state
5      ingested    a strike inside an engine's inlet: on its fan face (a panel with
                   an inward normal velocity, ``mesh.info["vn_per_speed"] < 0``) or on
                   the inner lip between the highlight and the fan face
                   (:func:`intake_panels`): the piece went in through the highlight
                   with the air the nacelle draws in.  The kernels report it as
                   ``struck``; :func:`simulate_batch` re-labels it from the panel hit
=====  ==========  ===============================================================

For ``struck`` and ``ingested`` the panel nearest the event point is kept (``panel``;
-1 for the other outcomes): its ``mesh.component`` says which component was hit.

Units: SI; Euler angles (roll, pitch, yaw; aerospace Z-Y-X) and alpha, beta in degrees;
body rates ``omega = (P, Q, R)`` in rad/s; quaternions scalar first, body -> inertial.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass

import numba
import numpy as np

from icecore.particle.impacts import intake_panels, nearest_panels, panel_boxes
from icecore.particle.kernels.aero import N_STATE
from icecore.particle.kernels.integrator import (
    N_EVENT,
    N_PATH,
    OUTCOME_PENDING,
    integrate_batch,
)
from icecore.particle.shapes import piece_params, piece_tables
from icecore.specs import ChunkSpec, DiscSpec, FlowSpec, PlateSpec, RodSpec

__all__ = [
    "DEFAULT_DT",
    "OUTCOME_NAMES",
    "OUTCOME_CODES",
    "Crossing",
    "Trajectory",
    "BatchResult",
    "simulate_trajectory",
    "simulate_batch",
    "nearest_panels",
    "panel_boxes",
    "intake_panels",
    "euler_to_quaternion",
    "quaternion_to_euler",
]

# Default time step (s), from bench/dt_study.py on the Table 3.2 case (N = 1000, dt from
# 1e-3 down to 1e-5): the coarsest dt whose crossing statistics (mean and std of y, z,
# crossed fraction) lie within one standard error of dt = 1e-5 and whose median per-piece
# crossing difference is below 1 cm (6.8 mm; 3.3 cm at 1e-3).  Per piece the crossing
# converges only at first order (about 2x per halving), not fourth: the linear spin law's
# sign(P), sign(Q) and the |sin beta|, |cos beta| of the chord c are not smooth, so RK4 is
# locally first order wherever a rate or an in-plane wind component changes sign
# (docs/physics.md section 4; on a smooth case the tests show the full fourth order).
DEFAULT_DT = 2e-4

# codes 0-4 are the kernels'; 5 is given here to a strike on an inlet face (appended, so
# that the kernels' codes and every saved footprint keep their meaning)
OUTCOME_NAMES = ("none", "crossed", "struck", "timeout", "diverged", "ingested")
OUTCOME_CODES = {name: code for code, name in enumerate(OUTCOME_NAMES)}
MAX_STEPS = 5_000_000
MAX_PATH_ROWS = 50_000_000  # rows of 16 float64 kept for paths (6.4 GB): refuse beyond


# --------------------------------------------------------------------------- results
@dataclass(frozen=True, eq=False)
class Crossing:
    """Where a piece crossed the collection plane.

    Attributes
    ----------
    t : float
        Time, s.
    y, z : float
        Crossing point, m (x = plane_x).
    velocity : (3,) float64
        Inertial velocity, m/s.
    quaternion : (4,) float64
        Attitude, scalar first, body -> inertial.
    omega : (3,) float64
        Body rates (P, Q, R), rad/s.
    """

    t: float
    y: float
    z: float
    velocity: np.ndarray
    quaternion: np.ndarray
    omega: np.ndarray


@dataclass(frozen=True, eq=False)
class Trajectory:
    """One piece's path (every ``record_every``-th step, plus the event point last).

    Attributes
    ----------
    t : (m,) float64
        Time, s.
    position, velocity : (m, 3) float64
        Inertial position (m) and velocity (m/s).
    quaternion : (m, 4) float64
        Attitude, scalar first, body -> inertial.
    omega : (m, 3) float64
        Body rates (P, Q, R), rad/s.
    alpha, beta : (m,) float64
        Local angles of the relative wind (eq. 2.40), deg.
    outcome : str
        One of ``crossed``, ``struck``, ``ingested``, ``timeout``, ``diverged``.
    crossing : Crossing or None
        The plane crossing, None if the piece did not cross.
    steps : int
        RK4 steps taken.
    panel : int
        The panel nearest the strike point (``struck``, ``ingested``), else -1.
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    quaternion: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    outcome: str
    crossing: Crossing | None
    steps: int
    panel: int = -1

    @property
    def euler_deg(self) -> np.ndarray:
        """(m, 3) roll, pitch, yaw, deg."""
        return quaternion_to_euler(self.quaternion)

    @property
    def final_position(self) -> np.ndarray:
        """(3,) position at the event (crossing, strike, timeout or last finite state), m."""
        return self.position[-1]


@dataclass(frozen=True, eq=False)
class BatchResult:
    """One record per piece of :func:`simulate_batch`.

    Attributes
    ----------
    outcome : (n,) int8
        Outcome codes (:data:`OUTCOME_NAMES`).
    t, y, z : (n,) float64
        Crossing time (s) and point (m); NaN where the piece did not cross.
    velocity : (n, 3) float64
        Velocity at the crossing, m/s (NaN if not crossed).
    quaternion : (n, 4) float64
        Attitude at the crossing (NaN if not crossed).
    omega : (n, 3) float64
        Body rates at the crossing, rad/s (NaN if not crossed).
    final_t : (n,) float64
        Time of every piece's event (crossing, strike, timeout, last finite state), s.
    final_position, final_velocity : (n, 3) float64
        Position (m) and velocity (m/s) at that event, for every piece.
    final_state : (n, 13) float64
        Whole state at that event.
    steps : (n,) int64
        RK4 steps taken.
    paths : (n, M, 16) float64 or None
        With ``paths=True``: rows ``t, state(13), alpha, beta`` (alpha, beta in rad), every
        ``record_every``-th step and the event last; ``path_length`` rows are valid.
    path_length : (n,) int64 or None
    panel : (n,) int64 or None
        The panel of the flow's mesh nearest each strike point (``struck`` and
        ``ingested``), -1 for the other outcomes (None from a bare free stream).
    """

    outcome: np.ndarray
    t: np.ndarray
    y: np.ndarray
    z: np.ndarray
    velocity: np.ndarray
    quaternion: np.ndarray
    omega: np.ndarray
    final_t: np.ndarray
    final_position: np.ndarray
    final_velocity: np.ndarray
    final_state: np.ndarray
    steps: np.ndarray
    paths: np.ndarray | None = None
    path_length: np.ndarray | None = None
    panel: np.ndarray | None = None

    outcome_codes = OUTCOME_CODES

    @property
    def n(self) -> int:
        return int(self.outcome.shape[0])

    @property
    def outcome_names(self) -> np.ndarray:
        """(n,) outcome names (str)."""
        return np.asarray(OUTCOME_NAMES, dtype=object)[self.outcome]

    @property
    def crossed(self) -> np.ndarray:
        """(n,) bool: which pieces crossed the plane."""
        return self.outcome == OUTCOME_CODES["crossed"]

    def fractions(self) -> dict[str, float]:
        """Fraction of pieces with each outcome (crossed, struck, timeout, diverged,
        ingested)."""
        return {
            name: float(np.mean(self.outcome == code)) if self.n else 0.0
            for name, code in OUTCOME_CODES.items()
            if code
        }

    def path(self, i: int) -> np.ndarray:
        """Valid path rows (k, 16) of piece ``i``."""
        if self.paths is None:
            raise ValueError("paths were not recorded: call simulate_batch(..., paths=True)")
        return self.paths[i, : int(self.path_length[i])]

    def as_dict(self) -> dict[str, np.ndarray]:
        """Flat columns (one row per piece), e.g. for a DataFrame."""
        out = {
            "outcome": self.outcome,
            "t": self.t,
            "y": self.y,
            "z": self.z,
            "u": self.velocity[:, 0],
            "v": self.velocity[:, 1],
            "w": self.velocity[:, 2],
        }
        for k, name in enumerate(("qw", "qx", "qy", "qz")):
            out[name] = self.quaternion[:, k]
        for k, name in enumerate(("p", "q", "r")):
            out[name] = self.omega[:, k]
        out["final_t"] = self.final_t
        for k, name in enumerate(("final_x", "final_y", "final_z")):
            out[name] = self.final_position[:, k]
        out["steps"] = self.steps
        return out


# --------------------------------------------------------------------------- attitude
def euler_to_quaternion(euler_deg) -> np.ndarray:
    """Quaternions (..., 4), scalar first, body -> inertial, of aerospace Z-Y-X Euler
    angles (..., 3) = (roll, pitch, yaw) in degrees (``q = q_z(yaw) q_y(pitch) q_x(roll)``)."""
    e = np.radians(np.asarray(euler_deg, dtype=np.float64))
    hr, hp, hy = 0.5 * e[..., 0], 0.5 * e[..., 1], 0.5 * e[..., 2]
    cr, sr, cp, sp, cy, sy = np.cos(hr), np.sin(hr), np.cos(hp), np.sin(hp), np.cos(hy), np.sin(hy)
    return np.stack(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ],
        axis=-1,
    )


def quaternion_to_euler(q) -> np.ndarray:
    """Roll, pitch, yaw (..., 3) deg of quaternions (..., 4) (inverse of
    :func:`euler_to_quaternion`; pitch in [-90, 90])."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.degrees(np.stack([roll, pitch, yaw], axis=-1))


# --------------------------------------------------------------------------- packing
@dataclass(frozen=True, eq=False)
class _Flow:
    spec: FlowSpec
    field: tuple  # the field kernel's arguments (FastField.flat_args())
    body: np.ndarray  # (Nb, 4, 3) strike surface, m
    pbox: np.ndarray  # (Nb + G + S, 6) bounding boxes of its panels and groups, m (panel_boxes)
    lo: np.ndarray  # (3,) its bounding box, m
    hi: np.ndarray
    fast: object = None  # the FastField behind ``field``, which fills the cells pieces ask for


VELOCITY_MODELS = ("fast", "exact")


def _empty_field(flow: FlowSpec) -> tuple:
    """Field of a free stream with no body: a :class:`~icecore.flow.fastfield.FastField`
    with no grids, no panels and no wake, as the kernels' tuple."""
    from icecore.flow.fastfield import FastField, Grids
    from icecore.flow.field import FieldTables

    f = np.zeros
    none = FieldTables(
        f((0, 3)),
        f(0),
        f((0, 2), dtype=np.int64),
        f(0),
        f(0),
        f(0),
        f((0, 3)),
        f((0, 4), dtype=np.int64),
        f((0, 3)),
        f(3),
    )
    offsets = np.zeros(1, dtype=np.int64)
    qinf = np.asarray(flow.freestream, dtype=np.float64)
    return FastField(
        Grids.empty(), Grids.empty(), 0, none, offsets, offsets, none, qinf, 0.0
    ).flat_args()


def _pack_flow(
    flow,
    velocity_model: str = "fast",
    plane_x: float | None = None,
    y_range=None,
    release=None,
    release_line=None,
) -> _Flow:
    if velocity_model not in VELOCITY_MODELS:
        raise ValueError(f"velocity_model = {velocity_model!r}: must be one of {VELOCITY_MODELS}")
    if isinstance(flow, FlowSpec):
        return _Flow(
            flow,
            _empty_field(flow),
            np.zeros((0, 4, 3)),
            np.zeros((0, 4)),
            np.full(3, np.inf),
            np.full(3, -np.inf),
        )
    if not (hasattr(flow, "fast_field") and hasattr(flow, "mesh") and hasattr(flow, "flow")):
        raise TypeError(f"flow must be a FlowSolution or a FlowSpec, not {type(flow).__name__}")
    fast = (
        flow.fast_field(plane_x, y_range=y_range, release=release, release_line=release_line)
        if velocity_model == "fast"
        else flow.exact_field()
    )
    body = np.ascontiguousarray(flow.mesh.corners, dtype=np.float64)
    pts = body.reshape(-1, 3)
    return _Flow(
        flow.flow,
        fast.flat_args(),
        body,
        panel_boxes(body),
        pts.min(axis=0),
        pts.max(axis=0),
        fast,
    )


def _as_rows(name: str, value, n: int | None, width: int) -> np.ndarray:
    a = np.asarray(value, dtype=np.float64)
    if a.ndim == 1 and a.shape[0] == width and n in (None, 1):
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != width or (n is not None and a.shape[0] != n):
        want = f"({'n' if n is None else n}, {width})"
        raise ValueError(f"{name} must have shape {want}; got {np.shape(value)}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite (found NaN or inf)")
    return a


def _check_settings(dt, t_end, plane_x, contact_distance, record_every) -> int:
    for name, v in (("dt", dt), ("t_end", t_end)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r}: must be a finite number > 0 s")
    if not (isinstance(plane_x, (int, float)) and math.isfinite(plane_x)):
        raise ValueError(f"plane_x = {plane_x!r}: must be a finite number (m)")
    if not (
        isinstance(contact_distance, (int, float))
        and math.isfinite(contact_distance)
        and contact_distance >= 0
    ):
        raise ValueError(f"contact_distance = {contact_distance!r}: must be >= 0 m")
    if not (isinstance(record_every, (int, np.integer)) and record_every >= 1):
        raise ValueError(f"record_every = {record_every!r}: must be an integer >= 1")
    n_steps = int(math.ceil(t_end / dt - 1e-9))
    if n_steps > MAX_STEPS:
        raise ValueError(f"t_end / dt = {n_steps} steps: the limit is {MAX_STEPS}")
    return max(n_steps, 1)


@contextmanager
def _threads(n: int | None):
    if n is None:
        yield
        return
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ValueError(f"threads = {n!r}: must be an integer >= 1 or None")
    old = numba.get_num_threads()
    numba.set_num_threads(min(int(n), numba.config.NUMBA_NUM_THREADS))
    try:
        yield
    finally:
        numba.set_num_threads(old)


def _run(
    flow,
    plate,
    positions,
    velocities,
    euler_deg,
    omegas,
    dt,
    t_end,
    plane_x,
    contact_distance,
    threads,
    sizes,
    masses,
    paths,
    record_every,
    velocity_model="fast",
    y_range=None,
    release=None,
    release_line=None,
):
    if not isinstance(plate, (PlateSpec, ChunkSpec, RodSpec, DiscSpec)):
        raise TypeError(
            f"plate must be a PlateSpec, ChunkSpec, RodSpec or DiscSpec, not {type(plate).__name__}"
        )
    n_steps = _check_settings(dt, t_end, plane_x, contact_distance, record_every)
    fl = _pack_flow(flow, velocity_model, float(plane_x), y_range, release, release_line)
    pos = _as_rows("positions", positions, None, 3)
    n = pos.shape[0]
    vel = _as_rows("velocities", velocities, n, 3)
    eul = _as_rows("euler_deg", euler_deg, n, 3)
    om = np.zeros((n, 3)) if omegas is None else _as_rows("omegas", omegas, n, 3)
    params = piece_params(plate, fl.spec, n, sizes=sizes, masses=masses)
    ta, tb, tcn = piece_tables(plate)
    states = np.empty((n, N_STATE))
    states[:, 0:3] = pos
    states[:, 3:6] = vel
    states[:, 6:10] = euler_to_quaternion(eul)
    states[:, 10:13] = om
    g = float(fl.spec.gravity)
    vmax = np.ascontiguousarray(
        10.0 * fl.spec.speed + np.linalg.norm(vel, axis=1) + g * n_steps * dt
    )
    c = float(contact_distance)
    box = np.concatenate([fl.lo - c, fl.hi + c])
    m = n_steps // int(record_every) + 2 if paths else 0
    if n * m > MAX_PATH_ROWS:
        raise ValueError(
            f"paths for {n} pieces x {m} rows exceed {MAX_PATH_ROWS} rows: raise record_every"
        )
    path_buf = np.zeros((n, m, N_PATH))
    events = np.empty((n, N_EVENT))
    outcome = np.zeros(n, dtype=np.int8)
    steps = np.zeros(n, dtype=np.int64)
    n_path = np.zeros(n, dtype=np.int64)
    start = np.zeros(n, dtype=np.int64)
    start_path = np.zeros(n, dtype=np.int64)
    todo = np.arange(n)
    states = np.ascontiguousarray(states)
    # the fast field's whole-body tables are filled where the pieces read them: a piece
    # that reads a cell not filled yet stops there, the cells every stopped piece asked
    # for are filled together, and those pieces fly on from the step they stopped at (a
    # cell's values do not depend on when it was filled: the same bits as dense tables)
    with _threads(threads):
        while len(todo):
            whole = len(todo) == n
            paths_now = path_buf if whole else np.ascontiguousarray(path_buf[todo])
            ev, oc, st, npth, asked = integrate_batch(
                states if whole else np.ascontiguousarray(states[todo]),
                params if whole else np.ascontiguousarray(params[todo]),
                ta,
                tb,
                tcn,
                fl.field,
                float(fl.spec.density),
                g,
                fl.body,
                fl.pbox,
                box,
                float(dt),
                n_steps,
                float(plane_x),
                c,
                vmax if whole else np.ascontiguousarray(vmax[todo]),
                int(record_every),
                paths_now,
                start[todo],
                start_path[todo],
            )
            if not whole and m:
                path_buf[todo] = paths_now
            stopped = oc == OUTCOME_PENDING
            done = todo[~stopped]
            events[done] = ev[~stopped]
            outcome[done] = oc[~stopped]
            steps[done] = st[~stopped]
            n_path[done] = npth[~stopped]
            todo = todo[stopped]
            if len(todo):
                fl.fast.fill(asked[stopped])
                states[todo] = ev[stopped, 1:]
                start[todo] = st[stopped]
                start_path[todo] = npth[stopped]
    outcome, panel = _impacts(flow, fl, events, outcome)
    return events, outcome, steps, (path_buf, n_path) if paths else None, panel


# --------------------------------------------------------------------------- impacts
def _impacts(flow, fl: _Flow, events: np.ndarray, outcome: np.ndarray):
    """The panel hit by each struck piece, and the outcomes with a strike on an inlet face
    re-labelled ``ingested``; (outcome, panel), or (outcome, None) for a bare free stream."""
    if isinstance(flow, FlowSpec):
        return outcome, None
    panel = np.full(outcome.shape[0], -1, dtype=np.int64)
    hit = np.flatnonzero(outcome == OUTCOME_CODES["struck"])
    if hit.size:
        panel[hit] = nearest_panels(events[hit, 1:4], fl.body, fl.pbox)
        info = flow.mesh.info
        if info.get("face") is not None or info.get("vn_per_speed") is not None:
            inlet = intake_panels(flow.mesh)[panel[hit]]
            outcome = outcome.copy()
            outcome[hit[inlet]] = OUTCOME_CODES["ingested"]
    return outcome, panel


# --------------------------------------------------------------------------- API
def simulate_trajectory(
    flow,
    plate: PlateSpec | ChunkSpec | RodSpec | DiscSpec,
    position,
    velocity,
    euler_deg,
    omega=(0.0, 0.0, 0.0),
    dt: float = DEFAULT_DT,
    t_end: float = 1.0,
    plane_x: float = 6.5,
    contact_distance: float = 0.002,
    record_every: int = 1,
    velocity_model: str = "fast",
) -> Trajectory:
    """Fly one ice piece and keep its path.

    Parameters
    ----------
    flow : FlowSolution or FlowSpec
        Panel flow about the wing, or a bare free stream (no body, nothing to strike).
        Density and gravity come from its FlowSpec.
    plate : PlateSpec, ChunkSpec, RodSpec or DiscSpec
        The piece: its shape, size, mass and aerodynamic laws.
    position : (3,) m
        Initial centroid position.
    velocity : (3,) m/s
        Initial inertial velocity.
    euler_deg : (3,) deg
        Initial roll, pitch, yaw (aerospace Z-Y-X).
    omega : (3,) rad/s
        Initial body rates (P, Q, R).
    dt : float
        RK4 step, s.
    t_end : float
        Time-out, s.
    plane_x : float
        Collection plane x, m.
    contact_distance : float
        Strike margin around the wing surface, m.
    record_every : int
        Keep every k-th step of the path (the event point is always kept, last).
    velocity_model : {"fast", "exact"}
        "fast": the tabulated field, within 1e-3 U of the exact panel sum everywhere
        outside the contact margin (:mod:`icecore.flow.fastfield`); "exact": the panel sum.

    Returns
    -------
    Trajectory

    Raises
    ------
    SpecError
        A plate the spin law cannot take in this flow (see
        :func:`icecore.particle.plate.check_plate_for_flow`).
    ValueError
        Bad shapes, non-finite input or settings out of range.
    """
    events, outcome, steps, (buf, n_path), panel = _run(
        flow,
        plate,
        position,
        velocity,
        euler_deg,
        omega,
        dt,
        t_end,
        plane_x,
        contact_distance,
        None,
        None,
        None,
        True,
        record_every,
        velocity_model,
        None,
        np.asarray(position, dtype=np.float64).reshape(1, 3),
    )
    rows = buf[0, : int(n_path[0])]
    code = int(outcome[0])
    crossing = None
    if code == OUTCOME_CODES["crossed"]:
        ev = events[0]
        crossing = Crossing(
            float(ev[0]),
            float(ev[2]),
            float(ev[3]),
            ev[4:7].copy(),
            ev[7:11].copy(),
            ev[11:14].copy(),
        )
    return Trajectory(
        t=rows[:, 0].copy(),
        position=rows[:, 1:4].copy(),
        velocity=rows[:, 4:7].copy(),
        quaternion=rows[:, 7:11].copy(),
        omega=rows[:, 11:14].copy(),
        alpha=np.degrees(rows[:, 14]),
        beta=np.degrees(rows[:, 15]),
        outcome=OUTCOME_NAMES[code],
        crossing=crossing,
        steps=int(steps[0]),
        panel=-1 if panel is None else int(panel[0]),
    )


def simulate_batch(
    flow,
    plate: PlateSpec | ChunkSpec | RodSpec | DiscSpec,
    positions,
    velocities,
    euler_deg,
    omegas=None,
    dt: float = DEFAULT_DT,
    t_end: float = 1.0,
    plane_x: float = 6.5,
    contact_distance: float = 0.002,
    threads: int | None = None,
    *,
    sizes=None,
    masses=None,
    paths: bool = False,
    record_every: int = 10,
    velocity_model: str = "fast",
    y_range: tuple[float, float] | None = None,
    release=None,
    release_line=None,
) -> BatchResult:
    """Fly many ice pieces in parallel; one event record per piece.

    Parameters
    ----------
    flow : FlowSolution or FlowSpec
        As for :func:`simulate_trajectory`.
    plate : PlateSpec, ChunkSpec, RodSpec or DiscSpec
        The piece: its shape, aerodynamic laws and (unless ``sizes``/``masses`` are given)
        size and mass (``sizes`` as :func:`icecore.particle.shapes.piece_dims` orders them).
    positions, velocities, euler_deg : (n, 3)
        Initial centroid (m), velocity (m/s) and roll, pitch, yaw (deg) per piece.
    omegas : (n, 3), optional
        Initial body rates, rad/s (default 0).
    dt, t_end, plane_x, contact_distance :
        As for :func:`simulate_trajectory`.
    threads : int, optional
        Kernel threads for this call (default: numba's current setting).
    sizes : (n, 3), optional
        Per-piece (length, width, thickness), m (a randomised plate size); the mass follows
        the spec's density unless ``masses`` (n,) kg is given.
    paths : bool
        Also keep each piece's path, every ``record_every``-th step.
    velocity_model : {"fast", "exact"}
        As for :func:`simulate_trajectory`.
    y_range : (float, float), optional
        Span stations (m) the fast field's near-wing grids cover (the study's release
        stations, :attr:`StudySpec.release_y_range`); default the whole span.  Only speed
        depends on it: outside its grids the fast field takes the exact sum.
    release : (k, 3) array, optional
        On an aircraft, the release points (m) the fast field's grids are planned around
        (:func:`icecore.montecarlo.sampling.field_region`); default: the pieces'
        positions.  Only speed depends on it.
    release_line : ReleaseLine, optional
        The leading edge the pieces leave (:class:`icecore.flow.fastfield.ReleaseLine`):
        the fast field adds release grids next to it.  Only speed depends on it.

    Returns
    -------
    BatchResult
        Results are independent of ``threads``: each piece is integrated alone.
    """
    events, outcome, steps, rec, panel = _run(
        flow,
        plate,
        positions,
        velocities,
        euler_deg,
        omegas,
        dt,
        t_end,
        plane_x,
        contact_distance,
        threads,
        sizes,
        masses,
        paths,
        record_every,
        velocity_model,
        y_range,
        positions if release is None else release,
        release_line,
    )
    crossed = outcome == OUTCOME_CODES["crossed"]
    cross = np.where(crossed[:, None], events, np.nan)
    return BatchResult(
        outcome=outcome,
        t=cross[:, 0].copy(),
        y=cross[:, 2].copy(),
        z=cross[:, 3].copy(),
        velocity=cross[:, 4:7].copy(),
        quaternion=cross[:, 7:11].copy(),
        omega=cross[:, 11:14].copy(),
        final_t=events[:, 0].copy(),
        final_position=events[:, 1:4].copy(),
        final_velocity=events[:, 4:7].copy(),
        final_state=events[:, 1:14].copy(),
        steps=steps,
        paths=rec[0] if rec else None,
        path_length=rec[1] if rec else None,
        panel=panel,
    )
