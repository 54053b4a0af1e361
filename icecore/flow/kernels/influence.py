"""Jitted influence kernels of constant-strength quadrilateral source and doublet panels.

One panel at one point (potentials, velocities, solid angle, the point-panel far field),
the dense influence matrices of the direct solve, and the matrix-free near-field pieces
of the iterative solver (:mod:`icecore.flow.linear`).  The field-velocity sums built on
these are in :mod:`icecore.flow.kernels.velocity`, the tabulated field in
:mod:`icecore.flow.kernels.tables`.  ``FOUR_PI`` and ``EDGE_EPS`` are defined here only.

Conventions (tested one by one in ``tests/unit/test_flow_kernels.py``):

* A panel is four corners ``c0..c3`` (m), ordered counter-clockwise seen from the side its
  unit normal ``n`` points to (outside the body).  A repeated corner makes a triangle; edges
  shorter than ``EDGE_EPS`` are skipped.
* Per unit strength, at a field point P:

  - doublet potential ``phi_D = -Omega / (4 pi)``, with Omega the solid angle the panel
    subtends at P, positive on the normal side; so ``phi_D -> -1/2`` just outside the panel
    and ``+1/2`` just inside, and the sum over a closed outward surface is ``+1`` inside the
    body and ``0`` outside.  The quad is split into the triangles (c0, c1, c2), (c0, c2, c3):
    adjacent panels share their straight edges, so the doublet sheet is watertight even when
    a panel is not planar.
  - source potential ``phi_S = -(1/4 pi) int dS / r`` (always negative).
  - doublet velocity = the velocity of a vortex ring of the same strength on the panel edges
    (Biot-Savart per edge), which is exactly ``grad phi_D``.
  - source velocity = ``(1/4 pi) [sum_k L_k nu_k + Omega n]``: the Hess-Smith log terms
    ``L_k = ln((r_k + r_k+1 + d_k) / (r_k + r_k+1 - d_k))`` along the outward in-plane
    edge normals ``nu_k``, plus the normal jump term.

* Far field: beyond ``far_factor`` panel sizes a panel acts as a point source and a point
  doublet of the same total strength (thesis eq. 2.29-2.31).
* Near-edge regularisation for the *field* velocity: a core ``delta = core_ratio * size``
  smooths the log terms (``r -> sqrt(r^2 + delta^2)``) and the vortex-ring edges
  (``|r1 x r2|^2 -> |r1 x r2|^2 + delta^2 d^2``), as vortex-lattice codes do, so the
  velocity stays bounded on edges and at vertices.  With ``core_ratio = 0`` the bare kernel
  is used and a point exactly on an edge line drops that edge's singular term (as Katz &
  Plotkin, XFLR5 and VSAERO do): the result is finite, never NaN.
"""

from __future__ import annotations

import math

import numpy as np

from icecore._jit import jit, prange

FOUR_PI = 4.0 * math.pi
EDGE_EPS = 1e-10


@jit
def _tri_solid_angle(ax, ay, az, ra, bx, by, bz, rb, cx, cy, cz, rc):
    """Signed solid angle of triangle (a, b, c) seen from the origin of the vectors a, b, c
    (van Oosterom & Strackee 1983), positive when the origin is on the side the
    counter-clockwise normal points to."""
    num = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
    den = (
        ra * rb * rc
        + (ax * bx + ay * by + az * bz) * rc
        + (ax * cx + ay * cy + az * cz) * rb
        + (bx * cx + by * cy + bz * cz) * ra
    )
    if num == 0.0 and den <= 0.0:
        # On the triangle's plane, inside or on an edge: the side is undefined; report 0
        # (the caller handles collocation points explicitly).
        return 0.0
    return -2.0 * math.atan2(num, den)


