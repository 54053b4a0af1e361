"""Jitted 6-DOF flat-plate kernels: right-hand side, RK4 step, events, batch driver.

The model is PHYSICS.md sections 3-4 (thesis 2.2 and 2.5).  Everything here works on plain
float64 arrays and scalars and imports only the field-velocity kernels below it
(:mod:`icecore.flow.kernels`); the Python layer (:mod:`icecore.particle.plate`,
:mod:`icecore.particle.trajectory`) packs specs into these arrays.

Conventions
-----------
State ``y`` (13,) : position (m, inertial), velocity (m/s, inertial), unit quaternion
``(w, x, y, z)`` (scalar first, Hamilton product, rotates body vectors into the inertial
frame), body rates ``(P, Q, R)`` (rad/s).  Body axes: x along the plate length L, y along
its width l, z along its normal (thickness e).

Plate parameters ``p`` (N_PARAMS,) : one float64 vector per piece, laid out by the
``P_*`` indices below (sizes m, mass kg, inertias kg m², law codes stored as floats).

Aerodynamic tables ``ta`` (na,) rad, ``tb`` (nb,) rad, ``tcn`` (na, nb) : the tabulated
C_N(|alpha|, beta) of the ``table`` law (any small dummy arrays for the other laws).

Field ``field`` : ``FastField.flat_args()``, one flat tuple of 37 arrays (a parallel loop
cannot take nested tuples) laid out as :func:`icecore.flow.kernels.tables.body_velocity` says:
grids (none for the exact velocity model), the body's and the wake's edge tables (empty
for a uniform free stream with no body) and the free stream; ``scratch`` (Vb + Vw, 5)
float64 is the field kernel's work array, one per piece.  :func:`field_velocity_at` is the one place
that calls the field kernel.

Body ``body`` (Nb, 4, 3) m : the closed wing surface used by the strike test (no wake),
``bsph`` (Nb, 4) m : each panel's bounding sphere (centre x, y, z, radius), and
``box`` (6,) m : its axis-aligned bounding box ``(xmin, ymin, zmin, xmax, ymax, zmax)``
already grown by the contact distance (an empty box, min > max, disables strikes).

Event record ``ev`` (N_EVENT,) : ``t`` (s) then the 13-number state at the event.
Path rows (N_PATH,) : ``t``, the 13-number state, then alpha and beta (rad).
"""

from __future__ import annotations

import math

import numpy as np

from icecore._jit import jit, prange
from icecore.flow.kernels.influence import FOUR_PI, quad_solid_angle
from icecore.flow.kernels.tables import fast_point_velocity

# --------------------------------------------------------------------------- layouts
N_STATE = 13
N_EVENT = 14
N_PATH = 16
N_WORK = 8  # rows of the per-piece scratch array (state, derivatives, stages)

P_LENGTH = 0  # L, m (body x)
P_WIDTH = 1  # l, m (body y)
P_THICKNESS = 2  # e, m (body z)
P_MASS = 3  # kg
P_IX = 4  # kg m²
P_IY = 5
P_IZ = 6
P_CN_LAW = 7  # CN_* code
P_CN90 = 8  # C_N at 90 deg for the ``sin`` law
P_MOMENT_LAW = 9  # MOMENT_* code
P_K = 10  # k_dm (linear law) or k (damping law)
P_P0_FACTOR = 11  # (0.516 - 1.25 e/l) of P0 = 2 (0.516 - 1.25 e/l) |V_r| / l, > 0
P_CP_LAW = 12  # CP_* code
P_CN_SCALE = 13  # multiplies C_N of every law (PlateSpec.cn_scale, 1 = the law as published)
P_CP_OFFSET = 14  # centre-of-pressure offset at alpha = 0, fraction of the wind chord (0.25)
N_PARAMS = 15

CN_LINDENBURG = 0
CN_SIN = 1
CN_TABLE = 2
MOMENT_LINEAR = 0
MOMENT_DAMPING = 1
MOMENT_NONE = 2
CP_LINEAR = 0

# Q0 = Q0_FACTOR |V_r| / L (eq. 2.50)
Q0_FACTOR = 0.8

# Outcome codes (int8).  0 is never returned for a finished piece.
OUTCOME_NONE = 0
OUTCOME_CROSSED = 1
OUTCOME_STRUCK = 2
OUTCOME_TIMEOUT = 3
OUTCOME_DIVERGED = 4

