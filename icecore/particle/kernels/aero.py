"""Jitted flat-plate model: state and parameter layouts, attitude, aerodynamic loads.

The model is docs/physics.md sections 3-4 (thesis 2.2 and 2.5).  Everything in
:mod:`icecore.particle.kernels` works on plain float64 arrays and scalars and imports only
the flow kernels below it (:mod:`icecore.flow.kernels`); the Python layer
(:mod:`icecore.particle.plate`, :mod:`icecore.particle.trajectory`) packs specs into these
arrays.  The right-hand side, RK4 step and batch driver are in
:mod:`icecore.particle.kernels.integrator`, the event tests in
:mod:`icecore.particle.kernels.events`.

Conventions
-----------
State ``y`` (13,) : position (m, inertial), velocity (m/s, inertial), unit quaternion
``(w, x, y, z)`` (scalar first, Hamilton product, rotates body vectors into the inertial
frame), body rates ``(P, Q, R)`` (rad/s).  Body axes: x along the plate length L, y along
its width l, z along its normal (thickness e).

Plate parameters ``p`` (N_PARAMS,) : one float64 vector per piece, laid out by the
``P_*`` indices below (sizes m, mass kg, inertias kg m², law codes stored as floats).

Aerodynamic tables ``ta`` (na,) rad, ``tb`` (nb,) rad, ``tcn`` (na, nb) : the tabulated
C_N(|alpha|, beta) of the ``table`` law (any small dummy arrays for the other laws); for a
chunk, the sphere's C_D against log10(Re): ``ta`` (na,) log10 Re, ``tb`` (1,) zero,
``tcn`` (na, 1) C_D.

Shapes other than the plate (``p[P_SHAPE]``) are flown by :func:`piece_loads`, which
returns the full body-axis force; the plate keeps :func:`aero_loads` and its normal force.
"""

from __future__ import annotations

import math

import numpy as np

from icecore._jit import jit

# --------------------------------------------------------------------------- layouts
N_STATE = 13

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
# Slots of the other shapes, after the plate's so that its layout stays as it was (a plate
# carries SHAPE_PLATE and zeros there).  Chunk: P_LENGTH = P_WIDTH = P_THICKNESS = d.  Rod:
# P_LENGTH = L (the axis, body x), P_WIDTH = P_THICKNESS = d.  Disc: P_LENGTH = P_WIDTH = d,
# P_THICKNESS = e; it uses P_CN_LAW, P_CN90, P_CN_SCALE, P_CP_OFFSET, P_MOMENT_LAW, P_K.
P_SHAPE = 15  # SHAPE_* code
P_CD_CROSS = 16  # rod: cross-flow C_D of the strips, finite-length factor included
P_CD_AXIAL = 17  # rod: axial C_D on the end area
P_VISCOSITY = 18  # chunk: air dynamic viscosity, Pa s
P_MUNK = 19  # rod: k2 - k1 of the Munk moment (0: none)
N_PARAMS = 20

SHAPE_PLATE = 0
SHAPE_CHUNK = 1
SHAPE_ROD = 2
SHAPE_DISC = 3

CN_LINDENBURG = 0
CN_SIN = 1
CN_TABLE = 2
MOMENT_LINEAR = 0
MOMENT_DAMPING = 1
MOMENT_NONE = 2
CP_LINEAR = 0

# Q0 = Q0_FACTOR |V_r| / L (eq. 2.50)
Q0_FACTOR = 0.8

# Below this relative wind (m/s) the plate feels no aerodynamic load: alpha, beta and
# P0, Q0 are undefined there, and every load vanishes continuously as |V_r| -> 0 anyway.
VR_EPS = 1e-12

HALF_PI = 0.5 * math.pi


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


@jit(refcount=False)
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


@jit(refcount=False)
def _normalise_quaternion(y):
    n = math.sqrt(y[6] * y[6] + y[7] * y[7] + y[8] * y[8] + y[9] * y[9])
    if n > 0.0:
        y[6] /= n
        y[7] /= n
        y[8] /= n
        y[9] /= n