@jit(refcount=False)
def quad_solid_angle(px, py, pz, corners):
    """Solid angle (sr) that the quad ``corners`` (4, 3) subtends at P, positive on the normal side."""
    ax = corners[0, 0] - px
    ay = corners[0, 1] - py
    az = corners[0, 2] - pz
    bx = corners[1, 0] - px
    by = corners[1, 1] - py
    bz = corners[1, 2] - pz
    cx = corners[2, 0] - px
    cy = corners[2, 1] - py
    cz = corners[2, 2] - pz
    dx = corners[3, 0] - px
    dy = corners[3, 1] - py
    dz = corners[3, 2] - pz
    ra = math.sqrt(ax * ax + ay * ay + az * az)
    rb = math.sqrt(bx * bx + by * by + bz * bz)
    rc = math.sqrt(cx * cx + cy * cy + cz * cz)
    rd = math.sqrt(dx * dx + dy * dy + dz * dz)
    return _tri_solid_angle(ax, ay, az, ra, bx, by, bz, rb, cx, cy, cz, rc) + _tri_solid_angle(
        ax, ay, az, ra, cx, cy, cz, rc, dx, dy, dz, rd
    )


@jit
def quad_potentials(px, py, pz, corners, centroid, normal):
    """Exact source and doublet potentials of a unit-strength quad at P.

    Parameters
    ----------
    px, py, pz : float
        Field point, m.
    corners : (4, 3) float64
        Panel corners, m, counter-clockwise about ``normal``.
    centroid, normal : (3,) float64
        A point of the panel plane (m) and the unit outward normal.

    Returns
    -------
    phi_source, phi_doublet : float
        Potential per unit strength (m for the source, dimensionless for the doublet).
    """
    omega = quad_solid_angle(px, py, pz, corners)
    nx, ny, nz = normal[0], normal[1], normal[2]
    zloc = (px - centroid[0]) * nx + (py - centroid[1]) * ny + (pz - centroid[2]) * nz
    acc = 0.0
    for k in range(4):
        k1 = (k + 1) % 4
        ex = corners[k1, 0] - corners[k, 0]
        ey = corners[k1, 1] - corners[k, 1]
        ez = corners[k1, 2] - corners[k, 2]
        d = math.sqrt(ex * ex + ey * ey + ez * ez)
        if d < EDGE_EPS:
            continue
        # outward in-plane edge normal nu = e x n / |e|
        ux = (ey * nz - ez * ny) / d
        uy = (ez * nx - ex * nz) / d
        uz = (ex * ny - ey * nx) / d
        ax = px - corners[k, 0]
        ay = py - corners[k, 1]
        az = pz - corners[k, 2]
        bx = px - corners[k1, 0]
        by = py - corners[k1, 1]
        bz = pz - corners[k1, 2]
        ra = math.sqrt(ax * ax + ay * ay + az * az)
        rb = math.sqrt(bx * bx + by * by + bz * bz)
        den = ra + rb - d
        s = ax * ux + ay * uy + az * uz
        if den <= 1e-14 * d or s == 0.0:
            continue  # on the edge line: the term vanishes (s -> 0 faster than log grows)
        acc += s * math.log((ra + rb + d) / den)
    phi_s = (acc + zloc * omega) / FOUR_PI
    return phi_s, -omega / FOUR_PI