# Below this relative wind (m/s) the plate feels no aerodynamic load: alpha, beta and
# P0, Q0 are undefined there, and every load vanishes continuously as |V_r| -> 0 anyway.
VR_EPS = 1e-12

HALF_PI = 0.5 * math.pi

# Bisection steps that locate a strike inside its sub-interval (2^-20 of it).
_STRIKE_BISECT = 20
# Smallest advance (fraction of a step) of the strike search: a path that dips into the
# contact shell and out again within 1/256 of one step's travel can be missed.
_STRIKE_MIN_ADVANCE = 1.0 / 256.0
_STRIKE_MAX_SAMPLES = 400


# --------------------------------------------------------------------------- attitude
@jit
def quat_from_euler(roll, pitch, yaw):
    """Unit quaternion (w, x, y, z) of aerospace Z-Y-X Euler angles (rad): body -> inertial.

    ``q = q_z(yaw) (x) q_y(pitch) (x) q_x(roll)``.  The thesis's eq. 2.42-2.43 is the same
    rotation written for the inverse (inertial -> body) with its own sign convention.
    """
    cr = math.cos(0.5 * roll)
    sr = math.sin(0.5 * roll)
    cp = math.cos(0.5 * pitch)
    sp = math.sin(0.5 * pitch)
    cy = math.cos(0.5 * yaw)
    sy = math.sin(0.5 * yaw)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


@jit
def rotation_matrix(qw, qx, qy, qz):
    """Body -> inertial rotation matrix entries (r00, r01, ..., r22) of the quaternion,
    divided by |q|² so that the RK4 stages, whose q is not exactly unit, still rotate."""
    inv = 1.0 / (qw * qw + qx * qx + qy * qy + qz * qz)
    return (
        (qw * qw + qx * qx - qy * qy - qz * qz) * inv,
        2.0 * (qx * qy - qw * qz) * inv,
        2.0 * (qx * qz + qw * qy) * inv,
        2.0 * (qx * qy + qw * qz) * inv,
        (qw * qw - qx * qx + qy * qy - qz * qz) * inv,
        2.0 * (qy * qz - qw * qx) * inv,
        2.0 * (qx * qz - qw * qy) * inv,
        2.0 * (qy * qz + qw * qx) * inv,
        (qw * qw - qx * qx - qy * qy + qz * qz) * inv,
    )


# --------------------------------------------------------------------------- aerodynamics
@jit
def relative_angles(ub, vb, wb):
    """Local angles (eq. 2.40) of the relative wind (ub, vb, wb) m/s in body axes.

    Returns
    -------
    alpha, beta : float, rad
        ``alpha = asin(w_r / |V_r|)`` in [-pi/2, pi/2], ``beta = asin(v_r / (|V_r| cos alpha))``
        in [-pi/2, pi/2]; both 0 for |V_r| -> 0 and beta 0 when the wind is along the
        normal (cos alpha -> 0), never NaN.
    """
    vv = math.sqrt(ub * ub + vb * vb + wb * wb)
    if not vv > VR_EPS:
        return 0.0, 0.0
    sa = min(1.0, max(-1.0, wb / vv))
    s = math.sqrt(ub * ub + vb * vb)
    beta = 0.0
    if s > 0.0:
        beta = math.asin(min(1.0, max(-1.0, vb / s)))
    return math.asin(sa), beta


@jit
def wind_chord(ub, vb, length, width):
    """Mean extent c (m) of the plate along the in-plane wind (ub, vb), eq. 2.45 corrected.

    ``c = L l / (L |sin beta| + l |cos beta|)``, beta from the body x (length) axis, so
    ``c = L`` for a wind along the length and ``c = l`` across it.  The thesis's eq. 2.45
    prints ``L |cos beta| + l |sin beta|``, which gives c = l for a wind along the length:
    with x along L (which P0 ~ 1/l about x and the l² L, L² l factors of eq. 2.48 imply)
    that is a slip.  With no in-plane wind (alpha = 90 deg) c = L by convention (the centre
    of pressure is at the centroid there whatever c is).
    """
    s = math.sqrt(ub * ub + vb * vb)
    den = length * abs(vb) + width * abs(ub)
    if den > 0.0:
        return length * width * s / den
    return length


@jit
def _locate(x, grid):
    """Index i and weight w with ``x ~ (1-w) grid[i] + w grid[i+1]``, clamped to the ends."""
    n = grid.shape[0]
    if n < 2 or x <= grid[0]:
        return 0, 0.0
    if x >= grid[n - 1]:
        return n - 2, 1.0
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if grid[mid] <= x:
            lo = mid
        else:
            hi = mid
    return lo, (x - grid[lo]) / (grid[lo + 1] - grid[lo])


