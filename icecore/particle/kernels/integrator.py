"""Jitted 6-DOF integrator: the plate's right-hand side, the RK4 step, the batch driver.

State, parameter and table layouts are those of :mod:`icecore.particle.kernels.aero`; the
events a step is checked for (plane crossing, strike) are located by
:mod:`icecore.particle.kernels.events`.

Field ``field`` : ``FastField.flat_args()``, one flat tuple of ``N_SLOTS`` arrays (a
parallel loop cannot take nested tuples), its slots named in
:mod:`icecore.flow.kernels.field_layout`: grids (none for the exact velocity model), the body's and the wake's edge tables
(empty for a uniform free stream with no body) and the free stream; ``scratch``
(Vb + TREE_ROWS + Vw, 5) float64 is the field kernel's work array, one per piece.
:func:`field_velocity_at` is the one place that calls the field kernel.

Body ``body``, ``pbox``, ``box``: as :mod:`icecore.particle.kernels.events` says.

Event record ``ev`` (N_EVENT,) : ``t`` (s) then the 13-number state at the event.
Path rows (N_PATH,) : ``t``, the 13-number state, then alpha and beta (rad).
"""

from __future__ import annotations

import math

import numpy as np

from icecore._jit import borrowed, jit, prange
from icecore.flow.kernels.field_layout import (
    BODY_VERTS,
    WAKE_VERTS,
)
from icecore.flow.kernels.tables import PENDING_ROW, TREE_ROWS, fast_point_velocity
from icecore.particle.kernels.aero import (
    N_STATE,
    P_IX,
    P_IY,
    P_IZ,
    P_MASS,
    P_SHAPE,
    SHAPE_PLATE,
    _normalise_quaternion,
    aero_loads,
    piece_loads,
    rotation_matrix,
)
from icecore.particle.kernels.events import (
    OUTCOME_CROSSED,
    OUTCOME_DIVERGED,
    OUTCOME_STRUCK,
    OUTCOME_TIMEOUT,
    _hit,
    _in_box,
    hermite_state,
    plane_crossing_fraction,
    strike_fraction,
)

# --------------------------------------------------------------------------- layouts
N_EVENT = 14
N_PATH = 16
N_WORK = 8  # rows of the per-piece scratch array (state, derivatives, stages)
#: A piece stopped at a whole-body cell not tabulated yet (never an outcome of a flight:
#: :func:`icecore.particle.trajectory._run` fills the cell and flies the piece on)
OUTCOME_PENDING = -1


# --------------------------------------------------------------------------- dynamics
@jit(inline="always")
def field_velocity_at(px, py, pz, field, scratch):
    """Air velocity (m/s) at P (see the module docstring); the single call site of the flow
    layer's field kernel.  ``scratch`` holds the body tables' rows, then the wake's."""
    nb = field[BODY_VERTS].shape[0] + TREE_ROWS
    return fast_point_velocity(px, py, pz, field, scratch[:nb], scratch[nb:])


@jit(refcount=False)
def plate_rhs(y, dy, p, ta, tb, tcn, field, scratch, rho, g):
    """Time derivative of the 13-number state, written into ``dy``.

    Parameters
    ----------
    y : (13,) float64
        State (see the module docstring).
    dy : (>= 13,) float64
        Output: d(state)/dt (m/s, m/s², 1/s, rad/s²).
    p : (N_PARAMS,) float64
        Plate parameters.
    ta, tb, tcn : arrays
        C_N table.
    field : tuple
        Field-velocity arrays (``FastField.flat_args()``, see the module docstring).
    scratch : (Vb + TREE_ROWS + Vw, 5) float64
        Work array of the field kernel.
    rho : float
        Air density, kg/m³.
    g : float
        Gravity, m/s² (acts along -z).

    Returns
    -------
    alpha, beta : float
        Local angles of the relative wind, rad.
    """
    ua, va, wa = field_velocity_at(y[0], y[1], y[2], field, scratch)
    return plate_dynamics(y, dy, ua, va, wa, p, ta, tb, tcn, rho, g)


