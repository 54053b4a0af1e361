"""Jitted influence kernels of constant-strength quadrilateral source and doublet panels.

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


@jit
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


@jit
def point_velocity(
    px, py, pz, corners, centroids, normals, areas, sizes, sigma, mu, far_factor, core_ratio, qinf
):
    """Total velocity (m/s) at one point: free stream plus every panel's source and doublet.

    Parameters
    ----------
    px, py, pz : float
        Field point, m.
    corners : (N, 4, 3); centroids, normals : (N, 3); areas, sizes : (N,)
        Panel geometry (body panels and wake panels together), m.
    sigma, mu : (N,) float64
        Source (m/s) and doublet (m²/s) strengths; wake panels have ``sigma = 0``.
    far_factor, core_ratio : float
        Far-field switch (panel sizes) and regularisation core (fraction of panel size).
    qinf : (3,) float64
        Free stream, m/s.
    """
    u = qinf[0]
    v = qinf[1]
    w = qinf[2]
    ff2 = far_factor * far_factor
    for j in range(corners.shape[0]):
        dx = px - centroids[j, 0]
        dy = py - centroids[j, 1]
        dz = pz - centroids[j, 2]
        if far_factor > 0.0 and dx * dx + dy * dy + dz * dz > ff2 * sizes[j] * sizes[j]:
            us, vs, ws, ud, vd, wd = point_panel_velocities(
                px, py, pz, centroids[j], normals[j], areas[j]
            )
        else:
            us, vs, ws, ud, vd, wd = quad_velocities(
                px, py, pz, corners[j], normals[j], core_ratio * sizes[j]
            )
        s = sigma[j]
        m = mu[j]
        u += s * us + m * ud
        v += s * vs + m * vd
        w += s * ws + m * wd
    return u, v, w


@jit(parallel=True)
def field_velocity(
    points, corners, centroids, normals, areas, sizes, sigma, mu, far_factor, core_ratio, qinf
):
    """Total velocity at many points, (M, 3) m -> (M, 3) m/s; see :func:`point_velocity`."""
    m = points.shape[0]
    out = np.empty((m, 3))
    for i in prange(m):
        u, v, w = point_velocity(
            points[i, 0],
            points[i, 1],
            points[i, 2],
            corners,
            centroids,
            normals,
            areas,
            sizes,
            sigma,
            mu,
            far_factor,
            core_ratio,
            qinf,
        )
        out[i, 0] = u
        out[i, 1] = v
        out[i, 2] = w
    return out


@jit(parallel=True)
def solid_angle_sum(points, corners):
    """Sum of the doublet potentials of unit-strength panels: +1 inside a closed outward
    surface, 0 outside, +1/2 on it (the point-in-body test), (M,)."""
    m = points.shape[0]
    out = np.empty(m)
    for i in prange(m):
        acc = 0.0
        for j in range(corners.shape[0]):
            acc += quad_solid_angle(points[i, 0], points[i, 1], points[i, 2], corners[j])
        out[i] = -acc / FOUR_PI
    return out


# --------------------------------------------------------------------------------------
# Edge-based field velocity.  Adjacent panels share their edges, so the vortex-ring
# segments and the source log terms of a solved mesh can be summed per unique edge (net
# circulation, net source vector) and the corner distances per unique vertex: about half
# the work of the panel-by-panel sum, with the same result (core 0: to round-off).
# --------------------------------------------------------------------------------------


@jit
def vertex_offset(px, py, pz, verts, vcore2, scratch, v):
    """Fill row ``v`` of ``scratch`` with P - v (3), |P - v| and sqrt(|P - v|² + core²)."""
    ax = px - verts[v, 0]
    ay = py - verts[v, 1]
    az = pz - verts[v, 2]
    r2 = ax * ax + ay * ay + az * az
    scratch[v, 0] = ax
    scratch[v, 1] = ay
    scratch[v, 2] = az
    scratch[v, 3] = math.sqrt(r2)
    scratch[v, 4] = math.sqrt(r2 + vcore2[v])


@jit
def vertex_offsets(px, py, pz, verts, vcore2, scratch):
    """:func:`vertex_offset` for every vertex: ``scratch`` (V, 5)."""
    for v in range(verts.shape[0]):
        vertex_offset(px, py, pz, verts, vcore2, scratch, v)


@jit
def edge_sum(scratch, edges, elen, ecore2, gamma, esrc, e0, e1):
    """Sum over edges e0 .. e1-1 of the source log terms and vortex segments, times 4 pi
    (m/s); ``scratch`` holds the vertex offsets of :func:`vertex_offsets`."""
    u = 0.0
    v = 0.0
    w = 0.0
    for e in range(e0, e1):
        ia = edges[e, 0]
        ib = edges[e, 1]
        d = elen[e]
        ax = scratch[ia, 0]
        ay = scratch[ia, 1]
        az = scratch[ia, 2]
        bx = scratch[ib, 0]
        by = scratch[ib, 1]
        bz = scratch[ib, 2]
        ra = scratch[ia, 4]
        rb = scratch[ib, 4]
        den = ra + rb - d
        if den > 1e-14 * d:
            lg = math.log((ra + rb + d) / den)
            u += lg * esrc[e, 0]
            v += lg * esrc[e, 1]
            w += lg * esrc[e, 2]
        g = gamma[e]
        if g != 0.0:
            cx = ay * bz - az * by
            cy = az * bx - ax * bz
            cz = ax * by - ay * bx
            c2 = cx * cx + cy * cy + cz * cz + ecore2[e]
            if c2 > (1e-12 * d) ** 2 and ra > 0.0 and rb > 0.0:
                # r0 = b_vertex - a_vertex = (P - a) - (P - b)
                ex = ax - bx
                ey = ay - by
                ez = az - bz
                f = (
                    g
                    * (
                        ex * (ax / ra - bx / rb)
                        + ey * (ay / ra - by / rb)
                        + ez * (az / ra - bz / rb)
                    )
                    / c2
                )
                u += f * cx
                v += f * cy
                w += f * cz
    return u, v, w


@jit
def source_sum(scratch, squads, ssrc, s0, s1):
    """Sum over source panels s0 .. s1-1 of solid angle x sigma n, times 4 pi (m/s)."""
    u = 0.0
    v = 0.0
    w = 0.0
    for s in range(s0, s1):
        i0 = squads[s, 0]
        i1 = squads[s, 1]
        i2 = squads[s, 2]
        i3 = squads[s, 3]
        # vectors from P to the corners are -(P - c)
        ax = -scratch[i0, 0]
        ay = -scratch[i0, 1]
        az = -scratch[i0, 2]
        bx = -scratch[i1, 0]
        by = -scratch[i1, 1]
        bz = -scratch[i1, 2]
        cx = -scratch[i2, 0]
        cy = -scratch[i2, 1]
        cz = -scratch[i2, 2]
        dx = -scratch[i3, 0]
        dy = -scratch[i3, 1]
        dz = -scratch[i3, 2]
        ra = scratch[i0, 3]
        rb = scratch[i1, 3]
        rc = scratch[i2, 3]
        rd = scratch[i3, 3]
        ab = ax * bx + ay * by + az * bz
        ac = ax * cx + ay * cy + az * cz
        ad = ax * dx + ay * dy + az * dz
        bc = bx * cx + by * cy + bz * cz
        cd = cx * dx + cy * dy + cz * dz
        n1 = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
        d1 = ra * rb * rc + ab * rc + ac * rb + bc * ra
        n2 = ax * (cy * dz - cz * dy) + ay * (cz * dx - cx * dz) + az * (cx * dy - cy * dx)
        d2 = ra * rc * rd + ac * rd + ad * rc + cd * ra
        if n1 == 0.0 and d1 <= 0.0:
            n1 = 0.0
            d1 = 1.0
        if n2 == 0.0 and d2 <= 0.0:
            n2 = 0.0
            d2 = 1.0
        # the two half-angles add as the arguments of (d1 + i n1)(d2 + i n2): one atan2
        omega = -2.0 * math.atan2(n1 * d2 + n2 * d1, d1 * d2 - n1 * n2)
        u += omega * ssrc[s, 0]
        v += omega * ssrc[s, 1]
        w += omega * ssrc[s, 2]
    return u, v, w


@jit
def edge_point_velocity(
    px, py, pz, verts, vcore2, edges, elen, ecore2, gamma, esrc, squads, ssrc, qinf, scratch
):
    """Total velocity (m/s) at P from edge and vertex tables (see ``icecore.flow.field``).

    Parameters
    ----------
    verts : (V, 3) float64
        Unique mesh vertices (body and wake), m.
    vcore2 : (V,) float64
        Squared regularisation core at each vertex, m².
    edges : (E, 2) int64
        Unique edges as vertex pairs (a -> b).
    elen, ecore2 : (E,) float64
        Edge length (m) and squared core × length² (m⁴) for the vortex segment.
    gamma : (E,) float64
        Net vortex-ring circulation on each edge, a -> b, m²/s.
    esrc : (E, 3) float64
        Net source in-plane vector on each edge: sum over its panels of
        sigma (e x n) / |e| (m/s per unit length).
    squads : (S, 4) int64; ssrc : (S, 3) float64
        Corner vertices of each source panel and sigma × normal (m/s).
    qinf : (3,) float64
        Free stream, m/s.
    scratch : (V, 5) float64
        Work array (one per thread).
    """
    vertex_offsets(px, py, pz, verts, vcore2, scratch)
    u, v, w = edge_sum(scratch, edges, elen, ecore2, gamma, esrc, 0, edges.shape[0])
    us, vs, ws = source_sum(scratch, squads, ssrc, 0, squads.shape[0])
    return qinf[0] + (u + us) / FOUR_PI, qinf[1] + (v + vs) / FOUR_PI, qinf[2] + (w + ws) / FOUR_PI


@jit(parallel=True)
def edge_field_velocity(
    points, verts, vcore2, edges, elen, ecore2, gamma, esrc, squads, ssrc, qinf
):
    """Total velocity at many points (M, 3) m -> (M, 3) m/s; see :func:`edge_point_velocity`."""
    m = points.shape[0]
    out = np.empty((m, 3))
    nv = verts.shape[0]
    chunk = 64
    nchunks = (m + chunk - 1) // chunk
    for c in prange(nchunks):
        scratch = np.empty((nv, 5))
        for i in range(c * chunk, min(m, (c + 1) * chunk)):
            u, v, w = edge_point_velocity(
                points[i, 0],
                points[i, 1],
                points[i, 2],
                verts,
                vcore2,
                edges,
                elen,
                ecore2,
                gamma,
                esrc,
                squads,
                ssrc,
                qinf,
                scratch,
            )
            out[i, 0] = u
            out[i, 1] = v
            out[i, 2] = w
    return out


# --------------------------------------------------------------------------------------
# Tabulated perturbation velocity (the "fast" field): Catmull-Rom tricubic interpolation
# on nested uniform grids, the exact sum in cells flagged as too close to the body.
# --------------------------------------------------------------------------------------


@jit
def _cr_weights(t):
    t2 = t * t
    t3 = t2 * t
    return (
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    )


@jit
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
        1 where the interpolation does not meet the tolerance (use the exact sum).

    Returns
    -------
    (found, u, v, w) : (bool, float, float, float)
        ``found`` is False when no level holds P with a clean cell: evaluate exactly.
    """
    for lev in range(origin.shape[0]):
        hh = h[lev]
        fx = (px - origin[lev, 0]) / hh
        fy = (py - origin[lev, 1]) / hh
        fz = (pz - origin[lev, 2]) / hh
        nx = shape[lev, 0]
        ny = shape[lev, 1]
        nz = shape[lev, 2]
        # the 4-node stencil needs i-1 .. i+2 inside the level
        if not (
            fx >= 1.0
            and fy >= 1.0
            and fz >= 1.0
            and fx < nx - 2.0
            and fy < ny - 2.0
            and fz < nz - 2.0
        ):
            continue
        i = int(fx)
        j = int(fy)
        k = int(fz)
        cell = cell_off[lev] + (i * (ny - 1) + j) * (nz - 1) + k
        if flags[cell] != 0:
            return False, 0.0, 0.0, 0.0
        wx0, wx1, wx2, wx3 = _cr_weights(fx - i)
        wy0, wy1, wy2, wy3 = _cr_weights(fy - j)
        wz0, wz1, wz2, wz3 = _cr_weights(fz - k)
        u = 0.0
        v = 0.0
        w = 0.0
        base = node_off[lev]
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
        return True, u, v, w
    return False, 0.0, 0.0, 0.0