@jit
def table_cn(abs_alpha, beta, ta, tb, tcn):
    """Bilinear C_N from the table ``tcn`` (na, nb) over |alpha| ``ta`` (na,) rad and beta
    ``tb`` (nb,) rad, clamped at the table's edges.  A table whose beta column starts at or
    above 0 is read at |beta| (the plate is symmetric about its x axis)."""
    b = beta
    if tb[0] >= 0.0:
        b = abs(beta)
    i, wa = _locate(abs_alpha, ta)
    if tb.shape[0] < 2:
        if ta.shape[0] < 2:
            return tcn[0, 0]
        return (1.0 - wa) * tcn[i, 0] + wa * tcn[i + 1, 0]
    j, wb = _locate(b, tb)
    if ta.shape[0] < 2:
        return (1.0 - wb) * tcn[0, j] + wb * tcn[0, j + 1]
    return (1.0 - wa) * ((1.0 - wb) * tcn[i, j] + wb * tcn[i, j + 1]) + wa * (
        (1.0 - wb) * tcn[i + 1, j] + wb * tcn[i + 1, j + 1]
    )


@jit
def lindenburg_cn(sin_alpha, aspect_ratio):
    """Lindenburg (ECN-RX--01-004, 2001) large-angle flat-plate normal-force coefficient.

    ``C_N = 2 sin a [1 / (0.56 + 0.44 sin a) - 0.41 (1 - exp(-17 / AR))]`` for ``sin a``
    = |sin alpha| in [0, 1]; >= 0 everywhere, 1.18 at 90 deg for AR <= ~2 (square plate).
    """
    return (
        2.0
        * sin_alpha
        * (1.0 / (0.56 + 0.44 * sin_alpha) - 0.41 * (1.0 - math.exp(-17.0 / aspect_ratio)))
    )


@jit
def normal_force_coefficient(ub, vb, wb, p, ta, tb, tcn):
    """C_N (>= 0 for the built-in laws) of the plate ``p`` in the relative wind
    (ub, vb, wb) m/s, body axes; 0 when |V_r| -> 0.

    ``p[P_CN_LAW]``: ``CN_LINDENBURG`` (aspect ratio seen by the in-plane wind,
    AR_eff = L l / c², see :func:`wind_chord`), ``CN_SIN`` (``cn90 |sin alpha|``, Hoerner) or
    ``CN_TABLE`` (:func:`table_cn`); every law is multiplied by ``p[P_CN_SCALE]``.
    """
    vv = math.sqrt(ub * ub + vb * vb + wb * wb)
    if not vv > VR_EPS:
        return 0.0
    sa = min(1.0, abs(wb) / vv)
    law = int(p[P_CN_LAW])
    if law == CN_SIN:
        return p[P_CN_SCALE] * p[P_CN90] * sa
    if law == CN_TABLE:
        alpha, beta = relative_angles(ub, vb, wb)
        return p[P_CN_SCALE] * table_cn(abs(alpha), beta, ta, tb, tcn)
    c = wind_chord(ub, vb, p[P_LENGTH], p[P_WIDTH])
    return p[P_CN_SCALE] * lindenburg_cn(sa, p[P_LENGTH] * p[P_WIDTH] / (c * c))


@jit
def centre_of_pressure(ub, vb, wb, length, width):
    """Centre-of-pressure offset (x_cp, y_cp) m from the centroid in the plate plane
    (eq. 2.44-2.45, the ``linear`` law).

    ``d = (c/4) (90 deg - |alpha|) / 90 deg`` (quarter chord at alpha = 0, centroid at 90),
    along ``(cos zeta, sin zeta)`` with ``tan zeta = tan beta / (L / l)``, signed so that the
    offset points to the upwind edge (against the in-plane wind).
    """
    vv = math.sqrt(ub * ub + vb * vb + wb * wb)
    if not vv > VR_EPS:
        return 0.0, 0.0
    ex = length * ub
    ey = width * vb
    en = math.sqrt(ex * ex + ey * ey)
    if not en > 0.0:
        return 0.0, 0.0
    alpha = math.asin(min(1.0, abs(wb) / vv))
    d = 0.25 * wind_chord(ub, vb, length, width) * (1.0 - alpha / HALF_PI)
    return -d * ex / en, -d * ey / en