@jit(refcount=False)
def plate_dynamics(y, dy, ua, va, wa, p, ta, tb, tcn, rho, g):
    """:func:`plate_rhs` in the air velocity (ua, va, wa) m/s at the piece's centroid."""
    qw = y[6]
    qx = y[7]
    qy = y[8]
    qz = y[9]
    P = y[10]
    Q = y[11]
    R = y[12]
    rx = ua - y[3]
    ry = va - y[4]
    rz = wa - y[5]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation_matrix(qw, qx, qy, qz)
    ub = r00 * rx + r10 * ry + r20 * rz
    vb = r01 * rx + r11 * ry + r21 * rz
    wb = r02 * rx + r12 * ry + r22 * rz
    if int(p[P_SHAPE]) == SHAPE_PLATE:
        # the plate's one normal force, as it always was (its footprints stay bitwise)
        fz, mx, my, mz, alpha, beta = aero_loads(ub, vb, wb, P, Q, R, p, ta, tb, tcn, rho)
        fm = fz / p[P_MASS]
        dy[3] = r02 * fm
        dy[4] = r12 * fm
        dy[5] = r22 * fm - g
    else:
        fx, fy, fz, mx, my, mz, alpha, beta = piece_loads(ub, vb, wb, P, Q, R, p, ta, tb, tcn, rho)
        inv = 1.0 / p[P_MASS]
        dy[3] = (r00 * fx + r01 * fy + r02 * fz) * inv
        dy[4] = (r10 * fx + r11 * fy + r12 * fz) * inv
        dy[5] = (r20 * fx + r21 * fy + r22 * fz) * inv - g
    ix = p[P_IX]
    iy = p[P_IY]
    iz = p[P_IZ]
    dy[0] = y[3]
    dy[1] = y[4]
    dy[2] = y[5]
    dy[6] = 0.5 * (-qx * P - qy * Q - qz * R)
    dy[7] = 0.5 * (qw * P + qy * R - qz * Q)
    dy[8] = 0.5 * (qw * Q + qz * P - qx * R)
    dy[9] = 0.5 * (qw * R + qx * Q - qy * P)
    # Euler's equations, I dw/dt = M - w x (I w) (eq. 2.38), principal axes.
    dy[10] = (mx - (iz - iy) * Q * R) / ix
    dy[11] = (my - (ix - iz) * R * P) / iy
    dy[12] = (mz - (iy - ix) * P * Q) / iz
    return alpha, beta


@jit(inline="always")
def rk4_step(y, k1, dt, out, kn, k2, k3, k4, tmp, p, ta, tb, tcn, field, scratch, rho, g):
    """One classical RK4 step of :func:`plate_rhs` from ``y`` with ``k1 = f(y)`` given,
    the quaternion renormalised afterwards, and the derivative at the new state (the
    caller reuses it as the next step's k1).

    ``y, k1`` (13,) in; ``out`` (13,) the new state and ``kn`` (>= 13,) f(out);
    ``k2, k3, k4, tmp`` (>= 13,) scratch; ``dt`` s; the remaining arguments as for
    :func:`plate_rhs`.  Returns the local angles (rad) at the new state.

    The four evaluations share one call site, so the field kernel is inlined once, and
    the step is inlined into :func:`integrate_piece`: the field's arrays cross no
    function boundary per evaluation (each crossing cost more than a grid lookup).
    """
    alpha = 0.0
    beta = 0.0
    for s in range(4):
        pt = tmp
        if s < 3:
            h = dt if s == 2 else 0.5 * dt
            k_in = k1 if s == 0 else (k2 if s == 1 else k3)
            for j in range(N_STATE):
                tmp[j] = y[j] + h * k_in[j]
        else:
            c = dt / 6.0
            for j in range(N_STATE):
                out[j] = y[j] + c * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j])
            _normalise_quaternion(out)
            pt = out
        k_out = k2 if s == 0 else (k3 if s == 1 else (k4 if s == 2 else kn))
        ua, va, wa = field_velocity_at(pt[0], pt[1], pt[2], field, scratch)
        alpha, beta = plate_dynamics(pt, k_out, ua, va, wa, p, ta, tb, tcn, rho, g)
    return alpha, beta