@jit
def body_velocity(px, py, pz, field, scratch):
    """Perturbation velocity of the body panels at P from a fast-field tuple (m/s).

    ``field`` is ``FastField.flat_args()`` (see :mod:`icecore.flow.fastfield`): the
    whole-body grid levels (0-6), the per-cluster grid levels (7-13) with the number of
    levels per cluster (14), the clusters' exact tables on shared vertices with their edge
    and source-panel offsets (15-25), the wake tables (26-35) and the free stream (36).
    The whole-body grid answers where it is clean; elsewhere each panel cluster answers from
    its own grid or, next to its own panels, with its exact sum.
    """
    found, u, v, w = grid_lookup(
        px, py, pz, field[0], field[1], field[2], field[3], field[4], field[5], field[6]
    )
    if found:
        return u, v, w
    clevels = field[14][0]
    e_off = field[24]
    s_off = field[25]
    u = 0.0
    v = 0.0
    w = 0.0
    offsets_ready = False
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
        if ok:
            u += uc
            v += vc
            w += wc
            continue
        if not offsets_ready:
            vertex_offsets(px, py, pz, field[15], field[16], scratch)
            offsets_ready = True
        ue, ve, we = edge_sum(
            scratch, field[17], field[18], field[19], field[20], field[21], e_off[c], e_off[c + 1]
        )
        us, vs, ws = source_sum(scratch, field[22], field[23], s_off[c], s_off[c + 1])
        u += (ue + us) / FOUR_PI
        v += (ve + vs) / FOUR_PI
        w += (we + ws) / FOUR_PI
    return u, v, w