@jit
def _sign(x):
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@jit
def aero_loads(ub, vb, wb, P, Q, R, p, ta, tb, tcn, rho):
    """Aerodynamic force and moment on the plate, body axes.

    Parameters
    ----------
    ub, vb, wb : float
        Relative wind V_air - v in body axes, m/s.
    P, Q, R : float
        Body rates, rad/s.
    p : (N_PARAMS,) float64
        Plate parameters.
    ta, tb, tcn : (na,) rad, (nb,) rad, (na, nb)
        C_N table (``table`` law only).
    rho : float
        Air density, kg/m³.

    Returns
    -------
    fz, mx, my, mz, alpha, beta : float
        Normal force (N, body z; eq. 2.39 ``0.5 rho |V_r|² L l C_N sign(w_r)``: it pushes the
        plate with the wind), moment (N m: centre-of-pressure moment r_cp x F, eq. 2.47, plus
        the rotational moment, eq. 2.48-2.50) and the local angles (rad).
    """
    v2 = ub * ub + vb * vb + wb * wb
    vv = math.sqrt(v2)
    if not vv > VR_EPS:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    L = p[P_LENGTH]
    l = p[P_WIDTH]
    alpha, beta = relative_angles(ub, vb, wb)
    cn = normal_force_coefficient(ub, vb, wb, p, ta, tb, tcn)
    fz = 0.5 * rho * v2 * L * l * cn * _sign(wb)
    xcp, ycp = centre_of_pressure(ub, vb, wb, L, l)
    cps = p[P_CP_OFFSET] / 0.25  # PlateSpec.cp_offset relative to the quarter chord of eq. 2.44
    mx = cps * ycp * fz
    my = -cps * xcp * fz
    law = int(p[P_MOMENT_LAW])
    if law != MOMENT_NONE:
        k = p[P_K]
        # x = |P| / P0 with P0 = 2 f |V_r| / l; every term is multiplied out by |V_r|² so
        # that |V_r| -> 0 gives no moment and no division (|V_r|² x = |V_r| |P| l / (2 f)).
        cx = 0.5 * rho * l * l * L * k
        cy = 0.5 * rho * L * L * l * k
        px = vv * P * l / (2.0 * p[P_P0_FACTOR])
        qy = vv * Q * L / Q0_FACTOR
        if law == MOMENT_LINEAR:
            # F_DM(x) = k (1 - x): drives the spin below P0, brakes it above (autorotation).
            mx += cx * (v2 * _sign(P) - px)
            my += cy * (v2 * _sign(Q) - qy)
        else:
            # F_DM(x) = -k x: pure rotary damping.
            mx -= cx * px
            my -= cy * qy
    return fz, mx, my, 0.0, alpha, beta


# --------------------------------------------------------------------------- dynamics
@jit
def field_velocity_at(px, py, pz, field, scratch):
    """Air velocity (m/s) at P (see the module docstring); the single call site of the flow
    layer's field kernel.  ``scratch`` holds the body tables' rows, then the wake's."""
    nb = field[15].shape[0]
    return fast_point_velocity(px, py, pz, field, scratch[:nb], scratch[nb:])


@jit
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
    scratch : (V, 5) float64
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
    qw = y[6]
    qx = y[7]
    qy = y[8]
    qz = y[9]
    P = y[10]
    Q = y[11]
    R = y[12]
    ua, va, wa = field_velocity_at(y[0], y[1], y[2], field, scratch)
    rx = ua - y[3]
    ry = va - y[4]
    rz = wa - y[5]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation_matrix(qw, qx, qy, qz)
    ub = r00 * rx + r10 * ry + r20 * rz
    vb = r01 * rx + r11 * ry + r21 * rz
    wb = r02 * rx + r12 * ry + r22 * rz
    fz, mx, my, mz, alpha, beta = aero_loads(ub, vb, wb, P, Q, R, p, ta, tb, tcn, rho)
    fm = fz / p[P_MASS]
    ix = p[P_IX]
    iy = p[P_IY]
    iz = p[P_IZ]
    dy[0] = y[3]
    dy[1] = y[4]
    dy[2] = y[5]
    dy[3] = r02 * fm
    dy[4] = r12 * fm
    dy[5] = r22 * fm - g
    dy[6] = 0.5 * (-qx * P - qy * Q - qz * R)
    dy[7] = 0.5 * (qw * P + qy * R - qz * Q)
    dy[8] = 0.5 * (qw * Q + qz * P - qx * R)
    dy[9] = 0.5 * (qw * R + qx * Q - qy * P)
    # Euler's equations, I dw/dt = M - w x (I w) (eq. 2.38), principal axes.
    dy[10] = (mx - (iz - iy) * Q * R) / ix
    dy[11] = (my - (ix - iz) * R * P) / iy
    dy[12] = (mz - (iy - ix) * P * Q) / iz
    return alpha, beta