@jit
def quad_velocities(px, py, pz, corners, normal, core):
    """Source and doublet velocities of a unit-strength quad at P.

    Parameters
    ----------
    px, py, pz : float
        Field point, m.
    corners : (4, 3) float64
        Panel corners, m.
    normal : (3,) float64
        Unit outward normal.
    core : float
        Regularisation core, m (0: bare kernel).

    Returns
    -------
    (us, vs, ws, ud, vd, wd) : floats
        Velocity per unit source strength and per unit doublet strength, 1/m... times
        strength gives m/s.
    """
    core2 = core * core
    nx, ny, nz = normal[0], normal[1], normal[2]
    ax = np.empty(4)
    ay = np.empty(4)
    az = np.empty(4)
    r = np.empty(4)
    rc = np.empty(4)
    for k in range(4):
        ax[k] = px - corners[k, 0]
        ay[k] = py - corners[k, 1]
        az[k] = pz - corners[k, 2]
        r2 = ax[k] * ax[k] + ay[k] * ay[k] + az[k] * az[k]
        r[k] = math.sqrt(r2)
        rc[k] = math.sqrt(r2 + core2)
    us = 0.0
    vs = 0.0
    ws = 0.0
    ud = 0.0
    vd = 0.0
    wd = 0.0
    for k in range(4):
        k1 = (k + 1) % 4
        ex = corners[k1, 0] - corners[k, 0]
        ey = corners[k1, 1] - corners[k, 1]
        ez = corners[k1, 2] - corners[k, 2]
        d = math.sqrt(ex * ex + ey * ey + ez * ez)
        if d < EDGE_EPS:
            continue
        den = rc[k] + rc[k1] - d
        if den > 1e-14 * d:
            lg = math.log((rc[k] + rc[k1] + d) / den) / d
            us += lg * (ey * nz - ez * ny)
            vs += lg * (ez * nx - ex * nz)
            ws += lg * (ex * ny - ey * nx)
        # vortex segment c_k -> c_k1 seen from P: r1 = P - c_k, r2 = P - c_k1
        cx = ay[k] * az[k1] - az[k] * ay[k1]
        cy = az[k] * ax[k1] - ax[k] * az[k1]
        cz = ax[k] * ay[k1] - ay[k] * ax[k1]
        c2 = cx * cx + cy * cy + cz * cz + core2 * d * d
        if c2 <= (1e-12 * d) ** 2 or r[k] == 0.0 or r[k1] == 0.0:
            continue
        f = (
            ex * (ax[k] / r[k] - ax[k1] / r[k1])
            + ey * (ay[k] / r[k] - ay[k1] / r[k1])
            + ez * (az[k] / r[k] - az[k1] / r[k1])
        ) / c2
        ud += f * cx
        vd += f * cy
        wd += f * cz
    omega = _tri_solid_angle(
        -ax[0], -ay[0], -az[0], r[0], -ax[1], -ay[1], -az[1], r[1], -ax[2], -ay[2], -az[2], r[2]
    ) + _tri_solid_angle(
        -ax[0], -ay[0], -az[0], r[0], -ax[2], -ay[2], -az[2], r[2], -ax[3], -ay[3], -az[3], r[3]
    )
    us = (us + omega * nx) / FOUR_PI
    vs = (vs + omega * ny) / FOUR_PI
    ws = (ws + omega * nz) / FOUR_PI
    return us, vs, ws, ud / FOUR_PI, vd / FOUR_PI, wd / FOUR_PI


@jit
def point_panel_potentials(px, py, pz, centroid, normal, area):
    """Far-field potentials of a unit source and unit doublet of total strength ``area``."""
    rx = px - centroid[0]
    ry = py - centroid[1]
    rz = pz - centroid[2]
    r2 = rx * rx + ry * ry + rz * rz
    rr = math.sqrt(r2)
    rn = rx * normal[0] + ry * normal[1] + rz * normal[2]
    return -area / (FOUR_PI * rr), -area * rn / (FOUR_PI * r2 * rr)


@jit
def point_panel_velocities(px, py, pz, centroid, normal, area):
    """Far-field velocities of a unit point source and point doublet of strength ``area``."""
    rx = px - centroid[0]
    ry = py - centroid[1]
    rz = pz - centroid[2]
    r2 = rx * rx + ry * ry + rz * rz
    rr = math.sqrt(r2)
    inv3 = area / (FOUR_PI * r2 * rr)
    rn = rx * normal[0] + ry * normal[1] + rz * normal[2]
    inv5 = area / (FOUR_PI * r2 * r2 * rr)
    return (
        rx * inv3,
        ry * inv3,
        rz * inv3,
        (3.0 * rn * rx - r2 * normal[0]) * inv5,
        (3.0 * rn * ry - r2 * normal[1]) * inv5,
        (3.0 * rn * rz - r2 * normal[2]) * inv5,
    )


