"""Jitted field-velocity kernels: the exact velocity of a solved panel mesh at field points.

Two equivalent sums (tested against each other in ``tests/unit/test_flow_kernels.py``):
panel by panel (:func:`point_velocity`, :func:`field_velocity`, over the one-panel kernels
of :mod:`icecore.flow.kernels.influence`), and per unique edge and vertex
(:func:`edge_point_velocity`, :func:`edge_field_velocity`, over the tables of
:mod:`icecore.flow.field`).  Also the solid-angle sum that tells inside from outside.
The sign conventions and the near-edge regularisation are those of
:mod:`icecore.flow.kernels.influence`.
"""

from __future__ import annotations

import math

import numpy as np

from icecore._jit import jit, prange
from icecore.flow.kernels.influence import (
    FOUR_PI,
    point_panel_velocities,
    quad_solid_angle,
    quad_velocities,
)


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


@jit(refcount=False)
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


@jit(refcount=False)
def vertex_offsets(px, py, pz, verts, vcore2, scratch):
    """:func:`vertex_offset` for every vertex: ``scratch`` (V, 5)."""
    for v in range(verts.shape[0]):
        vertex_offset(px, py, pz, verts, vcore2, scratch, v)


#: Where an edge's log term and a source panel's solid angle are small, the tabulation's
#: sums over many points (:mod:`icecore.flow.kernels.tabulate`) take their series in place
#: of libm's ``log`` and ``atan2``: below this ratio (an edge's length to its vertices'
#: summed distances; a half-angle's tangent) eight terms leave out less than 1e-17 of the
#: value, under its rounding, and the loops vectorise.  The point-by-point sums keep libm:
#: there the branch between the two cost more than the series saved (the exact sum at
#: half its speed).
SERIES_BELOW = 0.1


@jit(refcount=False)
def log_ratio_series(x):
    """log((1 + x) / (1 - x)) = 2 atanh(x) for 0 <= x <= :data:`SERIES_BELOW`, its series
    to x^15."""
    y = x * x
    p = (1.0 / 15.0) * y + 1.0 / 13.0
    p = p * y + 1.0 / 11.0
    p = p * y + 1.0 / 9.0
    p = p * y + 1.0 / 7.0
    p = p * y + 1.0 / 5.0
    p = p * y + 1.0 / 3.0
    p = p * y + 1.0
    return 2.0 * x * p


@jit(refcount=False)
def atan_series(t):
    """atan(t) for |t| <= :data:`SERIES_BELOW`, its series to t^15."""
    y = t * t
    p = (-1.0 / 15.0) * y + 1.0 / 13.0
    p = p * y - 1.0 / 11.0
    p = p * y + 1.0 / 9.0
    p = p * y - 1.0 / 7.0
    p = p * y + 1.0 / 5.0
    p = p * y - 1.0 / 3.0
    p = p * y + 1.0
    return t * p


@jit(refcount=False)
def edge_terms(scratch, edges, elen, ecore2, e):
    """The geometry of edge e seen from P, per unit strength: its source log term ``lg``
    (0 where P is on the edge's line) and its vortex segment ``f`` (cx, cy, cz) per unit
    circulation (0 inside the cut-off), from the vertex offsets in ``scratch``
    (:func:`vertex_offsets`).  The one- and the many-strength-set sums share it."""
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
    lg = math.log((ra + rb + d) / den) if den > 1e-14 * d else 0.0
    cx = ay * bz - az * by
    cy = az * bx - ax * bz
    cz = ax * by - ay * bx
    c2 = cx * cx + cy * cy + cz * cz + ecore2[e]
    f = 0.0
    if c2 > (1e-12 * d) ** 2 and ra > 0.0 and rb > 0.0:
        # r0 = b_vertex - a_vertex = (P - a) - (P - b)
        ex = ax - bx
        ey = ay - by
        ez = az - bz
        f = (ex * (ax / ra - bx / rb) + ey * (ay / ra - by / rb) + ez * (az / ra - bz / rb)) / c2
    return lg, f, cx, cy, cz