# --------------------------------------------------------------------------- aerodynamics
@jit(refcount=False)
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


@jit(refcount=False)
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


@jit(refcount=False)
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


@jit(refcount=False)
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


@jit(refcount=False)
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


@jit(refcount=False)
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


@jit(refcount=False)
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


@jit(refcount=False)
def _sign(x):
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@jit(refcount=False)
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


# --------------------------------------------------------------------------- other shapes
# Gauss-Legendre nodes and weights on [-1/2, 1/2] (8 points) for the rod's strips.
_GL_X = tuple(float(x) for x in 0.5 * np.polynomial.legendre.leggauss(8)[0])
_GL_W = tuple(float(w) for w in 0.5 * np.polynomial.legendre.leggauss(8)[1])
#: Below this Reynolds number a sphere's drag is Stokes's, C_D = 24 / Re (the tabulated
#: correlations all tend to it there).
RE_STOKES = 1e-2


@jit(refcount=False)
def sphere_cd(re, ta, tcn):
    """A sphere's drag coefficient at Reynolds number ``re``: linear in log10(Re) between
    the tabulated points ``ta`` (na,) log10 Re, ``tcn`` (na, 1) C_D, clamped at the
    table's top; Stokes's 24 / Re below :data:`RE_STOKES`."""
    if re < RE_STOKES:
        return 24.0 / re
    i, w = _locate(math.log10(re), ta)
    return (1.0 - w) * tcn[i, 0] + w * tcn[i + 1, 0]


@jit(refcount=False)
def chunk_loads(ub, vb, wb, p, ta, tcn, rho):
    """Drag (fx, fy, fz) N, body axes, of a sphere of diameter ``p[P_LENGTH]`` in the
    relative wind (ub, vb, wb) m/s: ``0.5 rho |V_r| V_r (pi d² / 4) C_D(Re)`` along the
    wind, ``Re = rho |V_r| d / mu`` (:func:`sphere_cd`).  Written as ``(3 pi mu d / 24)
    Re C_D V_r`` it stays finite, and Stokes's ``3 pi mu d V_r``, as ``|V_r| -> 0``."""
    vv = math.sqrt(ub * ub + vb * vb + wb * wb)
    d = p[P_LENGTH]
    mu = p[P_VISCOSITY]
    re = rho * vv * d / mu
    if not re > 0.0:
        return 0.0, 0.0, 0.0
    k = 0.125 * math.pi * mu * d * re * sphere_cd(re, ta, tcn)
    return k * ub, k * vb, k * wb


@jit(refcount=False)
def rod_loads(ub, vb, wb, P, Q, R, p, rho):
    """Force (fx, fy, fz) N and moment (mx, my, mz) N m, body axes, on a rod (a cylinder
    along body x, length ``p[P_LENGTH]``, diameter ``p[P_WIDTH]``) by the cross-flow
    principle applied strip by strip: a strip at ``s`` along the axis feels the wind normal
    to the axis there, ``(vb - R s, wb + Q s)``, and the drag ``0.5 rho |v_n| v_n d
    p[P_CD_CROSS] ds`` along it (8-point Gauss-Legendre over the length); along the axis,
    ``0.5 rho |u| u (pi d² / 4) p[P_CD_AXIAL]``.  No moment about the axis.  With
    ``p[P_MUNK] = k2 - k1`` > 0, Munk's potential-flow moment ``(k2 - k1) rho Vol u (0, w,
    -v)`` (``0.5 rho |V_r|² Vol (k2 - k1) sin 2 alpha``, turning the axis broadside)."""
    L = p[P_LENGTH]
    d = p[P_WIDTH]
    k = 0.5 * rho * d * p[P_CD_CROSS] * L
    fy = 0.0
    fz = 0.0
    my = 0.0
    mz = 0.0
    for j in range(8):
        s = _GL_X[j] * L
        vy = vb - R * s
        vz = wb + Q * s
        q = k * _GL_W[j] * math.sqrt(vy * vy + vz * vz)
        fy += q * vy
        fz += q * vz
        my -= s * q * vz
        mz += s * q * vy
    fx = 0.5 * rho * abs(ub) * ub * 0.25 * math.pi * d * d * p[P_CD_AXIAL]
    km = p[P_MUNK]
    if km != 0.0:
        # Munk's moment, (k2 - k1) rho Vol u (0, w, -v): it turns the axis broadside
        km *= rho * 0.25 * math.pi * d * d * L
        my += km * ub * wb
        mz -= km * ub * vb
    return fx, fy, fz, 0.0, my, mz