@jit(parallel=True)
def influence_matrices(colloc, self_index, corners, centroids, normals, areas, sizes, far_factor):
    """Doublet (C) and source (B) potential influence of every panel at every collocation point.

    Parameters
    ----------
    colloc : (M, 3) float64
        Collocation points, m.
    self_index : (M,) int64
        Panel on which collocation point i sits (-1: none).  Its doublet self-influence is
        set to +1/2 (the point is taken just inside the body) and its source term is
        evaluated in the panel plane.
    corners : (N, 4, 3); centroids, normals : (N, 3); areas (m²), sizes (m) : (N,)
        Panel geometry.
    far_factor : float
        Point source/doublet beyond this many panel sizes (0: never).

    Returns
    -------
    C, B : (M, N) float64
        Potential per unit doublet strength and per unit source strength (m).
    """
    m = colloc.shape[0]
    n = corners.shape[0]
    C = np.empty((m, n))
    B = np.empty((m, n))
    ff2 = far_factor * far_factor
    for i in prange(m):
        px = colloc[i, 0]
        py = colloc[i, 1]
        pz = colloc[i, 2]
        for j in range(n):
            dx = px - centroids[j, 0]
            dy = py - centroids[j, 1]
            dz = pz - centroids[j, 2]
            if far_factor > 0.0 and dx * dx + dy * dy + dz * dz > ff2 * sizes[j] * sizes[j]:
                s, dd = point_panel_potentials(px, py, pz, centroids[j], normals[j], areas[j])
            else:
                s, dd = quad_potentials(px, py, pz, corners[j], centroids[j], normals[j])
            if j == self_index[i]:
                dd = 0.5
            C[i, j] = dd
            B[i, j] = s
    return C, B


# --------------------------------------------------------------------------------------
# Matrix-free influence for the iterative solver (icecore.flow.linear).  The dense matrices
# of influence_matrices are split into a point-panel part over every pair (no storage) and
# a sparse correction, exact minus point, on the pairs within far_factor panel sizes: their
# sum is the dense matrix entry by entry, the far-field switch included.
# --------------------------------------------------------------------------------------


@jit
def _cell_range(x, r, lo, h, nc):
    """Cells i0 .. i1 (inclusive) of a uniform axis (origin lo, spacing h, nc cells) that
    the interval [x - r, x + r] touches."""
    i0 = int(math.floor((x - r - lo) / h))
    i1 = int(math.floor((x + r - lo) / h))
    return max(i0, 0), min(i1, nc - 1)


@jit
def _ball_rows(j, points, centres, radius, lo, h, dims, cell_start, cell_points, out, k0):
    """Rows within the ball of column j (see :func:`near_pattern`), written to ``out``
    from ``k0`` on when ``out`` is not empty; returns how many."""
    cx = centres[j, 0]
    cy = centres[j, 1]
    cz = centres[j, 2]
    r = radius[j]
    r2 = r * r
    x0, x1 = _cell_range(cx, r, lo[0], h, dims[0])
    y0, y1 = _cell_range(cy, r, lo[1], h, dims[1])
    z0, z1 = _cell_range(cz, r, lo[2], h, dims[2])
    write = out.shape[0] > 0
    k = 0
    for ix in range(x0, x1 + 1):
        for iy in range(y0, y1 + 1):
            for iz in range(z0, z1 + 1):
                c = (ix * dims[1] + iy) * dims[2] + iz
                for q in range(cell_start[c], cell_start[c + 1]):
                    i = cell_points[q]
                    dx = points[i, 0] - cx
                    dy = points[i, 1] - cy
                    dz = points[i, 2] - cz
                    if dx * dx + dy * dy + dz * dz <= r2:
                        if write:
                            out[k0 + k] = i
                        k += 1
    return k


@jit(parallel=True)
def near_pattern(points, centres, radius, lo, h, dims, cell_start, cell_points):
    """Sparse pattern, by columns, of the points within ``radius[j]`` of ``centres[j]``.

    Parameters
    ----------
    points : (M, 3) float64
        Points (rows), m, sorted into a uniform grid of cubic cells: cell
        ``(ix * dims[1] + iy) * dims[2] + iz`` holds the points
        ``cell_points[cell_start[c]:cell_start[c + 1]]``.
    centres : (N, 3) float64; radius : (N,) float64
        Ball of each column, m.
    lo : (3,) float64; h : float; dims : (3,) int64
        Grid origin (m), cell size (m), cells per axis.
    cell_start : (cells + 1,) int64; cell_points : (M,) int64
        The grid's point lists.

    Returns
    -------
    indptr : (N + 1,) int64; indices : (nnz,) int32
        CSC pattern: column j holds the rows ``indices[indptr[j]:indptr[j+1]]``, sorted,
        with ``|points_i - centres_j| <= radius_j``.
    """
    n = centres.shape[0]
    counts = np.zeros(n, dtype=np.int64)
    none = np.empty(0, dtype=np.int32)
    for j in prange(n):
        counts[j] = _ball_rows(
            j, points, centres, radius, lo, h, dims, cell_start, cell_points, none, 0
        )
    indptr = np.zeros(n + 1, dtype=np.int64)
    for j in range(n):
        indptr[j + 1] = indptr[j] + counts[j]
    indices = np.empty(indptr[n], dtype=np.int32)
    for j in prange(n):
        _ball_rows(
            j, points, centres, radius, lo, h, dims, cell_start, cell_points, indices, indptr[j]
        )
        indices[indptr[j] : indptr[j + 1]] = np.sort(indices[indptr[j] : indptr[j + 1]])
    return indptr, indices


