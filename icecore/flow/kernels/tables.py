"""Jitted kernels of the tabulated ("fast") field velocity: reading the tables.

Catmull-Rom tricubic interpolation on nested uniform grids (:func:`grid_lookup`), the
total velocity from the whole-body grid, which holds the body's and the wake's parts
together (:func:`fast_point_velocity`, :func:`fast_field_velocity`), the body's part next
to it from the cluster tier and exact edge sums (:func:`near_velocity`), the release grids on
sheared lattices along the leading edge (:func:`frame_lookup`), and the cells a lazy
table still has to fill (:func:`pending_cells`).  The sums that fill the tables are in
:mod:`icecore.flow.kernels.tabulate`, the point-by-point tree sum in
:mod:`icecore.flow.kernels.tree`, the exact sums in :mod:`icecore.flow.kernels.velocity`;
the Python side is :mod:`icecore.flow.fastfield`.
"""

from __future__ import annotations

import numpy as np

from icecore._jit import jit, prange
from icecore.flow.kernels.field_layout import (
    BODY_E_OFF,
    BODY_ECORE2,
    BODY_EDGES,
    BODY_ELEN,
    BODY_ESRC,
    BODY_GAMMA,
    BODY_S_OFF,
    BODY_SQUADS,
    BODY_SSRC,
    BODY_VCORE2,
    BODY_VERTS,
    CLUSTER_CELL_OFF,
    CLUSTER_FLAGS,
    CLUSTER_H,
    CLUSTER_LEVELS,
    CLUSTER_NODE_OFF,
    CLUSTER_ORIGIN,
    CLUSTER_SHAPE,
    CLUSTER_VALUES,
    COMP_CELL_SET,
    COMP_MEM_OFF,
    COMP_MEMBERS,
    COMP_VALUES,
    FRAMES,
    GRID_CELL_OFF,
    GRID_FLAGS,
    GRID_H,
    GRID_NODE_OFF,
    GRID_ORIGIN,
    GRID_SHAPE,
    GRID_VALUES,
    GRID_WAKE,
    MACH_MAP,
    QINF,
    RELEASE_CELL_OFF,
    RELEASE_FLAGS,
    RELEASE_NODE_OFF,
    RELEASE_SHAPE,
    RELEASE_VALUES,
    REST_CENTRES,
    REST_COEF,
    REST_E_OFF,
    REST_ESRC,
    REST_GAMMA,
    REST_GROUP,
    REST_RADIUS2,
    REST_S_OFF,
    REST_SSRC,
    REST_THETA2,
    REST_V_LIST,
    REST_V_OFF,
    V_LIST,
    V_OFF,
    WAKE_ECORE2,
    WAKE_EDGES,
    WAKE_ELEN,
    WAKE_ESRC,
    WAKE_GAMMA,
    WAKE_QINF,
    WAKE_SQUADS,
    WAKE_SSRC,
    WAKE_VCORE2,
    WAKE_VERTS,
)
from icecore.flow.kernels.influence import FOUR_PI
from icecore.flow.kernels.tree import cluster_multipole_velocity, tree_point_velocities
from icecore.flow.kernels.velocity import (
    edge_point_velocity,
    edge_sum,
    source_sum,
    vertex_offset,
    work_chunk,
)

# --------------------------------------------------------------------------------------
# Tabulated perturbation velocity (the "fast" field): Catmull-Rom tricubic interpolation
# on nested uniform grids, the exact sum in cells flagged as too close to the body.
# --------------------------------------------------------------------------------------

