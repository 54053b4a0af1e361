"""The ice plate: mass, inertia and aerodynamic model, packed for the kernels.

A piece is a homogeneous rectangular flat plate (docs/physics.md section 3), length L along body
x, width l along body y, thickness e along body z (its normal), mass m, principal inertias
``I_x = m (l² + e²) / 12``, ``I_y = m (L² + e²) / 12``, ``I_z = m (L² + l²) / 12``
(:attr:`icecore.specs.PlateSpec.inertia`).

Aerodynamic laws (the choice is a :class:`~icecore.specs.PlateSpec` field; each law is
implemented in :mod:`icecore.particle.kernels`):

Normal force, ``cn_law`` — F = 0.5 rho |V_r|² L l C_N(|alpha|, beta) sign(w_r) along the
normal (eq. 2.39):

* ``"lindenburg"`` (default): Lindenburg (ECN-RX--01-004, 2001),
  ``C_N = 2 sin a [1/(0.56 + 0.44 sin a) - 0.41 (1 - exp(-17/AR_eff))]`` with
  ``AR_eff = L l / c²`` and c the plate's extent along the in-plane wind
  (:func:`icecore.particle.kernels.aero.wind_chord`).  C_N(90 deg) = 1.18 for a square plate.
  The thesis uses the correlations of Richards et al. (2008), which it does not print.
* ``"sin"``: ``C_N = cn90 |sin alpha|`` (Hoerner), ``cn90`` a parameter (default 1.18).
* ``"table"``: C_N(|alpha|, beta) read from ``cn_table``, CSV text whose header row holds
  beta in degrees (first cell a label, ignored) and whose first column holds |alpha| in
  degrees (:func:`parse_cn_table`); bilinear, clamped at the table's edges; a table with
  no negative beta is read at |beta|.

Centre of pressure, ``cp_law`` — ``"linear"`` (eq. 2.44-2.45): from the quarter chord at
alpha = 0 to the centroid at 90 deg, toward the upwind edge.  ``cp_offset`` (default 0.25)
is the offset at alpha = 0 as a fraction of the wind chord; the whole law scales with it.

``cn_scale`` (default 1) multiplies C_N of every law: a sensitivity / calibration knob for
the unpublished normal-force correlation, 1 being the law as published.

Rotational moment, ``moment_law`` — ``M_d = 0.5 rho |V_r|² (l² L C_mx, L² l C_my, 0)``,
``C_mx = sign(P) F_DM(|P|/P0)``, ``C_my = sign(Q) F_DM(|Q|/Q0)``,
``P0 = 2 (0.516 - 1.25 e/l) |V_r| / l``, ``Q0 = 0.8 |V_r| / L`` (eq. 2.48-2.50):

* ``"linear"`` (default): ``F_DM(x) = k_dm (1 - x)`` — zero at the autorotation rate x = 1,
  driving below it and braking above.  Needs P0 > 0: with air, e/l must be below
  :data:`THICKNESS_RATIO_LIMIT` (:func:`check_plate_for_flow`).
* ``"damping"``: ``F_DM(x) = -k_damp x`` (pure rotary damping, as in NASA's check cases).
  For a thick plate whose ``0.516 - 1.25 e/l`` is below :data:`DAMPING_P0_FACTOR_MIN`,
  that floor is used as the rate scale (P0 is then only a normalisation, and a vanishing
  P0 would make the damping infinitely stiff).
* ``"none"``: no rotational moment.
"""

from __future__ import annotations

import csv
import io
import math

import numpy as np

from icecore.particle.kernels import aero
from icecore.specs import FlowSpec, PlateSpec, SpecError

__all__ = [
    "THICKNESS_RATIO_LIMIT",
    "DAMPING_P0_FACTOR_MIN",
    "parse_cn_table",
    "cn_table_arrays",
    "check_plate_for_flow",
    "plate_params",
    "normal_force_coefficient",
    "centre_of_pressure",
]

# P0 = 2 (0.516 - 1.25 e/l) |V_r| / l vanishes at e/l = 0.4128 and the linear law's
# x = |P| / P0 blows up as it does; we stop a little before (the 0.41).
THICKNESS_RATIO_LIMIT = 0.41
# Rate-scale floor of the ``damping`` law for thick plates (see the module docstring).
DAMPING_P0_FACTOR_MIN = 0.1

_CN_CODES = {"lindenburg": aero.CN_LINDENBURG, "sin": aero.CN_SIN, "table": aero.CN_TABLE}
_MOMENT_CODES = {
    "linear": aero.MOMENT_LINEAR,
    "damping": aero.MOMENT_DAMPING,
    "none": aero.MOMENT_NONE,
}
_CP_CODES = {"linear": aero.CP_LINEAR}
MAX_TABLE_BYTES = 1_000_000


def _table_error(rule: str) -> SpecError:
    return SpecError(f"PlateSpec.cn_table: {rule}")


