"""Jitted cluster-tree sums of a solved mesh's body: a panel cluster far from the point acts
through its multipole expansion (monopole, dipole, quadrupole of its sources and
doublets), a near one through its exact edge and source sums, point by point
(:func:`tree_point_velocities`, for K strength sets at once; the flight's sum of the rest
of an aircraft, :func:`icecore.flow.kernels.tables.rest_velocity`).  The tabulation's
sums, many points at a time, are :mod:`icecore.flow.kernels.tabulate`; the Python side
(clusters, coefficients) is :class:`icecore.flow.fastfield.ClusterTree`.
"""

from __future__ import annotations

import math

import numpy as np

from icecore._jit import jit, prange
from icecore.flow.kernels.influence import FOUR_PI
from icecore.flow.kernels.velocity import (
    edge_terms,
    offset_solid_angle,
    vertex_offset,
    vertex_offsets,
    work_chunk,
)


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


@jit(parallel=True)
def sets_field_velocity(
    points, verts, vcore2, edges, elen, ecore2, gamma, esrc, squads, ssrc, qinf
):
    """Exact velocity (M, K, 3) m/s at ``points`` (M, 3) m of K strength sets on one
    geometry: :func:`~icecore.flow.kernels.velocity.edge_field_velocity` of each set
    (``gamma`` (E, K), ``esrc`` (E, K, 3), ``ssrc`` (S, K, 3), free streams ``qinf``
    (K, 3)), to the bit, with each point's vertex offsets and edge terms evaluated once
    for all sets (the unit solutions' wakes share their geometry)."""
    m = points.shape[0]
    nk = gamma.shape[1]
    nv = verts.shape[0]
    out = np.empty((m, nk, 3))
    chunk = work_chunk(m)
    for c in prange((m + chunk - 1) // chunk):
        scratch = np.empty((nv, 5))
        acc_e = np.empty((nk, 3))
        acc_s = np.empty((nk, 3))
        for i in range(c * chunk, min(m, (c + 1) * chunk)):
            vertex_offsets(points[i, 0], points[i, 1], points[i, 2], verts, vcore2, scratch)
            acc_e[:, :] = 0.0
            acc_s[:, :] = 0.0
            _edge_sums(scratch, edges, elen, ecore2, gamma, esrc, 0, edges.shape[0], acc_e)
            _source_sums(scratch, squads, ssrc, 0, squads.shape[0], acc_s)
            for k in range(nk):
                out[i, k, 0] = qinf[k, 0] + (acc_e[k, 0] + acc_s[k, 0]) / FOUR_PI
                out[i, k, 1] = qinf[k, 1] + (acc_e[k, 1] + acc_s[k, 1]) / FOUR_PI
                out[i, k, 2] = qinf[k, 2] + (acc_e[k, 2] + acc_s[k, 2]) / FOUR_PI
    return out
