"""Jitted kernels of the tabulated ("fast") field velocity and of the sums that fill it.

Catmull-Rom tricubic interpolation on nested uniform grids (:func:`grid_lookup`), the
total velocity from the whole-body grid, which holds the body's and the wake's parts
together (:func:`fast_point_velocity`, :func:`fast_field_velocity`), the body's part next
to it from the cluster tier and exact edge sums (:func:`near_velocity`), the release grids on
sheared lattices along the leading edge (:func:`frame_lookup`), the cluster-tree
multipole sum used to tabulate it (:func:`tree_field_velocity`, LANES points at a time,
vectorised; :func:`tree_point_velocities` point by point, for the flight), and the grid
values themselves (:func:`grid_cell_values`).  The Python side is
:mod:`icecore.flow.fastfield`; the exact sums are in :mod:`icecore.flow.kernels.velocity`.
"""

from __future__ import annotations

import math

import numpy as np

from icecore._jit import jit, prange
from icecore.flow.kernels.influence import FOUR_PI
from icecore.flow.kernels.velocity import (
    SERIES_BELOW,
    atan_series,
    edge_point_velocity,
    edge_sum,
    edge_terms,
    log_ratio_series,
    offset_solid_angle,
    quad_half_angles,
    source_sum,
    vertex_offset,
    work_chunk,
)

# --------------------------------------------------------------------------------------
# Tabulated perturbation velocity (the "fast" field): Catmull-Rom tricubic interpolation
# on nested uniform grids, the exact sum in cells flagged as too close to the body.
# --------------------------------------------------------------------------------------

# a whole-body cell's flag: 0 clean, 1 the body's part fails there (the near tiers), and
# this one: the body's part is clean but the wake's, next to a trailing line, is not
WAKE_EXACT = 2
#: A whole-body cell not tabulated yet (lazy tables, :class:`icecore.flow.fastfield.FastField`):
#: a point there is served as if it were flagged, and the cell is asked for
#: (:data:`PENDING_ROW`), so that its caller can fill it and evaluate again.
PENDING = 255

#: Rows of a field evaluation's body work array beyond one per body vertex: the one-set
#: tree sum's accumulators (:func:`rest_velocity`) and the pending cell's row, so that an
#: evaluation allocates nothing and the flight's kernels compile without reference counts.
TREE_ROWS = 4
#: The row (after the body's vertices) whose first entry an evaluation that read a
#: :data:`PENDING` cell sets to that cell's index + 1 (0: none read).
PENDING_ROW = 3


@jit(refcount=False)
def _cr_weights(t):
    t2 = t * t
    t3 = t2 * t
    return (
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    )


@jit(refcount=False)
def grid_locate(px, py, pz, origin, h, shape):
    """The finest level holding P with its whole 4-node stencil, and P's grid coordinates
    there: (level, fx, fy, fz, i, j, k), level -1 where none does (see
    :func:`grid_lookup` for the layout)."""
    for lev in range(origin.shape[0]):
        hh = h[lev]
        fx = (px - origin[lev, 0]) / hh
        fy = (py - origin[lev, 1]) / hh
        fz = (pz - origin[lev, 2]) / hh
        # the 4-node stencil needs i-1 .. i+2 inside the level
        if (
            fx >= 1.0
            and fy >= 1.0
            and fz >= 1.0
            and fx < shape[lev, 0] - 2.0
            and fy < shape[lev, 1] - 2.0
            and fz < shape[lev, 2] - 2.0
        ):
            return lev, fx, fy, fz, int(fx), int(fy), int(fz)
    return -1, 0.0, 0.0, 0.0, 0, 0, 0


@jit(refcount=False)
def grid_lookup(px, py, pz, origin, h, shape, node_off, cell_off, values, flags):
    """Interpolated perturbation velocity at P from the finest grid level that holds it.

    Parameters
    ----------
    origin : (L, 3) float64; h : (L,) float64; shape : (L, 3) int64
        Level l's node (i, j, k) sits at ``origin[l] + h[l] * (i, j, k)``, finest level first.
    node_off, cell_off : (L,) int64
        Offsets of each level's nodes in ``values`` and cells in ``flags``.
    values : (total nodes, 3) float64
        Perturbation velocity at the nodes (m/s), C order (i, j, k).
    flags : (total cells,) uint8
        Nonzero where the interpolation does not meet the tolerance (use the exact sum).

    Returns
    -------
    (found, u, v, w) : (bool, float, float, float)
        ``found`` is False when no level holds P with a clean cell: evaluate exactly.
    """
    lev, fx, fy, fz, i, j, k = grid_locate(px, py, pz, origin, h, shape)
    if lev < 0:
        return False, 0.0, 0.0, 0.0
    ny = shape[lev, 1]
    nz = shape[lev, 2]
    if flags[cell_off[lev] + (i * (ny - 1) + j) * (nz - 1) + k] != 0:
        return False, 0.0, 0.0, 0.0
    u, v, w = interpolate(fx, fy, fz, i, j, k, ny, nz, node_off[lev], values)
    return True, u, v, w


@jit(refcount=False)
def whole_body_cell(px, py, pz, field):
    """The whole-body grid's cell holding P (field tuple 0-6): (flag, fx, fy, fz, i, j, k,
    ny, nz, base, cell), flag 1 and cell -1 where no level holds P (see
    :func:`fast_point_velocity`)."""
    lev, fx, fy, fz, i, j, k = grid_locate(px, py, pz, field[0], field[1], field[2])
    if lev < 0:
        return 1, fx, fy, fz, i, j, k, 0, 0, 0, -1
    ny = field[2][lev, 1]
    nz = field[2][lev, 2]
    cell = field[4][lev] + (i * (ny - 1) + j) * (nz - 1) + k
    return field[6][cell], fx, fy, fz, i, j, k, ny, nz, field[3][lev], cell