@jit
def rk4_step(y, k1, dt, out, k2, k3, k4, tmp, p, ta, tb, tcn, field, scratch, rho, g):
    """One classical RK4 step of :func:`plate_rhs` from ``y`` with ``k1 = f(y)`` given
    (the caller reuses the end-of-step derivative as the next step's k1), the quaternion
    renormalised afterwards.

    ``y, k1`` (13,) in; ``out`` (13,) the new state; ``k2, k3, k4, tmp`` (>= 13,) scratch;
    ``dt`` s; the remaining arguments as for :func:`plate_rhs`.
    """
    h = 0.5 * dt
    for j in range(N_STATE):
        tmp[j] = y[j] + h * k1[j]
    plate_rhs(tmp, k2, p, ta, tb, tcn, field, scratch, rho, g)
    for j in range(N_STATE):
        tmp[j] = y[j] + h * k2[j]
    plate_rhs(tmp, k3, p, ta, tb, tcn, field, scratch, rho, g)
    for j in range(N_STATE):
        tmp[j] = y[j] + dt * k3[j]
    plate_rhs(tmp, k4, p, ta, tb, tcn, field, scratch, rho, g)
    c = dt / 6.0
    for j in range(N_STATE):
        out[j] = y[j] + c * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j])
    _normalise_quaternion(out)


@jit
def _normalise_quaternion(y):
    n = math.sqrt(y[6] * y[6] + y[7] * y[7] + y[8] * y[8] + y[9] * y[9])
    if n > 0.0:
        y[6] /= n
        y[7] /= n
        y[8] /= n
        y[9] /= n


# --------------------------------------------------------------------------- interpolation
@jit
def _hermite_basis(s):
    s2 = s * s
    s3 = s2 * s
    return 2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2


@jit
def hermite_state(y0, f0, y1, f1, s, dt, out):
    """Cubic Hermite interpolation of the state inside a step at fraction ``s`` in [0, 1].

    Each component uses its own value and derivative at both ends, so the position is
    interpolated from position and velocity and the velocity from velocity and
    acceleration (fourth-order local error, like the RK4 step itself); the quaternion is
    renormalised.  ``y0, f0, y1, f1`` (13,), ``dt`` s, ``out`` (>= 13,).
    """
    h00, h10, h01, h11 = _hermite_basis(s)
    for j in range(N_STATE):
        out[j] = h00 * y0[j] + h10 * dt * f0[j] + h01 * y1[j] + h11 * dt * f1[j]
    _normalise_quaternion(out)


@jit
def _hermite_component(y0, f0, y1, f1, s, dt, j):
    h00, h10, h01, h11 = _hermite_basis(s)
    return h00 * y0[j] + h10 * dt * f0[j] + h01 * y1[j] + h11 * dt * f1[j]


@jit
def plane_crossing_fraction(y0, f0, y1, f1, dt, plane_x):
    """Fraction s in [0, 1] of the step at which the Hermite path crosses x = plane_x,
    given ``y0[0] < plane_x <= y1[0]`` (safeguarded Newton on the bracketing cubic)."""
    lo = 0.0
    hi = 1.0
    flo = y0[0] - plane_x
    fhi = y1[0] - plane_x
    if fhi == 0.0:
        return 1.0
    s = flo / (flo - fhi)
    for _ in range(60):
        h00, h10, h01, h11 = _hermite_basis(s)
        fs = h00 * y0[0] + h10 * dt * f0[0] + h01 * y1[0] + h11 * dt * f1[0] - plane_x
        if fs == 0.0:
            return s
        if fs < 0.0:
            lo = s
        else:
            hi = s
        d00 = 6.0 * s * s - 6.0 * s
        d10 = 3.0 * s * s - 4.0 * s + 1.0
        d11 = 3.0 * s * s - 2.0 * s
        dfs = d00 * (y0[0] - y1[0]) + d10 * dt * f0[0] + d11 * dt * f1[0]
        sn = s - fs / dfs if dfs != 0.0 else 0.5 * (lo + hi)
        if not (lo < sn < hi):
            sn = 0.5 * (lo + hi)
        if abs(sn - s) <= 1e-15:
            return sn
        s = sn
    return s