@jit(refcount=False)
def edge_sum(scratch, edges, elen, ecore2, gamma, esrc, e0, e1):
    """Sum over edges e0 .. e1-1 of the source log terms and vortex segments, times 4 pi
    (m/s); ``scratch`` holds the vertex offsets of :func:`vertex_offsets`."""
    u = 0.0
    v = 0.0
    w = 0.0
    for e in range(e0, e1):
        lg, f, cx, cy, cz = edge_terms(scratch, edges, elen, ecore2, e)
        g = gamma[e] * f
        u += lg * esrc[e, 0] + g * cx
        v += lg * esrc[e, 1] + g * cy
        w += lg * esrc[e, 2] + g * cz
    return u, v, w


@jit(inline="always")
def quad_half_angles(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ra, rb, rc, rd):
    """The solid angle of a quad seen from P as -2 atan2(y, x): (y, x), from the vectors
    from P to its corners (a .. d) and their lengths (ra .. rd).  The quad's two triangles'
    half-angles add as the arguments of (d1 + i n1)(d2 + i n2)."""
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
    return n1 * d2 + n2 * d1, d1 * d2 - n1 * n2


@jit(refcount=False)
def offset_solid_angle(scratch, i0, i1, i2, i3):
    """Solid angle (sr, signed) of the quad with vertices i0 .. i3 seen from P, from the
    vertex offsets in ``scratch`` (:func:`vertex_offsets`)."""
    # vectors from P to the corners are -(P - c)
    y, x = quad_half_angles(
        -scratch[i0, 0],
        -scratch[i0, 1],
        -scratch[i0, 2],
        -scratch[i1, 0],
        -scratch[i1, 1],
        -scratch[i1, 2],
        -scratch[i2, 0],
        -scratch[i2, 1],
        -scratch[i2, 2],
        -scratch[i3, 0],
        -scratch[i3, 1],
        -scratch[i3, 2],
        scratch[i0, 3],
        scratch[i1, 3],
        scratch[i2, 3],
        scratch[i3, 3],
    )
    return -2.0 * math.atan2(y, x)


@jit(refcount=False)
def source_sum(scratch, squads, ssrc, s0, s1):
    """Sum over source panels s0 .. s1-1 of solid angle x sigma n, times 4 pi (m/s)."""
    u = 0.0
    v = 0.0
    w = 0.0
    for s in range(s0, s1):
        omega = offset_solid_angle(scratch, squads[s, 0], squads[s, 1], squads[s, 2], squads[s, 3])
        u += omega * ssrc[s, 0]
        v += omega * ssrc[s, 1]
        w += omega * ssrc[s, 2]
    return u, v, w


@jit(refcount=False)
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
        Net vector of each edge's log term: sum over its panels of (sigma + s x) nu,
        with nu = (e x n) / |e| the panel's in-plane edge normal and s its vortex sheet
        (m/s per unit length; :mod:`icecore.flow.field`).
    squads : (S, 4) int64; ssrc : (S, 3) float64
        Corner vertices of each panel with a source or a vortex sheet, and the vector of
        its solid angle, (sigma + s x) n (m/s).
    qinf : (3,) float64
        Free stream, m/s.
    scratch : (V, 5) float64
        Work array (one per thread).
    """
    vertex_offsets(px, py, pz, verts, vcore2, scratch)
    u, v, w = edge_sum(scratch, edges, elen, ecore2, gamma, esrc, 0, edges.shape[0])
    us, vs, ws = source_sum(scratch, squads, ssrc, 0, squads.shape[0])
    return qinf[0] + (u + us) / FOUR_PI, qinf[1] + (v + vs) / FOUR_PI, qinf[2] + (w + ws) / FOUR_PI


@jit(refcount=False)
def work_chunk(m):
    """Points a thread takes at a time out of ``m``: 64, or fewer so that a few dozen
    points still make some 32 pieces of work (a fill's few dozen points, each a panel sum
    of tens of microseconds, on one thread of two would cost twice their time; the thread
    count is not read here, so the kernels stay cacheable).  A point's value does not
    depend on it."""
    return max(1, min(64, m // 32))


@jit(parallel=True)
def edge_field_velocity(
    points, verts, vcore2, edges, elen, ecore2, gamma, esrc, squads, ssrc, qinf
):
    """Total velocity at many points (M, 3) m -> (M, 3) m/s; see :func:`edge_point_velocity`."""
    m = points.shape[0]
    out = np.empty((m, 3))
    nv = verts.shape[0]
    chunk = work_chunk(m)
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