# --------------------------------------------------------------------------- integrator
@jit(refcount=False)
def _write_event(ev, t, y):
    ev[0] = t
    for j in range(N_STATE):
        ev[j + 1] = y[j]


@jit(refcount=False)
def _write_path(path, k, t, y, alpha, beta):
    path[k, 0] = t
    for j in range(N_STATE):
        path[k, j + 1] = y[j]
    path[k, 14] = alpha
    path[k, 15] = beta


@jit(refcount=False)
def _finite_state(y):
    for j in range(N_STATE):
        if not math.isfinite(y[j]):
            return False
    return True


@jit(refcount=False)
def integrate_piece(
    y_init,
    p,
    ta,
    tb,
    tcn,
    field,
    scratch,
    rho,
    g,
    body,
    pbox,
    box,
    dt,
    n_steps,
    plane_x,
    contact,
    vmax,
    record_every,
    path,
    ev,
    work,
    s0,
    n_path0,
):
    """Fly one piece with fixed-step RK4 until an event, from step ``s0``.

    Parameters
    ----------
    y_init : (13,) float64
        Initial state (the quaternion is normalised here).
    p, ta, tb, tcn, field, scratch, rho, g :
        As for :func:`plate_rhs`.
    body : (Nb, 4, 3) float64
        Closed wing surface for the strike test, m.
    pbox : (Nb + G + S, 6) float64
        Its panels' and their groups' bounding boxes, m (:func:`icecore.particle.trajectory.panel_boxes`).
    box : (6,) float64
        Its bounding box grown by ``contact``, m.
    dt : float
        Time step, s.
    n_steps : int
        Steps before ``timeout`` (t_end = n_steps dt).
    plane_x : float
        Collection plane x, m; ``crossed`` when x passes it going downstream.
    contact : float
        Contact distance, m.
    vmax : float
        Speed (m/s) beyond which the piece is ``diverged``.
    record_every : int
        Keep every k-th step in ``path``.
    path : (M, N_PATH) float64
        Output path rows (M = 0: no path); M >= n_steps // record_every + 2.
    ev : (N_EVENT,) float64
        Output: time and state at the event (the located crossing or strike point, the
        final state at timeout, the last finite state when diverged).
    work : (N_WORK, N_PATH) float64
        Scratch.
    s0, n_path0 : int
        The step to start from, with ``y_init`` the state then (0: the initial state, its
        quaternion normalised here), and the path rows written before it.

    Returns
    -------
    outcome, steps, n_path, cell : int
        Outcome code, steps taken, path rows written, and -1; or, where a field
        evaluation read a whole-body cell not tabulated yet, :data:`OUTCOME_PENDING`, the
        step to start again from, the path rows written before it and that cell, with
        the state to start from in ``ev[1:]``.  Started again from there once the cell
        is filled, the piece flies exactly as if it had never stopped.
    """
    y = work[0]
    k1 = work[1]
    yn = work[2]
    kn = work[3]
    k2 = work[4]
    k3 = work[5]
    k4 = work[6]
    tmp = work[7]
    asked = field[BODY_VERTS].shape[0] + PENDING_ROW
    for j in range(N_STATE):
        y[j] = y_init[j]
    if s0 == 0:
        _normalise_quaternion(y)
    record = path.shape[0] > 0
    n_path = n_path0
    scratch[asked, 0] = 0.0
    alpha, beta = plate_rhs(y, k1, p, ta, tb, tcn, field, scratch, rho, g)
    if scratch[asked, 0] != 0.0:
        _write_event(ev, s0 * dt, y_init)
        return OUTCOME_PENDING, s0, n_path0, int(scratch[asked, 0]) - 1
    if s0 == 0:
        if not _finite_state(y):
            _write_event(ev, 0.0, y)
            return OUTCOME_DIVERGED, 0, n_path, -1
        if _in_box(y[0], y[1], y[2], box) and _hit(y[0], y[1], y[2], body, pbox, contact, np.inf):
            _write_event(ev, 0.0, y)
            if record:
                _write_path(path, 0, 0.0, y, alpha, beta)
                n_path = 1
            return OUTCOME_STRUCK, 0, n_path, -1
    outcome = OUTCOME_TIMEOUT
    steps = n_steps
    t_event = n_steps * dt
    s_event = -1.0
    # where the piece starts again if the event's last evaluation reads a pending cell:
    # the event's step (its start state is kept), or the end for a timeout
    last = n_steps
    last_path = n_path
    for i in range(s0, n_steps):
        t0 = i * dt
        last = i
        last_path = n_path
        if record and i % record_every == 0:
            _write_path(path, n_path, t0, y, alpha, beta)
            n_path += 1
        a_n, b_n = rk4_step(
            y, k1, dt, yn, kn, k2, k3, k4, tmp, p, ta, tb, tcn, field, scratch, rho, g
        )
        if scratch[asked, 0] != 0.0:
            _write_event(ev, t0, y)
            return OUTCOME_PENDING, i, last_path, int(scratch[asked, 0]) - 1
        wn = math.sqrt(yn[10] * yn[10] + yn[11] * yn[11] + yn[12] * yn[12])
        sp = math.sqrt(yn[3] * yn[3] + yn[4] * yn[4] + yn[5] * yn[5])
        if not _finite_state(yn) or wn * dt > math.pi or sp > vmax:
            _write_event(ev, t0, y)
            outcome = OUTCOME_DIVERGED
            steps = i
            break
        alpha, beta = a_n, b_n
        # ---- crossing of the collection plane, located on the Hermite path
        s_cross = -1.0
        if y[0] < plane_x and yn[0] >= plane_x:
            s_cross = plane_crossing_fraction(y, k1, yn, kn, dt, plane_x)
        # ---- strike: only when the step (its Hermite path's bounding box) meets the box
        s_strike = -1.0
        ex = yn[0] - y[0]
        ey = yn[1] - y[1]
        ez = yn[2] - y[2]
        ell = math.sqrt(ex * ex + ey * ey + ez * ez)
        # how far the cubic may bow away from its chord (its velocities' spread about the
        # chord's mean velocity, times dt / 4): a conservative margin
        vbx = ex / dt
        vby = ey / dt
        vbz = ez / dt
        bow = (
            0.25
            * dt
            * (
                math.sqrt((y[3] - vbx) ** 2 + (y[4] - vby) ** 2 + (y[5] - vbz) ** 2)
                + math.sqrt((yn[3] - vbx) ** 2 + (yn[4] - vby) ** 2 + (yn[5] - vbz) ** 2)
            )
        )
        if (
            min(y[0], yn[0]) - bow <= box[3]
            and max(y[0], yn[0]) + bow >= box[0]
            and min(y[1], yn[1]) - bow <= box[4]
            and max(y[1], yn[1]) + bow >= box[1]
            and min(y[2], yn[2]) - bow <= box[5]
            and max(y[2], yn[2]) + bow >= box[2]
        ):
            s_strike = strike_fraction(y, k1, yn, kn, dt, body, pbox, contact, ell + 4.0 * bow, tmp)
        if s_strike >= 0.0 and (s_cross < 0.0 or s_strike <= s_cross):
            s_event = s_strike
            outcome = OUTCOME_STRUCK
        elif s_cross >= 0.0:
            s_event = s_cross
            outcome = OUTCOME_CROSSED
        if s_event >= 0.0:
            hermite_state(y, k1, yn, kn, s_event, dt, tmp)
            if outcome == OUTCOME_CROSSED:
                tmp[0] = plane_x
            t_event = t0 + s_event * dt
            _write_event(ev, t_event, tmp)
            steps = i + 1
            break
        for j in range(N_STATE):
            y[j] = yn[j]
            k1[j] = kn[j]
    if outcome == OUTCOME_TIMEOUT:
        last = n_steps
        last_path = n_path
        _write_event(ev, t_event, y)
    if record and n_path < path.shape[0]:
        for j in range(N_STATE):
            tmp[j] = ev[j + 1]
        a_ev, b_ev = plate_rhs(tmp, kn, p, ta, tb, tcn, field, scratch, rho, g)
        if scratch[asked, 0] != 0.0:
            # y is still the state the event's step started from (or the final state)
            _write_event(ev, last * dt, y)
            return OUTCOME_PENDING, last, last_path, int(scratch[asked, 0]) - 1
        if n_path == 0 or path[n_path - 1, 0] < ev[0]:
            _write_path(path, n_path, ev[0], tmp, a_ev, b_ev)
            n_path += 1
    return outcome, steps, n_path, -1