# --------------------------------------------------------------------------- strike test
@jit
def _segment_distance2(px, py, pz, ax, ay, az, bx, by, bz):
    ex = bx - ax
    ey = by - ay
    ez = bz - az
    wx = px - ax
    wy = py - ay
    wz = pz - az
    ee = ex * ex + ey * ey + ez * ez
    t = 0.0
    if ee > 0.0:
        t = min(1.0, max(0.0, (wx * ex + wy * ey + wz * ez) / ee))
    dx = wx - t * ex
    dy = wy - t * ey
    dz = wz - t * ez
    return dx * dx + dy * dy + dz * dz


@jit
def triangle_distance2(px, py, pz, ax, ay, az, bx, by, bz, cx, cy, cz):
    """Squared distance (m²) from P to the triangle (a, b, c); a degenerate triangle (a
    repeated corner of a quad) is treated as its edges."""
    e1x = bx - ax
    e1y = by - ay
    e1z = bz - az
    e2x = cx - ax
    e2y = cy - ay
    e2z = cz - az
    nx = e1y * e2z - e1z * e2y
    ny = e1z * e2x - e1x * e2z
    nz = e1x * e2y - e1y * e2x
    nn = nx * nx + ny * ny + nz * nz
    scale = e1x * e1x + e1y * e1y + e1z * e1z + e2x * e2x + e2y * e2y + e2z * e2z
    if nn > 1e-24 * scale * scale:
        wx = px - ax
        wy = py - ay
        wz = pz - az
        # P projects inside when it lies on the inner side of all three edges.
        s1 = (e1y * wz - e1z * wy) * nx + (e1z * wx - e1x * wz) * ny + (e1x * wy - e1y * wx) * nz
        fx = cx - bx
        fy = cy - by
        fz = cz - bz
        vx = px - bx
        vy = py - by
        vz = pz - bz
        s2 = (fy * vz - fz * vy) * nx + (fz * vx - fx * vz) * ny + (fx * vy - fy * vx) * nz
        gx = ax - cx
        gy = ay - cy
        gz = az - cz
        ux = px - cx
        uy = py - cy
        uz = pz - cz
        s3 = (gy * uz - gz * uy) * nx + (gz * ux - gx * uz) * ny + (gx * uy - gy * ux) * nz
        if s1 >= 0.0 and s2 >= 0.0 and s3 >= 0.0:
            h = wx * nx + wy * ny + wz * nz
            return h * h / nn
    d = _segment_distance2(px, py, pz, ax, ay, az, bx, by, bz)
    d = min(d, _segment_distance2(px, py, pz, bx, by, bz, cx, cy, cz))
    return min(d, _segment_distance2(px, py, pz, cx, cy, cz, ax, ay, az))


@jit
def surface_distance(px, py, pz, body, bsph):
    """Distance (m) from P to the panel surface ``body`` (Nb, 4, 3) m, each quad split into
    the triangles (c0, c1, c2), (c0, c2, c3) as the doublet kernel splits it; inf for
    no panels.  ``bsph`` (Nb, 4) m: each panel's bounding sphere, which lets panels that
    cannot be nearer than the best so far be skipped."""
    best = np.inf
    for j in range(body.shape[0]):
        dx = px - bsph[j, 0]
        dy = py - bsph[j, 1]
        dz = pz - bsph[j, 2]
        lower = math.sqrt(dx * dx + dy * dy + dz * dz) - bsph[j, 3]
        if lower > 0.0 and lower * lower >= best:
            continue
        c = body[j]
        d = triangle_distance2(
            px,
            py,
            pz,
            c[0, 0],
            c[0, 1],
            c[0, 2],
            c[1, 0],
            c[1, 1],
            c[1, 2],
            c[2, 0],
            c[2, 1],
            c[2, 2],
        )
        if d < best:
            best = d
        d = triangle_distance2(
            px,
            py,
            pz,
            c[0, 0],
            c[0, 1],
            c[0, 2],
            c[2, 0],
            c[2, 1],
            c[2, 2],
            c[3, 0],
            c[3, 1],
            c[3, 2],
        )
        if d < best:
            best = d
    return math.sqrt(best)