@jit
def add_parts(part):
    """The sum over the first axis of ``part`` (T, M, K), in the parts' order: what the
    column ranges of a parallel sparse sum add up to, the same on any number of threads."""
    nt, m, nk = part.shape
    out = np.zeros((m, nk))
    for t in range(nt):
        for i in range(m):
            for c in range(nk):
                out[i, c] += part[t, i, c]
    return out


@jit(parallel=True)
def near_potential_entries(
    colloc,
    self_index,
    indptr,
    indices,
    corners,
    centroids,
    normals,
    areas,
    sizes,
    far_factor,
    sigma,
    col_bounds,
):
    """Near-field entries of C and B on a sparse pattern, as corrections to point panels.

    Parameters
    ----------
    colloc : (M, 3) float64
        Collocation points, m.
    self_index : (M,) int64
        Panel on which collocation point i sits (-1: none), as in :func:`influence_matrices`.
    indptr : (N + 1,) int64; indices : (nnz,) int32
        CSC pattern (:func:`near_pattern`): the rows i of column (panel) j are
        ``indices[indptr[j]:indptr[j+1]]``.
    corners : (N, 4, 3); centroids, normals : (N, 3); areas (m²), sizes (m) : (N,)
        Panel geometry.
    far_factor : float
        The dense matrices' switch: a pair beyond ``far_factor`` sizes of panel j is a point
        panel there too, so its correction is 0 (the pattern may hold a few such pairs).
    sigma : (N, K) float64
        K source distributions, m/s: the geometry of each pair is evaluated once for all.
    col_bounds : (T + 1,) int64
        Column ranges worked on in parallel, each with its own row accumulator.

    Returns
    -------
    dc : (nnz,) float64
        ``C_ij`` minus the point-doublet potential of :func:`point_potential_sum` (which
        leaves out ``j == self_index[i]`` and coincident points).
    b_sigma : (M, K) float64
        Sum over each row of (``B_ij`` minus the point-source potential) × ``sigma_j``, per
        distribution, m²/s.
    """
    m = colloc.shape[0]
    nnz = indices.shape[0]
    nk = sigma.shape[1]
    nt = col_bounds.shape[0] - 1
    dc = np.empty(nnz)
    b_part = np.zeros((nt, m, nk))
    ff2 = far_factor * far_factor
    for t in prange(nt):
        for j in range(col_bounds[t], col_bounds[t + 1]):
            lim = ff2 * sizes[j] * sizes[j]
            for k in range(indptr[j], indptr[j + 1]):
                i = indices[k]
                px = colloc[i, 0]
                py = colloc[i, 1]
                pz = colloc[i, 2]
                dx = px - centroids[j, 0]
                dy = py - centroids[j, 1]
                dz = pz - centroids[j, 2]
                r2 = dx * dx + dy * dy + dz * dz
                if j == self_index[i] or r2 == 0.0:
                    ps = 0.0
                    pd = 0.0
                else:
                    ps, pd = point_panel_potentials(px, py, pz, centroids[j], normals[j], areas[j])
                if far_factor > 0.0 and r2 > lim:
                    s = ps
                    dd = pd
                else:
                    s, dd = quad_potentials(px, py, pz, corners[j], centroids[j], normals[j])
                if j == self_index[i]:
                    dd = 0.5
                dc[k] = dd - pd
                ds = s - ps
                for c in range(nk):
                    b_part[t, i, c] += ds * sigma[j, c]
    return dc, add_parts(b_part)


