"""Jitted kernels that fill the fast field's tables: the tree sum at many points, LANES at
a time (:func:`tree_field_velocity`, vectorised over the points, with a near cluster's
part from the cluster tier where it is clean), and the grids' own interpolated values at
cell centres for their checks (:func:`grid_cell_values`, :func:`cell_centre_values`,
:func:`mark_stencils`).  The tables' lookups are :mod:`icecore.flow.kernels.tables`, the
point-by-point tree sum :mod:`icecore.flow.kernels.tree`.
"""

from __future__ import annotations

import math

import numpy as np

from icecore._jit import jit, prange
from icecore.flow.kernels.influence import FOUR_PI
from icecore.flow.kernels.tables import grid_locate, grid_lookup, interpolate
from icecore.flow.kernels.tree import cluster_multipole_velocity
from icecore.flow.kernels.velocity import (
    SERIES_BELOW,
    atan_series,
    log_ratio_series,
    quad_half_angles,
)

#: Points a tabulation's tree sum takes together (:func:`tree_field_velocity`): each
#: panel's terms for up to 32 points in one loop over the points, which LLVM vectorises
#: (a loop of 8 or 16 it unrolls instead; measured 2.4-2.6x the point-by-point tree sum
#: next to the wing, equal to it to rounding).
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
    first ``nl`` lanes and every strength set into ``acc`` (K, 3, LANES), times 4 pi.  Its
    temporaries are its own: LLVM vectorises a loop over the lanes only where it can tell
    what the loop writes from what it reads."""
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
    ``packed`` (4, LANES), ``acc_e``, ``acc_s`` (K, 3, LANES) and ``lanes`` (13, LANES: a
    point's coordinates, its tier level, cell coordinates and cell, its clean sets, whether
    the cluster is near, its packed lane) are work space."""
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