@jit
def inside_body(px, py, pz, body):
    """True when P lies inside the closed outward surface ``body`` (Nb, 4, 3) m: the sum of
    unit doublet potentials, -sum(Omega) / 4 pi, is +1 inside and 0 outside."""
    acc = 0.0
    for j in range(body.shape[0]):
        acc += quad_solid_angle(px, py, pz, body[j])
    return -acc / FOUR_PI > 0.5


@jit
def _in_box(px, py, pz, box):
    return box[0] <= px <= box[3] and box[1] <= py <= box[4] and box[2] <= pz <= box[5]


@jit
def _hit(px, py, pz, body, bsph, contact, depth_limit):
    """Within ``contact`` of the surface, or inside it.  The (costlier) inside test is run
    only where the point is within ``depth_limit`` of the surface: a point reached from
    outside in one step cannot be deeper than that step's travel."""
    d = surface_distance(px, py, pz, body, bsph)
    if d <= contact:
        return True
    if d <= depth_limit:
        return inside_body(px, py, pz, body)
    return False


@jit
def strike_fraction(y0, f0, y1, f1, dt, body, bsph, contact, path_speed, tmp):
    """First fraction s in [0, 1] of the step at which the Hermite path comes within
    ``contact`` (m) of ``body`` or enters it; -1 if it stays clear.

    Conservative advancement: from a point at distance d the path cannot reach the contact
    shell before it has moved d - contact, and it moves at most ``path_speed`` (m per unit
    s; a bound on |dp/ds|) so the next sample is (d - contact) / path_speed further on
    (at least ``_STRIKE_MIN_ADVANCE``).  Far from the body one distance evaluation clears
    the whole step.  The hit is then located by bisection; the point returned is the one
    just within the shell (outside the body unless ``contact`` is 0).
    ``y0, f0, y1, f1`` (13,): the step's ends and their derivatives; ``tmp`` (>= 13,) scratch.
    """
    d = surface_distance(y0[0], y0[1], y0[2], body, bsph)
    if d <= contact:
        return 0.0
    if not path_speed > 0.0:
        return -1.0
    s_lo = 0.0
    for _ in range(_STRIKE_MAX_SAMPLES):
        ds = (d - contact) / path_speed
        guaranteed = ds >= _STRIKE_MIN_ADVANCE
        if not guaranteed:
            ds = _STRIKE_MIN_ADVANCE
        if s_lo + ds >= 1.0:
            if guaranteed:
                return -1.0
            s = 1.0
        else:
            s = s_lo + ds
        hermite_state(y0, f0, y1, f1, s, dt, tmp)
        d = surface_distance(tmp[0], tmp[1], tmp[2], body, bsph)
        hit = d <= contact
        if not hit and not guaranteed and d <= (s - s_lo) * path_speed + contact:
            # a floored advance may have jumped through the shell: check for inside
            hit = inside_body(tmp[0], tmp[1], tmp[2], body)
        if hit:
            s_hi = s
            for _ in range(_STRIKE_BISECT):
                sm = 0.5 * (s_lo + s_hi)
                hermite_state(y0, f0, y1, f1, sm, dt, tmp)
                if _hit(
                    tmp[0],
                    tmp[1],
                    tmp[2],
                    body,
                    bsph,
                    contact,
                    (s_hi - s_lo) * path_speed + contact,
                ):
                    s_hi = sm
                else:
                    s_lo = sm
            return s_hi
        if s >= 1.0:
            return -1.0
        s_lo = s
    return -1.0


# --------------------------------------------------------------------------- integrator
@jit
def _write_event(ev, t, y):
    ev[0] = t
    for j in range(N_STATE):
        ev[j + 1] = y[j]


@jit
def _write_path(path, k, t, y, alpha, beta):
    path[k, 0] = t
    for j in range(N_STATE):
        path[k, j + 1] = y[j]
    path[k, 14] = alpha
    path[k, 15] = beta


@jit
def _finite_state(y):
    for j in range(N_STATE):
        if not math.isfinite(y[j]):
            return False
    return True