@jit(parallel=True)
def point_potential_sum(points, self_index, centroids, q, a):
    """Potential of point sources and point doublets at many points, every pair summed,
    for K strength sets at once.

    ``phi_i = -(1/4 pi) sum_j [q_j / r + (r . a_j) / r^3]`` with ``r = points_i -
    centroids_j``, leaving out ``j == self_index[i]`` and coincident points: with
    ``q = sigma * area`` and ``a = mu * area * normal`` it is the point-panel part of
    ``B sigma + C mu`` (see :func:`point_panel_potentials`).

    Parameters
    ----------
    points : (M, 3) float64
        Field points, m.
    self_index : (M,) int64
        Source left out at each point (-1: none).
    centroids : (N, 3) float64
        Source positions, m.
    q : (K, N) float64
        Point-source strengths, m³/s, of each set.
    a : (K, N, 3) float64
        Point-doublet moments, m⁴/s, of each set.

    Returns
    -------
    phi : (K, M) float64
        Potential, m²/s, of each set.
    """
    m = points.shape[0]
    n = centroids.shape[0]
    nk = q.shape[0]
    out = np.empty((nk, m))
    # Blocks of 32 points against one source at a time, the points innermost: the inner
    # loops carry no reduction, so LLVM vectorises them (3-4x the point-by-point loop).
    # The offsets and 1/r of a pair serve every set: the square root and the division are
    # most of a pair's cost.
    blk = 32
    src = np.empty((3, n))
    for j in range(n):
        src[0, j] = centroids[j, 0]
        src[1, j] = centroids[j, 1]
        src[2, j] = centroids[j, 2]
    for b in prange((m + blk - 1) // blk):
        i0 = b * blk
        cnt = min(m, i0 + blk) - i0
        acc = np.zeros((nk, blk))
        tx = np.full(blk, np.inf)  # padding points sit at infinity: they add 0
        ty = np.zeros(blk)
        tz = np.zeros(blk)
        skip = np.full(blk, -1)
        rx = np.empty(blk)
        ry = np.empty(blk)
        rz = np.empty(blk)
        w = np.empty(blk)
        for t in range(cnt):
            tx[t] = points[i0 + t, 0]
            ty[t] = points[i0 + t, 1]
            tz[t] = points[i0 + t, 2]
            skip[t] = self_index[i0 + t]
        for j in range(n):
            cx = src[0, j]
            cy = src[1, j]
            cz = src[2, j]
            for t in range(blk):
                dx = tx[t] - cx
                dy = ty[t] - cy
                dz = tz[t] - cz
                r2 = dx * dx + dy * dy + dz * dz
                ir = 1.0 / math.sqrt(r2)
                if r2 == 0.0 or skip[t] == j:
                    ir = 0.0
                rx[t] = dx
                ry[t] = dy
                rz[t] = dz
                w[t] = ir
            for c in range(nk):
                qj = q[c, j]
                ax = a[c, j, 0]
                ay = a[c, j, 1]
                az = a[c, j, 2]
                for t in range(blk):
                    ir = w[t]
                    acc[c, t] += (qj + (rx[t] * ax + ry[t] * ay + rz[t] * az) * ir * ir) * ir
        for c in range(nk):
            for t in range(cnt):
                out[c, i0 + t] = -acc[c, t] / FOUR_PI
    return out


@jit(parallel=True)
def sparse_columns_product(indptr, indices, data, m, x, col_bounds):
    """``A @ x`` for a CSC matrix A (m, N) and K columns ``x`` (N, K).

    The column ranges ``col_bounds`` are worked on in parallel, each into its own
    accumulator, and the accumulators are added in their order: the sums do not depend on
    the number of threads.

    Parameters
    ----------
    indptr : (N + 1,) int; indices : (nnz,) int; data : (nnz,) float64
        The CSC arrays (rows of column j: ``indices[indptr[j]:indptr[j+1]]``).
    m : int
        Number of rows.
    x : (N, K) float64
    col_bounds : (T + 1,) int64
        Column ranges, 0 to N.

    Returns
    -------
    (m, K) float64
    """
    nk = x.shape[1]
    nt = col_bounds.shape[0] - 1
    part = np.zeros((nt, m, nk))
    for t in prange(nt):
        for j in range(col_bounds[t], col_bounds[t + 1]):
            for k in range(indptr[j], indptr[j + 1]):
                v = data[k]
                i = indices[k]
                for c in range(nk):
                    part[t, i, c] += v * x[j, c]
    return add_parts(part)