@jit
def fast_point_velocity(px, py, pz, field, body_scratch, wake_scratch):
    """Total velocity at P (m/s): free stream + body part (:func:`body_velocity`) + the
    exact Kutta-wake sum.  ``body_scratch`` (Vb, 5), ``wake_scratch`` (Vw, 5)."""
    u, v, w = body_velocity(px, py, pz, field, body_scratch)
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
    q = field[36]
    return q[0] + u + uw, q[1] + v + vw, q[2] + w + ww


@jit(parallel=True)
def fast_field_velocity(points, field):
    """:func:`fast_point_velocity` at many points (M, 3) -> (M, 3) m/s."""
    m = points.shape[0]
    out = np.empty((m, 3))
    nb = field[15].shape[0]
    nw = field[26].shape[0]
    chunk = 64
    for c in prange((m + chunk - 1) // chunk):
        bs = np.empty((nb, 5))
        ws = np.empty((nw, 5))
        for i in range(c * chunk, min(m, (c + 1) * chunk)):
            u, v, w = fast_point_velocity(points[i, 0], points[i, 1], points[i, 2], field, bs, ws)
            out[i, 0] = u
            out[i, 1] = v
            out[i, 2] = w
    return out


# --------------------------------------------------------------------------------------
# Tree sum for tabulating the fast field: a panel cluster far from the point acts through
# its multipole expansion (monopole, dipole, quadrupole of its sources and doublets), a
# near one through its exact edge and source sums.
# --------------------------------------------------------------------------------------


@jit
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


@jit
def tree_point_velocity(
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
):
    """Perturbation velocity (m/s) at P of clusters c0 .. c1-1: exact where
    ``|P - centre|² <= theta2 * radius2`` of the cluster, by its expansion beyond.

    The tables are the clusters' exact tables on one vertex numbering (cluster c owns
    edges ``e_off[c]:e_off[c+1]``, source panels ``s_off[c]:s_off[c+1]`` and the vertices
    ``v_list[v_off[c]:v_off[c+1]]``); ``centres`` (C, 3) m, ``radius2`` (C,) m², ``coef``
    (C, 10) as in :func:`cluster_multipole_velocity`; ``scratch`` (V, 5)."""
    u = 0.0
    v = 0.0
    w = 0.0
    for c in range(c0, c1):
        dx = px - centres[c, 0]
        dy = py - centres[c, 1]
        dz = pz - centres[c, 2]
        if dx * dx + dy * dy + dz * dz > theta2 * radius2[c]:
            uc, vc, wc = cluster_multipole_velocity(px, py, pz, centres[c], coef[c])
            u += uc
            v += vc
            w += wc
            continue
        for k in range(v_off[c], v_off[c + 1]):
            vertex_offset(px, py, pz, verts, vcore2, scratch, v_list[k])
        ue, ve, we = edge_sum(scratch, edges, elen, ecore2, gamma, esrc, e_off[c], e_off[c + 1])
        us, vs, ws = source_sum(scratch, squads, ssrc, s_off[c], s_off[c + 1])
        u += (ue + us) / FOUR_PI
        v += (ve + vs) / FOUR_PI
        w += (we + ws) / FOUR_PI
    return u, v, w


@jit(parallel=True)
def tree_field_velocity(
    points,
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
):
    """:func:`tree_point_velocity` at many points (M, 3) -> (M, 3) m/s."""
    m = points.shape[0]
    out = np.empty((m, 3))
    nv = verts.shape[0]
    chunk = 64
    for b in prange((m + chunk - 1) // chunk):
        scratch = np.empty((nv, 5))
        for i in range(b * chunk, min(m, (b + 1) * chunk)):
            u, v, w = tree_point_velocity(
                points[i, 0],
                points[i, 1],
                points[i, 2],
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
            )
            out[i, 0] = u
            out[i, 1] = v
            out[i, 2] = w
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
    sigma : (N,) float64
        Source strengths, m/s.
    col_bounds : (T + 1,) int64
        Column ranges worked on in parallel, each with its own row accumulator.

    Returns
    -------
    dc : (nnz,) float64
        ``C_ij`` minus the point-doublet potential of :func:`point_potential_sum` (which
        leaves out ``j == self_index[i]`` and coincident points).
    b_sigma : (M,) float64
        Sum over each row of (``B_ij`` minus the point-source potential) × ``sigma_j``, m²/s.
    """
    m = colloc.shape[0]
    nnz = indices.shape[0]
    nt = col_bounds.shape[0] - 1
    dc = np.empty(nnz)
    b_part = np.zeros((nt, m))
    ff2 = far_factor * far_factor
    for t in prange(nt):
        for j in range(col_bounds[t], col_bounds[t + 1]):
            sj = sigma[j]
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
                b_part[t, i] += (s - ps) * sj
    b_sigma = np.zeros(m)
    for t in range(nt):
        for i in range(m):
            b_sigma[i] += b_part[t, i]
    return dc, b_sigma


@jit(parallel=True)
def point_potential_sum(points, self_index, centroids, q, a):
    """Potential of point sources and point doublets at many points, every pair summed.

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
    q : (N,) float64
        Point-source strengths, m³/s.
    a : (N, 3) float64
        Point-doublet moments, m⁴/s.

    Returns
    -------
    phi : (M,) float64
        Potential, m²/s.
    """
    m = points.shape[0]
    n = centroids.shape[0]
    out = np.empty(m)
    # Blocks of 32 points against one source at a time, the points innermost: the inner
    # loop carries no reduction, so LLVM vectorises it (3-4x the point-by-point loop, same
    # sums in the same order).
    blk = 32
    src = np.empty((7, n))
    for j in range(n):
        src[0, j] = centroids[j, 0]
        src[1, j] = centroids[j, 1]
        src[2, j] = centroids[j, 2]
        src[3, j] = q[j]
        src[4, j] = a[j, 0]
        src[5, j] = a[j, 1]
        src[6, j] = a[j, 2]
    for b in prange((m + blk - 1) // blk):
        i0 = b * blk
        cnt = min(m, i0 + blk) - i0
        acc = np.zeros(blk)
        tx = np.full(blk, np.inf)  # padding points sit at infinity: they add 0
        ty = np.zeros(blk)
        tz = np.zeros(blk)
        skip = np.full(blk, -1)
        for t in range(cnt):
            tx[t] = points[i0 + t, 0]
            ty[t] = points[i0 + t, 1]
            tz[t] = points[i0 + t, 2]
            skip[t] = self_index[i0 + t]
        for j in range(n):
            cx = src[0, j]
            cy = src[1, j]
            cz = src[2, j]
            qj = src[3, j]
            ax = src[4, j]
            ay = src[5, j]
            az = src[6, j]
            for t in range(blk):
                dx = tx[t] - cx
                dy = ty[t] - cy
                dz = tz[t] - cz
                r2 = dx * dx + dy * dy + dz * dz
                ir = 1.0 / math.sqrt(r2)
                if r2 == 0.0 or skip[t] == j:
                    ir = 0.0
                acc[t] += (qj + (dx * ax + dy * ay + dz * az) * ir * ir) * ir
        for t in range(cnt):
            out[i0 + t] = -acc[t] / FOUR_PI
    return out