@jit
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
    bsph,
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
):
    """Fly one piece with fixed-step RK4 until an event.

    Parameters
    ----------
    y_init : (13,) float64
        Initial state (the quaternion is normalised here).
    p, ta, tb, tcn, field, scratch, rho, g :
        As for :func:`plate_rhs`.
    body : (Nb, 4, 3) float64
        Closed wing surface for the strike test, m.
    bsph : (Nb, 4) float64
        Its panels' bounding spheres, m.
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

    Returns
    -------
    outcome, steps, n_path : int
        Outcome code, steps taken, path rows written.
    """
    y = work[0]
    k1 = work[1]
    yn = work[2]
    kn = work[3]
    k2 = work[4]
    k3 = work[5]
    k4 = work[6]
    tmp = work[7]
    for j in range(N_STATE):
        y[j] = y_init[j]
    _normalise_quaternion(y)
    record = path.shape[0] > 0
    n_path = 0
    alpha, beta = plate_rhs(y, k1, p, ta, tb, tcn, field, scratch, rho, g)
    if not _finite_state(y):
        _write_event(ev, 0.0, y)
        return OUTCOME_DIVERGED, 0, n_path
    if _in_box(y[0], y[1], y[2], box) and _hit(y[0], y[1], y[2], body, bsph, contact, np.inf):
        _write_event(ev, 0.0, y)
        if record:
            _write_path(path, 0, 0.0, y, alpha, beta)
            n_path = 1
        return OUTCOME_STRUCK, 0, n_path
    outcome = OUTCOME_TIMEOUT
    steps = n_steps
    t_event = n_steps * dt
    s_event = -1.0
    for i in range(n_steps):
        t0 = i * dt
        if record and i % record_every == 0:
            _write_path(path, n_path, t0, y, alpha, beta)
            n_path += 1
        rk4_step(y, k1, dt, yn, k2, k3, k4, tmp, p, ta, tb, tcn, field, scratch, rho, g)
        wn = math.sqrt(yn[10] * yn[10] + yn[11] * yn[11] + yn[12] * yn[12])
        sp = math.sqrt(yn[3] * yn[3] + yn[4] * yn[4] + yn[5] * yn[5])
        if not _finite_state(yn) or wn * dt > math.pi or sp > vmax:
            _write_event(ev, t0, y)
            outcome = OUTCOME_DIVERGED
            steps = i
            break
        alpha, beta = plate_rhs(yn, kn, p, ta, tb, tcn, field, scratch, rho, g)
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
            s_strike = strike_fraction(y, k1, yn, kn, dt, body, bsph, contact, ell + 4.0 * bow, tmp)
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
        _write_event(ev, t_event, y)
    if record and n_path < path.shape[0]:
        for j in range(N_STATE):
            tmp[j] = ev[j + 1]
        a_ev, b_ev = plate_rhs(tmp, kn, p, ta, tb, tcn, field, scratch, rho, g)
        if n_path == 0 or path[n_path - 1, 0] < ev[0]:
            _write_path(path, n_path, ev[0], tmp, a_ev, b_ev)
            n_path += 1
    return outcome, steps, n_path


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
    bsph,
    box,
    dt,
    n_steps,
    plane_x,
    contact,
    vmax,
    record_every,
    paths,
):
    """Fly many pieces in parallel (one ``prange`` iteration per piece).

    Parameters
    ----------
    states : (n, 13) float64
        Initial states.
    params : (n, N_PARAMS) float64
        Per-piece plate parameters.
    ta, tb, tcn, field, rho, g, body, bsph, box, dt, n_steps, plane_x, contact :
        As for :func:`integrate_piece` (shared by all pieces).
    vmax : (n,) float64
        Divergence speed per piece, m/s.
    record_every : int
        Path decimation.
    paths : (n, M, N_PATH) float64
        Output paths (M = 0: none recorded).

    Returns
    -------
    events : (n, N_EVENT) float64
        Time (s) and state at each piece's event.
    outcome : (n,) int8
        Outcome codes.
    steps, n_path : (n,) int64
        Steps taken; path rows written.
    """
    n = states.shape[0]
    events = np.empty((n, N_EVENT))
    outcome = np.zeros(n, dtype=np.int8)
    steps = np.zeros(n, dtype=np.int64)
    n_path = np.zeros(n, dtype=np.int64)
    for i in prange(n):
        work = np.empty((N_WORK, N_PATH))
        scratch = np.empty((field[15].shape[0] + field[26].shape[0], 5))
        o, st, npth = integrate_piece(
            states[i],
            params[i],
            ta,
            tb,
            tcn,
            field,
            scratch,
            rho,
            g,
            body,
            bsph,
            box,
            dt,
            n_steps,
            plane_x,
            contact,
            vmax[i],
            record_every,
            paths[i],
            events[i],
            work,
        )
        outcome[i] = o
        steps[i] = st
        n_path[i] = npth
    return events, outcome, steps, n_path