@jit(refcount=False)
def disc_loads(ub, vb, wb, P, Q, p, rho):
    """Normal force fz (N, body z) and moment (mx, my) N m on a thin disc of diameter
    ``d = p[P_LENGTH]``: ``0.5 rho |V_r|² (pi d² / 4) C_N sign(w_r)`` with C_N the
    ``lindenburg`` law at the aspect ratio 4/pi or ``cn90 |sin alpha|`` (times
    ``p[P_CN_SCALE]``); centre of pressure ``p[P_CP_OFFSET] d (1 - |alpha| / 90 deg)``
    upwind of the centre in the disc's plane; with ``MOMENT_DAMPING``, ``-k 0.5 rho |V_r|
    d⁴ omega / 0.8`` about each in-plane axis (the plate's damping law, rate scale
    ``0.8 |V_r| / d``)."""
    v2 = ub * ub + vb * vb + wb * wb
    vv = math.sqrt(v2)
    if not vv > VR_EPS:
        return 0.0, 0.0, 0.0
    d = p[P_LENGTH]
    sa = min(1.0, abs(wb) / vv)
    if int(p[P_CN_LAW]) == CN_SIN:
        cn = p[P_CN90] * sa
    else:
        cn = lindenburg_cn(sa, 4.0 / math.pi)
    fz = 0.5 * rho * v2 * 0.25 * math.pi * d * d * p[P_CN_SCALE] * cn * _sign(wb)
    mx = 0.0
    my = 0.0
    s = math.sqrt(ub * ub + vb * vb)
    if s > 0.0:
        off = p[P_CP_OFFSET] * d * (1.0 - math.asin(sa) / HALF_PI)
        xcp = -off * ub / s
        ycp = -off * vb / s
        mx = ycp * fz
        my = -xcp * fz
    if int(p[P_MOMENT_LAW]) == MOMENT_DAMPING:
        c = 0.5 * rho * p[P_K] * vv * d * d * d * d / Q0_FACTOR
        mx -= c * P
        my -= c * Q
    return fz, mx, my


@jit(refcount=False)
def piece_loads(ub, vb, wb, P, Q, R, p, ta, tb, tcn, rho):
    """Aerodynamic force and moment on any piece, body axes (see :func:`aero_loads` for
    the arguments; ``ta, tcn`` hold a chunk's C_D table).

    Returns
    -------
    fx, fy, fz, mx, my, mz, alpha, beta : float
        Force (N), moment (N m) and the local angles (rad) of the relative wind.
    """
    shape = int(p[P_SHAPE])
    if shape == SHAPE_PLATE:
        fz, mx, my, mz, alpha, beta = aero_loads(ub, vb, wb, P, Q, R, p, ta, tb, tcn, rho)
        return 0.0, 0.0, fz, mx, my, mz, alpha, beta
    alpha, beta = relative_angles(ub, vb, wb)
    if shape == SHAPE_CHUNK:
        fx, fy, fz = chunk_loads(ub, vb, wb, p, ta, tcn, rho)
        return fx, fy, fz, 0.0, 0.0, 0.0, alpha, beta
    if shape == SHAPE_ROD:
        fx, fy, fz, mx, my, mz = rod_loads(ub, vb, wb, P, Q, R, p, rho)
        return fx, fy, fz, mx, my, mz, alpha, beta
    fz, mx, my = disc_loads(ub, vb, wb, P, Q, p, rho)
    return 0.0, 0.0, fz, mx, my, 0.0, alpha, beta