# a whole-body cell's flag: 0 clean, 1 the body's part fails there (the near tiers), and
# these two: the body's part is clean but the wake's, next to a trailing line, is not
WAKE_EXACT = 2
# and the body's part fails but the wake's is clean to a tenth of the budget, away from
# its trailing lines (next to the leading edge, metres ahead of the wake): the body from
# the near tiers, the wake from its grid, not its exact sum
WAKE_GRID = 3
#: The share of the budget the wake's grid may take where the near tiers serve the body
#: (:data:`WAKE_GRID`): they take the whole budget themselves.
WAKE_GRID_SHARE = 0.1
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
#: :func:`frame_lookup`'s answer where a release grid serves the point, and where none
#: does (any other answer is a release cell to fill).
FRAME_FOUND = -1
FRAME_NONE = -2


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
    """The whole-body grid's cell holding P (slots ``GRID_*``): (flag, fx, fy, fz, i, j, k,
    ny, nz, base, cell), flag 1 and cell -1 where no level holds P (see
    :func:`fast_point_velocity`)."""
    lev, fx, fy, fz, i, j, k = grid_locate(
        px, py, pz, field[GRID_ORIGIN], field[GRID_H], field[GRID_SHAPE]
    )
    if lev < 0:
        return 1, fx, fy, fz, i, j, k, 0, 0, 0, -1
    ny = field[GRID_SHAPE][lev, 1]
    nz = field[GRID_SHAPE][lev, 2]
    cell = field[GRID_CELL_OFF][lev] + (i * (ny - 1) + j) * (nz - 1) + k
    return field[GRID_FLAGS][cell], fx, fy, fz, i, j, k, ny, nz, field[GRID_NODE_OFF][lev], cell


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
    The first level whose clean cell holds P with its whole stencil answers: (cell, u, v,
    w), cell :data:`FRAME_FOUND` where one does, :data:`FRAME_NONE` where none does, and
    the index of the first :data:`PENDING` cell met where one is met before a clean one
    (its level may be clean there once filled)."""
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
        cell = cell_off[lev] + (i * (ny - 1) + j) * (nz - 1) + k
        flag = flags[cell]
        if flag == PENDING:
            return cell, 0.0, 0.0, 0.0
        if flag != 0:
            continue
        u, v, w = interpolate(fx, fy, fz, i, j, k, ny, nz, node_off[lev], values)
        return FRAME_FOUND, u, v, w
    return FRAME_NONE, 0.0, 0.0, 0.0


@jit(refcount=False)
def complement_set(px, py, pz, field):
    """The complement set (see :class:`icecore.flow.fastfield.Complements`) of the cluster
    tier's cell holding P, with its grid coordinates: (set, fx, fy, fz, i, j, k); set -1
    where none serves (no tables, outside the level, or a cell without one)."""
    cset = field[COMP_CELL_SET]
    if cset.shape[0] == 0:
        return -1, 0.0, 0.0, 0.0, 0, 0, 0
    lev, fx, fy, fz, i, j, k = grid_locate(
        px, py, pz, field[CLUSTER_ORIGIN][:1], field[CLUSTER_H][:1], field[CLUSTER_SHAPE][:1]
    )
    if lev < 0:
        return -1, 0.0, 0.0, 0.0, 0, 0, 0
    ny = field[CLUSTER_SHAPE][0, 1]
    nz = field[CLUSTER_SHAPE][0, 2]
    return cset[(i * (ny - 1) + j) * (nz - 1) + k], fx, fy, fz, i, j, k


@jit(inline="always")
def _beyond_acceptance(px, py, pz, field, c):
    """Whether group c is one of the tree's own clusters (on several bodies the groups
    before the rest of the body are tree clusters 0 .. own-1) and P lies beyond its
    acceptance radius, where its expansion stands in for its exact sum as in the tree's
    own sums (a point next to a nacelle, off the cluster tier's grids, would otherwise sum
    every panel of the wing root)."""
    rest = field[REST_GROUP]
    if rest[0] < 0 or c >= rest[1]:
        return False
    dx = px - field[REST_CENTRES][c, 0]
    dy = py - field[REST_CENTRES][c, 1]
    dz = pz - field[REST_CENTRES][c, 2]
    return dx * dx + dy * dy + dz * dz > field[REST_THETA2][0] * field[REST_RADIUS2][c]


@jit(refcount=False)
def group_exact(px, py, pz, field, scratch, c):
    """The part (m/s) at P of cluster-tier group c, summed without its grid: the tree sum
    for the rest-of-the-body group ``field[REST_GROUP][0]``, else its exact edge and source sums
    over its own vertices."""
    rest = field[REST_GROUP]
    if c == rest[0]:
        return rest_velocity(px, py, pz, field, scratch)
    if _beyond_acceptance(px, py, pz, field, c):
        return cluster_multipole_velocity(
            px, py, pz, field[REST_CENTRES][c], field[REST_COEF][c, 0]
        )
    e_off = field[BODY_E_OFF]
    s_off = field[BODY_S_OFF]
    v_list = field[V_LIST]
    v_off = field[V_OFF]
    # only this group's vertices: on an aircraft the whole body's are thousands, and
    # a group summed exactly here is one nearby cluster of tens of panels
    for q in range(v_off[c], v_off[c + 1]):
        vertex_offset(px, py, pz, field[BODY_VERTS], field[BODY_VCORE2], scratch, v_list[q])
    ue, ve, we = edge_sum(
        scratch,
        field[BODY_EDGES],
        field[BODY_ELEN],
        field[BODY_ECORE2],
        field[BODY_GAMMA],
        field[BODY_ESRC],
        e_off[c],
        e_off[c + 1],
    )
    us, vs, ws = source_sum(scratch, field[BODY_SQUADS], field[BODY_SSRC], s_off[c], s_off[c + 1])
    return (ue + us) / FOUR_PI, (ve + vs) / FOUR_PI, (we + ws) / FOUR_PI


@jit(refcount=False)
def near_velocity(px, py, pz, field, scratch):
    """The body panels' perturbation velocity (m/s) at P where the whole-body grid does not
    serve (:func:`fast_point_velocity`): where the cluster tier's cell has a complement
    set, the sum of every group's grid with the set's groups' grids swapped for their
    exact sums; else each panel cluster from its own grid or, next to its own panels, by
    its exact sum."""
    # the groups' summed grid and the set's groups' own sums, where the cell has a set
    sid, fx, fy, fz, i, j, k = complement_set(px, py, pz, field)
    if sid >= 0:
        ny = field[CLUSTER_SHAPE][0, 1]
        nz = field[CLUSTER_SHAPE][0, 2]
        u, v, w = interpolate(fx, fy, fz, i, j, k, ny, nz, 0, field[COMP_VALUES])
        for q in range(field[COMP_MEM_OFF][sid], field[COMP_MEM_OFF][sid + 1]):
            c = field[COMP_MEMBERS][q]
            base = field[CLUSTER_NODE_OFF][c * field[CLUSTER_LEVELS][0]]
            ug, vg, wg = interpolate(fx, fy, fz, i, j, k, ny, nz, base, field[CLUSTER_VALUES])
            uc, vc, wc = group_exact(px, py, pz, field, scratch, c)
            u += uc - ug
            v += vc - vg
            w += wc - wg
        return u, v, w
    clevels = field[CLUSTER_LEVELS][0]
    e_off = field[BODY_E_OFF]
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
                field[CLUSTER_ORIGIN][l0:l1],
                field[CLUSTER_H][l0:l1],
                field[CLUSTER_SHAPE][l0:l1],
                field[CLUSTER_NODE_OFF][l0:l1],
                field[CLUSTER_CELL_OFF][l0:l1],
                field[CLUSTER_VALUES],
                field[CLUSTER_FLAGS],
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
    ``field[REST_GROUP] = (group, c0, c1)``: its tree clusters c0 .. c1-1 on the clusters'
    tables (``BODY_VERTS`` .. ``BODY_SSRC``), with the tree's offsets, vertices, centres,
    radii, expansions, acceptance, and one-set strengths (``REST_E_OFF`` .. ``REST_SSRC``).
    ``scratch`` (Vb + TREE_ROWS, 5): the vertices' rows,
    then the sum's accumulators."""
    rest = field[REST_GROUP]
    nv = field[BODY_VERTS].shape[0]
    out = scratch[nv : nv + 1, :3]
    acc_e = scratch[nv + 1 : nv + 2, :3]
    acc_s = scratch[nv + 2 : nv + 3, :3]
    tree_point_velocities(
        px,
        py,
        pz,
        field[BODY_VERTS],
        field[BODY_VCORE2],
        field[BODY_EDGES],
        field[BODY_ELEN],
        field[BODY_ECORE2],
        field[REST_GAMMA],
        field[REST_ESRC],
        field[BODY_SQUADS],
        field[REST_SSRC],
        field[REST_E_OFF],
        field[REST_S_OFF],
        field[REST_V_LIST],
        field[REST_V_OFF],
        field[REST_CENTRES],
        field[REST_RADIUS2],
        field[REST_COEF],
        field[REST_THETA2][0],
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
    """Total velocity at P (m/s) from a fast-field tuple (arguments as
    :func:`incompressible_point_velocity`).

    ``field[MACH_MAP]`` is the compressibility map (``icecore.flow.compressibility``): empty in
    incompressible flow, where this is :func:`incompressible_point_velocity` itself; else
    (7,) ``(1/beta, sx, sy, sz, Qx, Qy, Qz)``: the tables hold the equivalent
    incompressible flow about the body stretched by ``1/beta`` along x, so P is read at
    ``(px / beta, py, pz)``, the perturbation (the tables' velocity less their free stream
    ``field[QINF]``) is scaled by ``(sx, sy, sz) = (1/beta², 1/beta, 1/beta)`` and added to
    the physical free stream ``(Qx, Qy, Qz)`` (Gothert's rule).
    """
    c = field[MACH_MAP]
    if c.shape[0] == 0:
        return incompressible_point_velocity(px, py, pz, field, body_scratch, wake_scratch)
    q = field[QINF]
    u, v, w = incompressible_point_velocity(px * c[0], py, pz, field, body_scratch, wake_scratch)
    return c[4] + c[1] * (u - q[0]), c[5] + c[2] * (v - q[1]), c[6] + c[3] * (w - q[2])


@jit(inline="always")
def mapped_x(px, field):
    """P's x in the tables' coordinates: ``px`` (incompressible), ``px / beta`` else."""
    c = field[MACH_MAP]
    if c.shape[0] == 0:
        return px
    return px * c[0]


@jit(inline="always")
def incompressible_point_velocity(px, py, pz, field, body_scratch, wake_scratch):
    """Total velocity at P (m/s) of the tables themselves; ``body_scratch`` (Vb +
    :data:`TREE_ROWS`, 5), ``wake_scratch`` (Vw, 5).

    ``field`` is ``FastField.flat_args()``, its slots named in
    :mod:`icecore.flow.kernels.field_layout`: the whole-body grid levels (``GRID_*``), the
    per-cluster grid levels (``CLUSTER_*``) with the number of levels per cluster
    (``CLUSTER_LEVELS``), the clusters' exact tables on shared vertices with their edge
    and source-panel offsets (``BODY_*``), the wake tables (``WAKE_*``), the free stream
    (``QINF``), each cluster's vertices, ``v_list[v_off[c]:v_off[c+1]]`` (``V_LIST``,
    ``V_OFF``), the tree of the group ``field[REST_GROUP][0]`` (``REST_*``,
    :func:`rest_velocity`), the complement tables (``COMP_*``: cell sets, grids, member
    offsets, members; :func:`complement_set`), the wake's own values on the whole-body
    grid's nodes (``GRID_WAKE``), and the release grids next to the leading edge the
    pieces leave (``FRAMES``, ``RELEASE_*``: frames, shapes, node and cell offsets,
    values, flags; :func:`frame_lookup`); ``MACH_MAP``, the compressibility map, is read
    by :func:`fast_point_velocity` only (P here is in the tables' coordinates).

    A point a release grid holds in a clean cell takes its value, the body's and the
    wake's parts together (next to the leading edge no other grid serves, and the exact
    sum costs some 40 times more).

    The whole-body grid tabulates the body's and the wake's parts together.  A cell
    flagged 0 answers alone; one flagged :data:`WAKE_EXACT` (clean for the body, not for
    the wake next to its trailing lines) swaps the wake's table for its exact sum; a cell
    flagged 1, or a point off the grid, takes the body from :func:`near_velocity` and the
    wake's exact sum; one flagged :data:`WAKE_GRID` the body from :func:`near_velocity`
    and the wake from its table.
    """
    q = field[QINF]
    if field[FRAMES].shape[0] > 0:
        rc, u, v, w = frame_lookup(
            px,
            py,
            pz,
            field[FRAMES],
            field[RELEASE_SHAPE],
            field[RELEASE_NODE_OFF],
            field[RELEASE_CELL_OFF],
            field[RELEASE_VALUES],
            field[RELEASE_FLAGS],
        )
        if rc == FRAME_FOUND:
            return q[0] + u, q[1] + v, q[2] + w
        if rc >= 0:
            # a release cell not filled yet: asked for after the whole-body cells (the
            # tiers below serve this evaluation)
            row = field[BODY_VERTS].shape[0] + PENDING_ROW
            body_scratch[row, 0] = field[GRID_FLAGS].shape[0] + rc + 1.0
    flag, fx, fy, fz, i, j, k, ny, nz, base, cell = whole_body_cell(px, py, pz, field)
    if flag == 0:
        u, v, w = interpolate(fx, fy, fz, i, j, k, ny, nz, base, field[GRID_VALUES])
        return q[0] + u, q[1] + v, q[2] + w
    if flag == PENDING:
        # served as a flagged cell (within the contract), and asked for
        body_scratch[field[BODY_VERTS].shape[0] + PENDING_ROW, 0] = cell + 1.0
        flag = 1
    if flag == WAKE_EXACT:
        u, v, w = interpolate(fx, fy, fz, i, j, k, ny, nz, base, field[GRID_VALUES])
        ut, vt, wt = interpolate(fx, fy, fz, i, j, k, ny, nz, base, field[GRID_WAKE])
        u -= ut
        v -= vt
        w -= wt
    else:
        u, v, w = near_velocity(px, py, pz, field, body_scratch)
        if flag == WAKE_GRID:
            uw, vw, ww = interpolate(fx, fy, fz, i, j, k, ny, nz, base, field[GRID_WAKE])
            return q[0] + u + uw, q[1] + v + vw, q[2] + w + ww
    uw, vw, ww = edge_point_velocity(
        px,
        py,
        pz,
        field[WAKE_VERTS],
        field[WAKE_VCORE2],
        field[WAKE_EDGES],
        field[WAKE_ELEN],
        field[WAKE_ECORE2],
        field[WAKE_GAMMA],
        field[WAKE_ESRC],
        field[WAKE_SQUADS],
        field[WAKE_SSRC],
        field[WAKE_QINF],
        wake_scratch,
    )
    return q[0] + u + uw, q[1] + v + vw, q[2] + w + ww


@jit(parallel=True)
def fast_field_velocity(points, field):
    """:func:`fast_point_velocity` at many points (M, 3) -> (M, 3) m/s."""
    m = points.shape[0]
    out = np.empty((m, 3))
    nb = field[BODY_VERTS].shape[0]
    nw = field[WAKE_VERTS].shape[0]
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
def release_cell(px, py, pz, field):
    """:func:`frame_lookup`'s cell answer at P (:data:`FRAME_NONE` without release grids)."""
    if field[FRAMES].shape[0] == 0:
        return FRAME_NONE
    return frame_lookup(
        px,
        py,
        pz,
        field[FRAMES],
        field[RELEASE_SHAPE],
        field[RELEASE_NODE_OFF],
        field[RELEASE_CELL_OFF],
        field[RELEASE_VALUES],
        field[RELEASE_FLAGS],
    )[0]


@jit(refcount=False)
def release_serves(px, py, pz, field):
    """Whether a release grid holds P in a clean cell (:func:`frame_lookup`)."""
    return release_cell(px, py, pz, field) == FRAME_FOUND


@jit(parallel=True)
def pending_cells(points, field):
    """The :data:`PENDING` cell each point (M, 3) would read first in
    :func:`fast_point_velocity`, (M,) int64, -1 where it reads none: a whole-body cell's
    index, or a release cell's after them (the whole-body cells' count + its index)."""
    m = points.shape[0]
    out = np.full(m, -1, dtype=np.int64)
    n_grid = field[GRID_FLAGS].shape[0]
    for i in prange(m):
        px, py, pz = mapped_x(points[i, 0], field), points[i, 1], points[i, 2]
        rc = release_cell(px, py, pz, field)
        if rc == FRAME_FOUND:
            continue
        if rc >= 0:
            out[i] = n_grid + rc
            continue
        flag, _, _, _, _, _, _, _, _, _, cell = whole_body_cell(px, py, pz, field)
        if flag == PENDING:
            out[i] = cell
    return out


@jit(refcount=False)
def _group_edges(px, py, pz, field, c):
    """The panel edges :func:`group_exact` visits for group c at P."""
    rest = field[REST_GROUP]
    if c != rest[0]:
        if _beyond_acceptance(px, py, pz, field, c):
            return 0
        return field[BODY_E_OFF][c + 1] - field[BODY_E_OFF][c]
    n = 0
    for t in range(rest[1], rest[2]):
        dx = px - field[REST_CENTRES][t, 0]
        dy = py - field[REST_CENTRES][t, 1]
        dz = pz - field[REST_CENTRES][t, 2]
        if dx * dx + dy * dy + dz * dz <= field[REST_THETA2][0] * field[REST_RADIUS2][t]:
            n += field[REST_E_OFF][t + 1] - field[REST_E_OFF][t]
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
    clevels = field[CLUSTER_LEVELS][0]
    e_off = field[BODY_E_OFF]
    for i in prange(m):
        px, py, pz = mapped_x(points[i, 0], field), points[i, 1], points[i, 2]
        if release_serves(px, py, pz, field):
            out[i, 0] = 3
            continue
        flag = whole_body_cell(px, py, pz, field)[0]
        out[i, 2] = flag != 0 and flag != WAKE_GRID
        if flag != 1 and flag != WAKE_GRID:
            continue
        out[i, 0] = 1
        sid = complement_set(px, py, pz, field)[0]
        if sid >= 0:
            for q in range(field[COMP_MEM_OFF][sid], field[COMP_MEM_OFF][sid + 1]):
                out[i, 0] = 2
                out[i, 1] += _group_edges(px, py, pz, field, field[COMP_MEMBERS][q])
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
                    field[CLUSTER_ORIGIN][l0:l1],
                    field[CLUSTER_H][l0:l1],
                    field[CLUSTER_SHAPE][l0:l1],
                    field[CLUSTER_NODE_OFF][l0:l1],
                    field[CLUSTER_CELL_OFF][l0:l1],
                    field[CLUSTER_VALUES],
                    field[CLUSTER_FLAGS],
                )
            if not ok:
                out[i, 0] = 2
                out[i, 1] += _group_edges(px, py, pz, field, c)
    return out