@jit(refcount=False)
def interpolate(fx, fy, fz, i, j, k, ny, nz, base, values):
    """Catmull-Rom tricubic interpolation at grid coordinates (fx, fy, fz) in cell
    (i, j, k) of a level of ``ny`` x ``nz`` columns whose nodes start at row ``base`` of
    ``values`` (m/s)."""
    wx0, wx1, wx2, wx3 = _cr_weights(fx - i)
    wy0, wy1, wy2, wy3 = _cr_weights(fy - j)
    wz0, wz1, wz2, wz3 = _cr_weights(fz - k)
    u = 0.0
    v = 0.0
    w = 0.0
    for a in range(4):
        wa = wx0 if a == 0 else (wx1 if a == 1 else (wx2 if a == 2 else wx3))
        for b in range(4):
            wb = wy0 if b == 0 else (wy1 if b == 1 else (wy2 if b == 2 else wy3))
            wab = wa * wb
            row = base + ((i - 1 + a) * ny + (j - 1 + b)) * nz + (k - 1)
            for c in range(4):
                wc = wz0 if c == 0 else (wz1 if c == 1 else (wz2 if c == 2 else wz3))
                wt = wab * wc
                u += wt * values[row + c, 0]
                v += wt * values[row + c, 1]
                w += wt * values[row + c, 2]
    return u, v, w


@jit(refcount=False)
def frame_lookup(px, py, pz, frames, shape, node_off, cell_off, values, flags):
    """Interpolated perturbation velocity at P from grid levels on sheared lattices (the
    release grids next to a leading edge, :func:`icecore.flow.fastfield.release_levels`):
    level l's node (i, j, k) sits where ``frames[l, 1:] @ (P - frames[l, 0]) = (i, j, k)``.
    The first level whose clean cell holds P with its whole stencil answers:
    (found, u, v, w), found False where none does."""
    for lev in range(frames.shape[0]):
        dx = px - frames[lev, 0, 0]
        dy = py - frames[lev, 0, 1]
        dz = pz - frames[lev, 0, 2]
        fx = frames[lev, 1, 0] * dx + frames[lev, 1, 1] * dy + frames[lev, 1, 2] * dz
        fy = frames[lev, 2, 0] * dx + frames[lev, 2, 1] * dy + frames[lev, 2, 2] * dz
        fz = frames[lev, 3, 0] * dx + frames[lev, 3, 1] * dy + frames[lev, 3, 2] * dz
        ny = shape[lev, 1]
        nz = shape[lev, 2]
        if not (
            fx >= 1.0
            and fy >= 1.0
            and fz >= 1.0
            and fx < shape[lev, 0] - 2.0
            and fy < ny - 2.0
            and fz < nz - 2.0
        ):
            continue
        i = int(fx)
        j = int(fy)
        k = int(fz)
        if flags[cell_off[lev] + (i * (ny - 1) + j) * (nz - 1) + k] != 0:
            continue
        u, v, w = interpolate(fx, fy, fz, i, j, k, ny, nz, node_off[lev], values)
        return True, u, v, w
    return False, 0.0, 0.0, 0.0


@jit(refcount=False)
def complement_set(px, py, pz, field):
    """The complement set (see :class:`icecore.flow.fastfield.Complements`) of the cluster
    tier's cell holding P, with its grid coordinates: (set, fx, fy, fz, i, j, k); set -1
    where none serves (no tables, outside the level, or a cell without one)."""
    cset = field[51]
    if cset.shape[0] == 0:
        return -1, 0.0, 0.0, 0.0, 0, 0, 0
    lev, fx, fy, fz, i, j, k = grid_locate(px, py, pz, field[7][:1], field[8][:1], field[9][:1])
    if lev < 0:
        return -1, 0.0, 0.0, 0.0, 0, 0, 0
    ny = field[9][0, 1]
    nz = field[9][0, 2]
    return cset[(i * (ny - 1) + j) * (nz - 1) + k], fx, fy, fz, i, j, k


@jit(refcount=False)
def group_exact(px, py, pz, field, scratch, c):
    """The part (m/s) at P of cluster-tier group c, summed without its grid: the tree sum
    for the rest-of-the-body group ``field[39][0]``, else its exact edge and source sums
    over its own vertices."""
    if c == field[39][0]:
        return rest_velocity(px, py, pz, field, scratch)
    e_off = field[24]
    s_off = field[25]
    v_list = field[37]
    v_off = field[38]
    # only this group's vertices: on an aircraft the whole body's are thousands, and
    # a group summed exactly here is one nearby cluster of tens of panels
    for q in range(v_off[c], v_off[c + 1]):
        vertex_offset(px, py, pz, field[15], field[16], scratch, v_list[q])
    ue, ve, we = edge_sum(
        scratch, field[17], field[18], field[19], field[20], field[21], e_off[c], e_off[c + 1]
    )
    us, vs, ws = source_sum(scratch, field[22], field[23], s_off[c], s_off[c + 1])
    return (ue + us) / FOUR_PI, (ve + vs) / FOUR_PI, (we + ws) / FOUR_PI