@jit(parallel=True)
def integrate_batch(
    states,
    params,
    ta,
    tb,
    tcn,
    field,
    rho,
    g,
    body,
    pbox,
    box,
    dt,
    n_steps,
    plane_x,
    contact,
    vmax,
    record_every,
    paths,
    start,
    start_path,
):
    """Fly many pieces in parallel (one ``prange`` iteration per piece).

    Parameters
    ----------
    states : (n, 13) float64
        Initial states.
    params : (n, N_PARAMS) float64
        Per-piece plate parameters.
    ta, tb, tcn, field, rho, g, body, pbox, box, dt, n_steps, plane_x, contact :
        As for :func:`integrate_piece` (shared by all pieces).
    vmax : (n,) float64
        Divergence speed per piece, m/s.
    record_every : int
        Path decimation.
    paths : (n, M, N_PATH) float64
        Output paths (M = 0: none recorded).
    start, start_path : (n,) int64
        The step each piece starts from (``states`` its state then) and the path rows it
        wrote before (:func:`integrate_piece`; 0 for a new piece).

    Returns
    -------
    events : (n, N_EVENT) float64
        Time (s) and state at each piece's event.
    outcome : (n,) int8
        Outcome codes (:data:`OUTCOME_PENDING`: stopped at a cell not tabulated yet).
    steps, n_path : (n,) int64
        Steps taken; path rows written.
    cell : (n,) int64
        The cell a stopped piece asked for (-1 for the others).
    """
    n = states.shape[0]
    events = np.empty((n, N_EVENT))
    outcome = np.zeros(n, dtype=np.int8)
    steps = np.zeros(n, dtype=np.int64)
    n_path = np.zeros(n, dtype=np.int64)
    cell = np.full(n, -1, dtype=np.int64)
    for i in prange(n):
        work = np.empty((N_WORK, N_PATH))
        scratch = np.empty((field[BODY_VERTS].shape[0] + TREE_ROWS + field[WAKE_VERTS].shape[0], 5))
        # every array below is passed down to each field evaluation: borrowed, so that the
        # threads do not fight over their reference counts (see icecore._jit.borrowed)
        o, st, npth, c = integrate_piece(
            *borrowed((states[i], params[i], ta, tb, tcn)),
            borrowed(field),
            borrowed(scratch),
            rho,
            g,
            *borrowed((body, pbox, box)),
            dt,
            n_steps,
            plane_x,
            contact,
            vmax[i],
            record_every,
            *borrowed((paths[i], events[i], work)),
            start[i],
            start_path[i],
        )
        outcome[i] = o
        steps[i] = st
        n_path[i] = npth
        cell[i] = c
    return events, outcome, steps, n_path, cell