def parse_cn_table(text: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a C_N table from CSV text.

    Layout: a header row ``label, beta_1, ..., beta_nb`` (beta in degrees, strictly
    increasing, within [-90, 90]), then rows ``alpha_i, cn_i1, ..., cn_inb`` (|alpha| in
    degrees, strictly increasing, within [0, 90]; C_N finite and >= 0, so the force always
    pushes the plate with the wind).  Blank lines and lines starting with ``#`` are skipped.

    Returns
    -------
    alpha_deg : (na,) float64
    beta_deg : (nb,) float64
    cn : (na, nb) float64

    Raises
    ------
    SpecError
        Naming ``PlateSpec.cn_table`` and what is wrong.
    """
    if not isinstance(text, str) or not text.strip():
        raise _table_error("empty table")
    if len(text) > MAX_TABLE_BYTES:
        raise _table_error(f"{len(text)} bytes: the limit is {MAX_TABLE_BYTES}")
    rows = [
        r
        for r in csv.reader(io.StringIO(text))
        if r and any(c.strip() for c in r) and not r[0].strip().startswith("#")
    ]
    if len(rows) < 2:
        raise _table_error(
            "need a header row of beta (deg) and at least one row of alpha (deg), C_N values"
        )
    widths = {len(r) for r in rows[1:]}
    if widths != {len(rows[0])}:
        raise _table_error(
            f"every row needs alpha and {len(rows[0]) - 1} C_N values (the header has {len(rows[0]) - 1} beta values)"
        )
    try:
        beta = np.array([float(c) for c in rows[0][1:]], dtype=np.float64)
        body = np.array([[float(c) for c in r] for r in rows[1:]], dtype=np.float64)
    except ValueError as exc:
        raise _table_error(f"not a numeric table ({exc})") from None
    if beta.size == 0:
        raise _table_error("the header row has no beta values")
    if body.ndim != 2 or body.shape[1] != beta.size + 1:
        raise _table_error(f"every row needs alpha and {beta.size} C_N values")
    alpha, cn = body[:, 0], np.ascontiguousarray(body[:, 1:])
    for name, grid, lo, hi in (("alpha", alpha, 0.0, 90.0), ("beta", beta, -90.0, 90.0)):
        if not np.all(np.isfinite(grid)) or grid.min() < lo or grid.max() > hi:
            raise _table_error(
                f"{name} values must lie in [{lo:g}, {hi:g}] deg; got {grid.min():g} .. {grid.max():g}"
            )
        if grid.size > 1 and not np.all(np.diff(grid) > 0):
            raise _table_error(f"{name} values must be strictly increasing")
    if not np.all(np.isfinite(cn)) or cn.min() < 0.0:
        raise _table_error("C_N values must be finite and >= 0")
    return np.ascontiguousarray(alpha), np.ascontiguousarray(beta), cn


def cn_table_arrays(plate: PlateSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The kernel's table arguments ``(ta (na,) rad, tb (nb,) rad, tcn (na, nb))``; a 1 x 1
    dummy for the laws that use no table."""
    if plate.cn_law != "table":
        return np.zeros(1), np.zeros(1), np.zeros((1, 1))
    a, b, cn = parse_cn_table(plate.cn_table or "")
    return np.radians(a), np.radians(b), cn


def check_plate_for_flow(plate: PlateSpec, flow: FlowSpec, thickness=None, width=None) -> None:
    """Refuse a plate whose spin law is undefined in this flow.

    With ``moment_law = "linear"`` and air (``flow.density > 0``) the autorotation rate
    ``P0 = 2 (0.516 - 1.25 e/l) |V_r| / l`` must be positive: e/l >= 0.41 raises.  A thick
    plate is fine in vacuum or with the ``damping`` law.  ``thickness``, ``width``: optional
    per-piece arrays (m) checked instead of the spec's values.

    Raises
    ------
    SpecError
        Naming ``PlateSpec.thickness``, the ratio and the limit.
    """
    if plate.moment_law != "linear" or flow.density <= 0.0:
        return
    e = np.asarray(plate.thickness if thickness is None else thickness, dtype=float)
    l = np.asarray(plate.width if width is None else width, dtype=float)
    ratio = e / l
    if np.any(ratio >= THICKNESS_RATIO_LIMIT):
        worst = float(np.max(ratio))
        raise SpecError(
            f"PlateSpec.thickness = {float(np.max(e)):g}: thickness / width = {worst:.4g} must be < {THICKNESS_RATIO_LIMIT} "
            f"with moment_law = 'linear' in air (FlowSpec.density = {flow.density:g} > 0): the autorotation rate "
            f"P0 = 2 (0.516 - 1.25 e/l) |V_r| / l must be > 0; use a thinner plate or moment_law = 'damping'"
        )


def plate_params(
    plate: PlateSpec, flow: FlowSpec, n: int = 1, sizes=None, masses=None
) -> np.ndarray:
    """Per-piece kernel parameter vectors (n, N_PARAMS).

    Parameters
    ----------
    plate : PlateSpec
        The laws and, unless overridden, the size and mass.
    flow : FlowSpec
        Checked with :func:`check_plate_for_flow`.
    n : int
        Number of pieces.
    sizes : (n, 3) array, optional
        Per-piece (length, width, thickness), m.  Without ``masses`` each piece keeps the
        spec's density (``mass_kg / volume``), so its mass scales with its volume.
    masses : (n,) array, optional
        Per-piece mass, kg.

    Raises
    ------
    SpecError
        For sizes or masses that are not positive and finite, width > length or
        thickness > width, or a thickness ratio the spin law cannot take.
    """
    n = int(n)
    if sizes is None:
        L = np.full(n, plate.length)
        l = np.full(n, plate.width)
        e = np.full(n, plate.thickness)
    else:
        s = np.asarray(sizes, dtype=np.float64)
        if s.shape != (n, 3):
            raise SpecError(
                f"plate sizes must have shape ({n}, 3) (length, width, thickness); got {s.shape}"
            )
        L, l, e = s[:, 0].copy(), s[:, 1].copy(), s[:, 2].copy()
        if not np.all(np.isfinite(s)) or np.any(s <= 0.0):
            raise SpecError("plate sizes must be finite and > 0 m")
        if np.any(l > L):
            raise SpecError("plate sizes: width must be <= length for every piece")
        if np.any(e > l):
            raise SpecError("plate sizes: thickness must be <= width for every piece")
    if masses is None:
        m = np.full(n, plate.mass_kg) if sizes is None else plate.mass_kg / plate.volume * L * l * e
    else:
        m = np.asarray(masses, dtype=np.float64).reshape(-1)
        if m.shape != (n,):
            raise SpecError(f"plate masses must have shape ({n},); got {m.shape}")
        if not np.all(np.isfinite(m)) or np.any(m <= 0.0):
            raise SpecError("plate masses must be finite and > 0 kg")
    check_plate_for_flow(plate, flow, thickness=e, width=l)
    p = np.empty((n, aero.N_PARAMS))
    p[:, aero.P_LENGTH] = L
    p[:, aero.P_WIDTH] = l
    p[:, aero.P_THICKNESS] = e
    p[:, aero.P_MASS] = m
    p[:, aero.P_IX] = m * (l * l + e * e) / 12.0
    p[:, aero.P_IY] = m * (L * L + e * e) / 12.0
    p[:, aero.P_IZ] = m * (L * L + l * l) / 12.0
    p[:, aero.P_CN_LAW] = _CN_CODES[plate.cn_law]
    p[:, aero.P_CN90] = plate.cn90
    p[:, aero.P_MOMENT_LAW] = _MOMENT_CODES[plate.moment_law]
    p[:, aero.P_K] = plate.k_dm if plate.moment_law == "linear" else plate.k_damp
    factor = 0.516 - 1.25 * e / l
    if plate.moment_law != "linear" or flow.density <= 0.0:
        # only a rate scale here (or unused in vacuum): keep it positive and bounded
        factor = np.maximum(factor, DAMPING_P0_FACTOR_MIN)
    p[:, aero.P_P0_FACTOR] = factor
    p[:, aero.P_CP_LAW] = _CP_CODES[plate.cp_law]
    p[:, aero.P_CN_SCALE] = plate.cn_scale
    p[:, aero.P_CP_OFFSET] = plate.cp_offset
    p[:, aero.P_SHAPE :] = 0.0
    p[:, aero.P_SHAPE] = aero.SHAPE_PLATE
    return np.ascontiguousarray(p)


def _wind(alpha_deg: float, beta_deg: float) -> tuple[float, float, float]:
    a, b = math.radians(alpha_deg), math.radians(beta_deg)
    return math.cos(a) * math.cos(b), math.cos(a) * math.sin(b), math.sin(a)


def normal_force_coefficient(plate: PlateSpec, alpha_deg, beta_deg=0.0) -> np.ndarray:
    """C_N of ``plate`` at local angles (deg), through the kernel's own law (for checks and
    plots).  The wind is taken as ``(cos a cos b, cos a sin b, sin a)`` in body axes."""
    a, b = np.broadcast_arrays(
        np.asarray(alpha_deg, dtype=float), np.asarray(beta_deg, dtype=float)
    )
    p = plate_params(plate, FlowSpec(density=0.0))[0]
    ta, tb, tcn = cn_table_arrays(plate)
    out = np.empty(a.shape)
    for idx in np.ndindex(a.shape):
        u, v, w = _wind(float(a[idx]), float(b[idx]))
        out[idx] = aero.normal_force_coefficient(u, v, w, p, ta, tb, tcn)
    return out


def centre_of_pressure(plate: PlateSpec, alpha_deg, beta_deg=0.0) -> np.ndarray:
    """Centre-of-pressure offset (..., 2) m, body (x, y), at local angles (deg), for a wind
    ``(cos a cos b, cos a sin b, sin a)`` in body axes (coming from -x for |beta| < 90)."""
    a, b = np.broadcast_arrays(
        np.asarray(alpha_deg, dtype=float), np.asarray(beta_deg, dtype=float)
    )
    out = np.empty(a.shape + (2,))
    for idx in np.ndindex(a.shape):
        u, v, w = _wind(float(a[idx]), float(b[idx]))
        out[idx] = aero.centre_of_pressure(u, v, w, plate.length, plate.width)
    return out * (plate.cp_offset / 0.25)