@jit(refcount=False)
def near_velocity(px, py, pz, field, scratch):
    """The body panels' perturbation velocity (m/s) at P where the whole-body grid does not
    serve (:func:`fast_point_velocity`): where the cluster tier's cell has a complement
    set, its grid plus the exact sums of its flagged groups; else each panel cluster from
    its own grid or, next to its own panels, by its exact sum."""
    # one complement grid and the flagged groups' own sums, where the cell has a set
    sid, fx, fy, fz, i, j, k = complement_set(px, py, pz, field)
    if sid >= 0:
        ny = field[9][0, 1]
        nz = field[9][0, 2]
        nn = field[9][0, 0] * ny * nz
        u, v, w = interpolate(fx, fy, fz, i, j, k, ny, nz, sid * nn, field[52])
        for q in range(field[53][sid], field[53][sid + 1]):
            uc, vc, wc = group_exact(px, py, pz, field, scratch, field[54][q])
            u += uc
            v += vc
            w += wc
        return u, v, w
    clevels = field[14][0]
    e_off = field[24]
    u = 0.0
    v = 0.0
    w = 0.0
    for c in range(e_off.shape[0] - 1):
        ok = False
        if clevels > 0:
            l0 = c * clevels
            l1 = l0 + clevels
            ok, uc, vc, wc = grid_lookup(
                px,
                py,
                pz,
                field[7][l0:l1],
                field[8][l0:l1],
                field[9][l0:l1],
                field[10][l0:l1],
                field[11][l0:l1],
                field[12],
                field[13],
            )
        if not ok:
            uc, vc, wc = group_exact(px, py, pz, field, scratch, c)
        u += uc
        v += vc
        w += wc
    return u, v, w


@jit(refcount=False)
def rest_velocity(px, py, pz, field, scratch):
    """The tree sum (:func:`tree_point_velocities`, one strength set) at P of the group
    ``field[39] = (group, c0, c1)``: its tree clusters c0 .. c1-1 on the clusters' tables
    (15-23), with the tree's offsets, vertices, centres, radii, expansions, acceptance,
    and one-set strengths (40-50).  ``scratch`` (Vb + TREE_ROWS, 5): the vertices' rows,
    then the sum's accumulators."""
    rest = field[39]
    nv = field[15].shape[0]
    out = scratch[nv : nv + 1, :3]
    acc_e = scratch[nv + 1 : nv + 2, :3]
    acc_s = scratch[nv + 2 : nv + 3, :3]
    tree_point_velocities(
        px,
        py,
        pz,
        field[15],
        field[16],
        field[17],
        field[18],
        field[19],
        field[48],
        field[49],
        field[22],
        field[50],
        field[40],
        field[41],
        field[42],
        field[43],
        field[44],
        field[45],
        field[46],
        field[47][0],
        rest[1],
        rest[2],
        scratch,
        acc_e,
        acc_s,
        out,
    )
    return out[0, 0], out[0, 1], out[0, 2]


@jit(inline="always")
def fast_point_velocity(px, py, pz, field, body_scratch, wake_scratch):
    """Total velocity at P (m/s) from a fast-field tuple; ``body_scratch`` (Vb +
    :data:`TREE_ROWS`, 5), ``wake_scratch`` (Vw, 5).

    ``field`` is ``FastField.flat_args()`` (see :mod:`icecore.flow.fastfield`): the
    whole-body grid levels (0-6), the per-cluster grid levels (7-13) with the number of
    levels per cluster (14), the clusters' exact tables on shared vertices with their edge
    and source-panel offsets (15-25), the wake tables (26-35), the free stream (36),
    each cluster's vertices, ``v_list[v_off[c]:v_off[c+1]]`` (37-38), the tree of the
    group ``field[39][0]`` (39-50, :func:`rest_velocity`), the complement tables
    (51-54: cell sets, grids, member offsets, members; :func:`complement_set`), the
    wake's own values on the whole-body grid's nodes (55), and the release grids next to
    the leading edge the pieces leave (56-61: frames, shapes, node and cell offsets,
    values, flags; :func:`frame_lookup`).

    A point a release grid holds in a clean cell takes its value, the body's and the
    wake's parts together (next to the leading edge no other grid serves, and the exact
    sum costs some 40 times more).

    The whole-body grid tabulates the body's and the wake's parts together.  A cell
    flagged 0 answers alone; one flagged :data:`WAKE_EXACT` (clean for the body, not for
    the wake next to its trailing lines) swaps the wake's table for its exact sum; a cell
    flagged 1, or a point off the grid, takes the body from :func:`near_velocity` and the
    wake's exact sum.
    """
    q = field[36]
    if field[56].shape[0] > 0:
        ok, u, v, w = frame_lookup(
            px, py, pz, field[56], field[57], field[58], field[59], field[60], field[61]
        )
        if ok:
            return q[0] + u, q[1] + v, q[2] + w
    flag, fx, fy, fz, i, j, k, ny, nz, base, cell = whole_body_cell(px, py, pz, field)
    if flag == 0:
        u, v, w = interpolate(fx, fy, fz, i, j, k, ny, nz, base, field[5])
        return q[0] + u, q[1] + v, q[2] + w
    if flag == PENDING:
        # served as a flagged cell (within the contract), and asked for
        body_scratch[field[15].shape[0] + PENDING_ROW, 0] = cell + 1.0
        flag = 1
    if flag == WAKE_EXACT:
        u, v, w = interpolate(fx, fy, fz, i, j, k, ny, nz, base, field[5])
        ut, vt, wt = interpolate(fx, fy, fz, i, j, k, ny, nz, base, field[55])
        u -= ut
        v -= vt
        w -= wt
    else:
        u, v, w = near_velocity(px, py, pz, field, body_scratch)
    uw, vw, ww = edge_point_velocity(
        px,
        py,
        pz,
        field[26],
        field[27],
        field[28],
        field[29],
        field[30],
        field[31],
        field[32],
        field[33],
        field[34],
        field[35],
        wake_scratch,
    )
    return q[0] + u + uw, q[1] + v + vw, q[2] + w + ww


@jit(parallel=True)
def fast_field_velocity(points, field):
    """:func:`fast_point_velocity` at many points (M, 3) -> (M, 3) m/s."""
    m = points.shape[0]
    out = np.empty((m, 3))
    nb = field[15].shape[0]
    nw = field[26].shape[0]
    chunk = work_chunk(m)
    for c in prange((m + chunk - 1) // chunk):
        bs = np.empty((nb + TREE_ROWS, 5))
        ws = np.empty((nw, 5))
        for i in range(c * chunk, min(m, (c + 1) * chunk)):
            u, v, w = fast_point_velocity(points[i, 0], points[i, 1], points[i, 2], field, bs, ws)
            out[i, 0] = u
            out[i, 1] = v
            out[i, 2] = w
    return out


@jit(refcount=False)
def release_serves(px, py, pz, field):
    """Whether a release grid holds P in a clean cell (:func:`frame_lookup`)."""
    if field[56].shape[0] == 0:
        return False
    return frame_lookup(
        px, py, pz, field[56], field[57], field[58], field[59], field[60], field[61]
    )[0]


@jit(parallel=True)
def pending_cells(points, field):
    """The :data:`PENDING` whole-body cell each point (M, 3) would read in
    :func:`fast_point_velocity`, (M,) int64, -1 where it reads none."""
    m = points.shape[0]
    out = np.full(m, -1, dtype=np.int64)
    for i in prange(m):
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        if release_serves(px, py, pz, field):
            continue
        flag, _, _, _, _, _, _, _, _, _, cell = whole_body_cell(px, py, pz, field)
        if flag == PENDING:
            out[i] = cell
    return out


# --------------------------------------------------------------------------------------
# Tree sum for tabulating the fast field: a panel cluster far from the point acts through
# its multipole expansion (monopole, dipole, quadrupole of its sources and doublets), a
# near one through its exact edge and source sums.
# --------------------------------------------------------------------------------------


@jit(refcount=False)
def cluster_multipole_velocity(px, py, pz, centre, coef):
    """Velocity (m/s) at P of one cluster's expansion about ``centre`` (3,) m.

    With G(R) = R / |R|^3 and R = P - centre, the source and doublet sheets give
    ``(1/4pi) [q G - (d . grad) G + T : grad grad G]`` (Taylor expansion of the panel
    integrals about the centre); ``coef`` (10,) holds q (m³/s), d (3, m⁴/s) and the
    symmetric T as (xx, yy, zz, xy, xz, yz) (m⁵/s)."""
    rx = px - centre[0]
    ry = py - centre[1]
    rz = pz - centre[2]
    r2 = rx * rx + ry * ry + rz * rz
    ir2 = 1.0 / r2
    ir3 = ir2 / math.sqrt(r2)
    ir5 = ir3 * ir2
    ir7 = ir5 * ir2
    q = coef[0]
    dx = coef[1]
    dy = coef[2]
    dz = coef[3]
    txx = coef[4]
    tyy = coef[5]
    tzz = coef[6]
    txy = coef[7]
    txz = coef[8]
    tyz = coef[9]
    dr = dx * rx + dy * ry + dz * rz
    tx = txx * rx + txy * ry + txz * rz
    ty = txy * rx + tyy * ry + tyz * rz
    tz = txz * rx + tyz * ry + tzz * rz
    tr = txx + tyy + tzz
    rtr = rx * tx + ry * ty + rz * tz
    a = q * ir3 + 3.0 * dr * ir5 - 3.0 * tr * ir5 + 15.0 * rtr * ir7
    u = a * rx - dx * ir3 - 6.0 * tx * ir5
    v = a * ry - dy * ir3 - 6.0 * ty * ir5
    w = a * rz - dz * ir3 - 6.0 * tz * ir5
    return u / FOUR_PI, v / FOUR_PI, w / FOUR_PI


@jit(refcount=False)
def _edge_sums(scratch, edges, elen, ecore2, gamma, esrc, e0, e1, acc):
    """:func:`icecore.flow.kernels.velocity.edge_sum` for K strength sets at once: the
    geometry of each edge once (:func:`~icecore.flow.kernels.velocity.edge_terms`), its
    strengths ``gamma`` (E, K), ``esrc`` (E, K, 3) per set, added into ``acc`` (K, 3)
    (times 4 pi, m/s; the same operations in the same order as the one-set sum)."""
    for e in range(e0, e1):
        lg, f, cx, cy, cz = edge_terms(scratch, edges, elen, ecore2, e)
        for k in range(gamma.shape[1]):
            g = gamma[e, k] * f
            acc[k, 0] += lg * esrc[e, k, 0] + g * cx
            acc[k, 1] += lg * esrc[e, k, 1] + g * cy
            acc[k, 2] += lg * esrc[e, k, 2] + g * cz


@jit(refcount=False)
def _source_sums(scratch, squads, ssrc, s0, s1, acc):
    """:func:`icecore.flow.kernels.velocity.source_sum` for K strength sets ``ssrc``
    (S, K, 3), added into ``acc`` (K, 3) (times 4 pi, m/s)."""
    nk = ssrc.shape[1]
    for s in range(s0, s1):
        omega = offset_solid_angle(scratch, squads[s, 0], squads[s, 1], squads[s, 2], squads[s, 3])
        for k in range(nk):
            acc[k, 0] += omega * ssrc[s, k, 0]
            acc[k, 1] += omega * ssrc[s, k, 1]
            acc[k, 2] += omega * ssrc[s, k, 2]


@jit(refcount=False)
def tree_point_velocities(
    px,
    py,
    pz,
    verts,
    vcore2,
    edges,
    elen,
    ecore2,
    gamma,
    esrc,
    squads,
    ssrc,
    e_off,
    s_off,
    v_list,
    v_off,
    centres,
    radius2,
    coef,
    theta2,
    c0,
    c1,
    scratch,
    acc_e,
    acc_s,
    out,
):
    """Perturbation velocity (m/s) at P of clusters c0 .. c1-1 for K strength sets at once,
    into ``out`` (K, 3): exact where ``|P - centre|² <= theta2 * radius2`` of the cluster
    (its geometry evaluated once for all sets), by its expansion beyond.

    The tables are the clusters' exact tables on one vertex numbering (cluster c owns
    edges ``e_off[c]:e_off[c+1]``, source panels ``s_off[c]:s_off[c+1]`` and the vertices
    ``v_list[v_off[c]:v_off[c+1]]``), with per-set strengths ``gamma`` (E, K), ``esrc``
    (E, K, 3), ``ssrc`` (S, K, 3); ``centres`` (C, 3) m, ``radius2`` (C,) m², ``coef``
    (C, K, 10) as in :func:`cluster_multipole_velocity`; ``scratch`` (V, 5), ``acc_e``,
    ``acc_s`` (K, 3) work space."""
    nk = out.shape[0]
    out[:, :] = 0.0
    for c in range(c0, c1):
        dx = px - centres[c, 0]
        dy = py - centres[c, 1]
        dz = pz - centres[c, 2]
        if dx * dx + dy * dy + dz * dz > theta2 * radius2[c]:
            for k in range(nk):
                uc, vc, wc = cluster_multipole_velocity(px, py, pz, centres[c], coef[c, k])
                out[k, 0] += uc
                out[k, 1] += vc
                out[k, 2] += wc
            continue
        for j in range(v_off[c], v_off[c + 1]):
            vertex_offset(px, py, pz, verts, vcore2, scratch, v_list[j])
        acc_e[:, :] = 0.0
        acc_s[:, :] = 0.0
        _edge_sums(scratch, edges, elen, ecore2, gamma, esrc, e_off[c], e_off[c + 1], acc_e)
        _source_sums(scratch, squads, ssrc, s_off[c], s_off[c + 1], acc_s)
        for k in range(nk):
            out[k, 0] += (acc_e[k, 0] + acc_s[k, 0]) / FOUR_PI
            out[k, 1] += (acc_e[k, 1] + acc_s[k, 1]) / FOUR_PI
            out[k, 2] += (acc_e[k, 2] + acc_s[k, 2]) / FOUR_PI


#: Points a tabulation's tree sum takes together (:func:`tree_field_velocity`): each
#: panel's terms for 32 points in one loop over the points, which LLVM vectorises (fewer
#: are unrolled and not; measured 2.2-2.6x the point-by-point edge sum, the same bits).
LANES = 32


@jit(refcount=False)
def _lane_vertices(c, tree, px, py, pz, nl, work):
    """:func:`~icecore.flow.kernels.velocity.vertex_offset` of cluster c's vertices for
    the first ``nl`` lanes: ``work[0:5]`` (5, V, LANES) holds P - v (3), |P - v| and
    sqrt(|P - v|² + core²)."""
    verts = tree[0]
    vcore2 = tree[1]
    v_list = tree[11]
    v_off = tree[12]
    for j in range(v_off[c], v_off[c + 1]):
        v = v_list[j]
        vx = verts[v, 0]
        vy = verts[v, 1]
        vz = verts[v, 2]
        c2v = vcore2[v]
        for b in range(nl):
            ax = px[b] - vx
            ay = py[b] - vy
            az = pz[b] - vz
            r2 = ax * ax + ay * ay + az * az
            work[0, v, b] = ax
            work[1, v, b] = ay
            work[2, v, b] = az
            work[3, v, b] = math.sqrt(r2)
            work[4, v, b] = math.sqrt(r2 + c2v)


@jit
def _lane_edges(c, tree, work, nl, acc):
    """Cluster c's edge sums (:func:`~icecore.flow.kernels.velocity.edge_terms`, the same
    operations in the same order, with :func:`log_ratio_series` where it serves) for the
    first ``nl`` lanes and every strength set into ``acc`` (K, 3, LANES), times 4 pi.  Its temporaries are its own (LLVM vectorises loops over the
    lanes only where it can tell what they write from what they read)."""
    edges = tree[2]
    elen = tree[3]
    ecore2 = tree[4]
    gamma = tree[5]
    esrc = tree[6]
    e_off = tree[9]
    nk = gamma.shape[1]
    lg = np.empty(LANES)
    xs = np.empty(LANES)
    arg = np.empty(LANES)
    f = np.empty(LANES)
    tx = np.empty(LANES)
    ty = np.empty(LANES)
    tz = np.empty(LANES)
    acc[:, :, :] = 0.0
    for e in range(e_off[c], e_off[c + 1]):
        ia = edges[e, 0]
        ib = edges[e, 1]
        d = elen[e]
        thr = 1e-14 * d
        cut = (1e-12 * d) ** 2
        ec2 = ecore2[e]
        for b in range(nl):
            sb = work[4, ia, b] + work[4, ib, b]
            den = sb - d
            xs[b] = d / sb
            lg[b] = log_ratio_series(xs[b])
            arg[b] = (sb + d) / den if den > thr else 1.0
        # libm's log where the series does not serve, point by point (LLVM has no vector
        # form of it here); log(1) = 0 where the edge's line passes through the point
        for b in range(nl):
            if xs[b] > SERIES_BELOW:
                lg[b] = math.log(arg[b])
        for b in range(nl):
            ax = work[0, ia, b]
            ay = work[1, ia, b]
            az = work[2, ia, b]
            bx = work[0, ib, b]
            by = work[1, ib, b]
            bz = work[2, ib, b]
            ra = work[4, ia, b]
            rb = work[4, ib, b]
            cx = ay * bz - az * by
            cy = az * bx - ax * bz
            cz = ax * by - ay * bx
            c2 = cx * cx + cy * cy + cz * cz + ec2
            ex = ax - bx
            ey = ay - by
            ez = az - bz
            num = ex * (ax / ra - bx / rb) + ey * (ay / ra - by / rb) + ez * (az / ra - bz / rb)
            f[b] = num / c2 if c2 > cut and ra > 0.0 and rb > 0.0 else 0.0
            tx[b] = cx
            ty[b] = cy
            tz[b] = cz
        for k in range(nk):
            gk = gamma[e, k]
            sx = esrc[e, k, 0]
            sy = esrc[e, k, 1]
            sz = esrc[e, k, 2]
            for b in range(nl):
                g = gk * f[b]
                acc[k, 0, b] += lg[b] * sx + g * tx[b]
                acc[k, 1, b] += lg[b] * sy + g * ty[b]
                acc[k, 2, b] += lg[b] * sz + g * tz[b]


@jit
def _lane_sources(c, tree, work, nl, acc):
    """Cluster c's source panels (:func:`~icecore.flow.kernels.velocity.offset_solid_angle`
    times sigma n, the same operations in the same order, with :func:`atan_series` where it
    serves) for the first ``nl`` lanes and every strength set into ``acc`` (K, 3, LANES),
    times 4 pi (its temporaries its own, as in :func:`_lane_edges`)."""
    squads = tree[7]
    ssrc = tree[8]
    s_off = tree[10]
    nk = ssrc.shape[1]
    num = np.empty(LANES)
    den = np.empty(LANES)
    omega = np.empty(LANES)
    small = np.empty(LANES, dtype=np.bool_)
    acc[:, :, :] = 0.0
    for s in range(s_off[c], s_off[c + 1]):
        i0 = squads[s, 0]
        i1 = squads[s, 1]
        i2 = squads[s, 2]
        i3 = squads[s, 3]
        for b in range(nl):
            y, x = quad_half_angles(
                -work[0, i0, b],
                -work[1, i0, b],
                -work[2, i0, b],
                -work[0, i1, b],
                -work[1, i1, b],
                -work[2, i1, b],
                -work[0, i2, b],
                -work[1, i2, b],
                -work[2, i2, b],
                -work[0, i3, b],
                -work[1, i3, b],
                -work[2, i3, b],
                work[3, i0, b],
                work[3, i1, b],
                work[3, i2, b],
                work[3, i3, b],
            )
            num[b] = y
            den[b] = x
            small[b] = x > 0.0 and abs(y) <= SERIES_BELOW * x
            omega[b] = -2.0 * atan_series(y / x)
        # libm's atan2 where the series does not serve, point by point
        for b in range(nl):
            if not small[b]:
                omega[b] = -2.0 * math.atan2(num[b], den[b])
        for k in range(nk):
            sx = ssrc[s, k, 0]
            sy = ssrc[s, k, 1]
            sz = ssrc[s, k, 2]
            for b in range(nl):
                acc[k, 0, b] += omega[b] * sx
                acc[k, 1, b] += omega[b] * sy
                acc[k, 2, b] += omega[b] * sz


@jit
def _lane_sums(points, i0, nb, tree, theta2, c0, c1, tier, work, packed, acc_e, acc_s, lanes, out):
    """The tree sum (:func:`tree_point_velocities`) at points ``i0 .. i0+nb-1`` (nb <=
    LANES) into ``out`` rows (M, K, 3), where a near cluster's part may come from the
    cluster tier instead of its exact sum: its grid of that cluster alone, one level on
    one lattice (``t_origin`` (1, 3), ``t_h`` (1,), ``t_shape`` (1, 3); set k of cluster
    c from row ``(c K + k) n`` of ``t_values``, n nodes a grid), read where the point's
    cell is clean for that set (``t_clean[c, k, cell]``): ``tier`` is
    :meth:`icecore.flow.fastfield.TierAid.args`, none with no level.  A cluster beyond
    ``theta2`` takes its expansion and one without a clean cell its exact sum, as in the
    tree, added in the tree's order: with no clean cell the sum is the tree's to the bit.
    Each set's value depends on its own strengths and cells alone.

    A cluster's exact sum is evaluated at once for the points that need it, packed into
    the first lanes (:func:`_lane_vertices`, :func:`_lane_edges`, :func:`_lane_sources`):
    a point's value does not depend on the others in its block.  ``work`` (5, V, LANES),
    ``packed`` (4, LANES), ``acc_e``, ``acc_s`` (K, 3, LANES), ``lanes`` (13, LANES) are
    work space."""
    nk = out.shape[1]
    centres = tree[13]
    radius2 = tree[14]
    coef = tree[15]
    t_origin, t_h, t_shape, t_values, t_clean = tier
    ny = t_shape[0, 1] if t_shape.shape[0] else 1
    nz = t_shape[0, 2] if t_shape.shape[0] else 1
    n = t_shape[0, 0] * ny * nz if t_shape.shape[0] else 0
    for b in range(nb):
        lanes[0, b] = points[i0 + b, 0]
        lanes[1, b] = points[i0 + b, 1]
        lanes[2, b] = points[i0 + b, 2]
        lev, fx, fy, fz, i, j, k = grid_locate(
            lanes[0, b], lanes[1, b], lanes[2, b], t_origin, t_h, t_shape
        )
        lanes[3, b] = lev
        lanes[4, b] = fx
        lanes[5, b] = fy
        lanes[6, b] = fz
        lanes[7, b] = i
        lanes[8, b] = j
        lanes[9, b] = k
        out[i0 + b, :, :] = 0.0
    for c in range(c0, c1):
        need = False
        for b in range(nb):
            dx = lanes[0, b] - centres[c, 0]
            dy = lanes[1, b] - centres[c, 1]
            dz = lanes[2, b] - centres[c, 2]
            near = dx * dx + dy * dy + dz * dz <= theta2 * radius2[c]
            clean = 0
            if lanes[3, b] == 0.0 and near:
                cell = (int(lanes[7, b]) * (ny - 1) + int(lanes[8, b])) * (nz - 1) + int(
                    lanes[9, b]
                )
                for s in range(nk):
                    if t_clean[c, s, cell] != 0:
                        clean += 1
            lanes[10, b] = clean
            lanes[11, b] = 1.0 if near else 0.0
            if near and clean < nk:
                need = True
        if need:
            # the points that sum this cluster exactly, packed into the first lanes
            nl = 0
            for b in range(nb):
                if lanes[11, b] != 0.0 and lanes[10, b] < nk:
                    packed[0, nl] = lanes[0, b]
                    packed[1, nl] = lanes[1, b]
                    packed[2, nl] = lanes[2, b]
                    packed[3, nl] = b
                    nl += 1
            for q in range(nl):
                lanes[12, int(packed[3, q])] = q
            _lane_vertices(c, tree, packed[0], packed[1], packed[2], nl, work)
            _lane_edges(c, tree, work, nl, acc_e)
            _lane_sources(c, tree, work, nl, acc_s)
        for b in range(nb):
            clean = int(lanes[10, b])
            i = int(lanes[7, b])
            j = int(lanes[8, b])
            k = int(lanes[9, b])
            cell = (i * (ny - 1) + j) * (nz - 1) + k
            for s in range(nk):
                if clean > 0 and t_clean[c, s, cell] != 0:
                    u, v, w = interpolate(
                        lanes[4, b],
                        lanes[5, b],
                        lanes[6, b],
                        i,
                        j,
                        k,
                        ny,
                        nz,
                        (c * nk + s) * n,
                        t_values,
                    )
                elif lanes[11, b] == 0.0:
                    u, v, w = cluster_multipole_velocity(
                        lanes[0, b], lanes[1, b], lanes[2, b], centres[c], coef[c, s]
                    )
                    u = 0.0 + u
                    v = 0.0 + v
                    w = 0.0 + w
                else:
                    q = int(lanes[12, b])
                    u = 0.0 + (acc_e[s, 0, q] + acc_s[s, 0, q]) / FOUR_PI
                    v = 0.0 + (acc_e[s, 1, q] + acc_s[s, 1, q]) / FOUR_PI
                    w = 0.0 + (acc_e[s, 2, q] + acc_s[s, 2, q]) / FOUR_PI
                out[i0 + b, s, 0] += u
                out[i0 + b, s, 1] += v
                out[i0 + b, s, 2] += w


@jit(parallel=True)
def tree_field_velocity(points, tree, theta2, c0, c1, tier):
    """:func:`_lane_sums` at many points (M, 3) -> (M, K, 3) m/s, LANES points at a time;
    ``tree`` is :meth:`icecore.flow.fastfield.ClusterTree.args`."""
    m = points.shape[0]
    nk = tree[5].shape[1]
    out = np.empty((m, nk, 3))
    nv = tree[0].shape[0]
    blocks = (m + LANES - 1) // LANES
    # blocks a thread takes at a time: its work arrays are allocated once for them
    per = max(1, min(8, blocks // 8))
    for g in prange((blocks + per - 1) // per):
        work = np.empty((5, nv, LANES))
        packed = np.empty((4, LANES))
        acc_e = np.empty((nk, 3, LANES))
        acc_s = np.empty((nk, 3, LANES))
        lanes = np.empty((13, LANES))
        for q in range(g * per, min(blocks, (g + 1) * per)):
            i0 = q * LANES
            _lane_sums(
                points,
                i0,
                min(LANES, m - i0),
                tree,
                theta2,
                c0,
                c1,
                tier,
                work,
                packed,
                acc_e,
                acc_s,
                lanes,
                out,
            )
    return out


@jit(parallel=True)
def grid_cell_values(origin, h, shape, node_off, values, lev, cell_count, todo):
    """Interpolated values (cells, 3) m/s at the cell centres of level ``lev``; +inf for
    cells without a full stencil or with ``todo == 0``."""
    nx = shape[lev, 0]
    ny = shape[lev, 1]
    nz = shape[lev, 2]
    out = np.full((cell_count, 3), np.inf)
    flags = np.zeros(cell_count, dtype=np.uint8)
    o1 = np.zeros(1, dtype=np.int64)
    for i in prange(1, nx - 2):
        for j in range(1, ny - 2):
            for k in range(1, nz - 2):
                cell = (i * (ny - 1) + j) * (nz - 1) + k
                if todo[cell] == 0:
                    continue
                px = origin[lev, 0] + h[lev] * (i + 0.5)
                py = origin[lev, 1] + h[lev] * (j + 0.5)
                pz = origin[lev, 2] + h[lev] * (k + 0.5)
                ok, u, v, w = grid_lookup(
                    px,
                    py,
                    pz,
                    origin[lev : lev + 1],
                    h[lev : lev + 1],
                    shape[lev : lev + 1],
                    node_off[lev : lev + 1],
                    o1,
                    values,
                    flags,
                )
                out[cell, 0] = u
                out[cell, 1] = v
                out[cell, 2] = w
    return out


@jit
def mark_stencils(shape, ijk, mask):
    """Set ``mask`` (prod shape,) at the 64 tricubic stencil nodes of each cell ``ijk``
    (m, 3) of a level of ``shape`` (3,) nodes: what the lazy tables' bookkeeping needs of
    ``np.unique`` over every stencil, in one pass without the sort."""
    ny = shape[1]
    nz = shape[2]
    for q in range(ijk.shape[0]):
        for a in range(-1, 3):
            for b in range(-1, 3):
                row = ((ijk[q, 0] + a) * ny + ijk[q, 1] + b) * nz + ijk[q, 2]
                for c in range(-1, 3):
                    mask[row + c] = True


@jit(parallel=True)
def cell_centre_values(origin, h, shape, node_off, values, lev, ijk):
    """Interpolated values (m, 3) m/s at the centres of level ``lev``'s cells ``ijk`` (m,
    3), each with a full stencil: :func:`grid_cell_values` at those cells alone (the same
    operations, so the same bits)."""
    m = ijk.shape[0]
    out = np.empty((m, 3))
    ny = shape[lev, 1]
    nz = shape[lev, 2]
    for q in prange(m):
        px = origin[lev, 0] + h[lev] * (ijk[q, 0] + 0.5)
        py = origin[lev, 1] + h[lev] * (ijk[q, 1] + 0.5)
        pz = origin[lev, 2] + h[lev] * (ijk[q, 2] + 0.5)
        # grid_lookup's steps without its flag (the cell is checked, not yet flagged)
        _, fx, fy, fz, i, j, k = grid_locate(
            px, py, pz, origin[lev : lev + 1], h[lev : lev + 1], shape[lev : lev + 1]
        )
        u, v, w = interpolate(fx, fy, fz, i, j, k, ny, nz, node_off[lev], values)
        out[q, 0] = u
        out[q, 1] = v
        out[q, 2] = w
    return out


@jit(refcount=False)
def _group_edges(px, py, pz, field, c):
    """The panel edges :func:`group_exact` visits for group c at P."""
    rest = field[39]
    if c != rest[0]:
        return field[24][c + 1] - field[24][c]
    n = 0
    for t in range(rest[1], rest[2]):
        dx = px - field[44][t, 0]
        dy = py - field[44][t, 1]
        dz = pz - field[44][t, 2]
        if dx * dx + dy * dy + dz * dz <= field[47][0] * field[45][t]:
            n += field[40][t + 1] - field[40][t]
    return n


@jit(parallel=True)
def fast_field_tiers(points, field):
    """How :func:`fast_point_velocity` serves each point (M, 3): (M, 3) int64 rows
    (tier, exact edges, wake exact).  Tier 0 is the whole-body grid, 1 the cluster tier's
    grids alone, 2 at least one cluster's exact sum, 3 a release grid; the edges are those the exact sums
    visit (their cost, with the vertex offsets they need; for the tree-summed group,
    those of its clusters within the acceptance radius); the last column is 1 where the
    wake is summed exactly, not read from the grid."""
    m = points.shape[0]
    out = np.zeros((m, 3), dtype=np.int64)
    clevels = field[14][0]
    e_off = field[24]
    for i in prange(m):
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        if release_serves(px, py, pz, field):
            out[i, 0] = 3
            continue
        flag = whole_body_cell(px, py, pz, field)[0]
        out[i, 2] = flag != 0
        if flag != 1:
            continue
        out[i, 0] = 1
        sid = complement_set(px, py, pz, field)[0]
        if sid >= 0:
            for q in range(field[53][sid], field[53][sid + 1]):
                out[i, 0] = 2
                out[i, 1] += _group_edges(px, py, pz, field, field[54][q])
            continue
        for c in range(e_off.shape[0] - 1):
            ok = False
            if clevels > 0:
                l0 = c * clevels
                l1 = l0 + clevels
                ok, _, _, _ = grid_lookup(
                    px,
                    py,
                    pz,
                    field[7][l0:l1],
                    field[8][l0:l1],
                    field[9][l0:l1],
                    field[10][l0:l1],
                    field[11][l0:l1],
                    field[12],
                    field[13],
                )
            if not ok:
                out[i, 0] = 2
                out[i, 1] += _group_edges(px, py, pz, field, c)
    return out
