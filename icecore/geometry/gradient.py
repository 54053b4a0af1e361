"""Surface gradients of per-panel values on a panel mesh: the flow's surface velocity (the
gradient of the doublet strength) and the linear doublets of its field
(:mod:`icecore.flow.field`) read them.

The least-squares gradient is linear in the values, so it is kept as an operator,
:class:`SurfaceGradient`: each panel's gradient is a weighted sum of the differences to
its stencil's panels, ``grad[i] = sum_k coef[i, k] * (values[j[i, k]] - values[i])``.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from icecore.geometry.mesh import PanelMesh

__all__ = ["SurfaceGradient", "surface_gradient", "vertex_gradient"]


@dataclass(frozen=True, eq=False)
class SurfaceGradient:
    """The surface gradient of a mesh as a stencil and its weights.

    Attributes
    ----------
    j : (N, K) int64
        Each panel's stencil (its own index where a row is padding).
    coef : (N, K, 3) float64
        Weight of each stencil difference, 1/m (0 on padding).
    """

    j: np.ndarray
    coef: np.ndarray

    @classmethod
    def of(cls, mesh: PanelMesh) -> SurfaceGradient:
        """The gradient of :func:`surface_gradient` on ``mesh``: edge neighbours, and every
        panel sharing a vertex for a triangle (built once per mesh: the flows of one
        geometry share it)."""
        hit = _OF_MESH.get(mesh)
        if hit is None:
            hit = _OF_MESH[mesh] = cls._build(mesh)
        return hit

    @classmethod
    def _build(cls, mesh: PanelMesh) -> SurfaceGradient:
        j, coef = _edge_stencil(mesh)
        q = mesh.quads
        tri = np.any(q == np.roll(q, -1, axis=1), axis=1)
        if np.any(tri):
            jv, cv = _vertex_stencil(mesh)
            width = max(j.shape[1], jv.shape[1])
            j = _pad(j, width, -1)
            coef = _pad(coef, width, 0.0)
            j[tri] = _pad(jv, width, -1)[tri]
            coef[tri] = _pad(cv, width, 0.0)[tri]
            j = np.where(j >= 0, j, np.arange(mesh.n_panels)[:, None])
        return cls(np.ascontiguousarray(j), np.ascontiguousarray(coef))

    def __call__(self, values: np.ndarray) -> np.ndarray:
        """The gradient (N, 3) of per-panel ``values`` (N,)."""
        values = np.asarray(values, dtype=np.float64)
        return np.einsum("ikc,ik->ic", self.coef, values[self.j] - values[:, None])


_OF_MESH: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def surface_gradient(mesh: PanelMesh, values: np.ndarray) -> np.ndarray:
    """Surface gradient (n, 3) of a per-panel quantity by least squares over each panel's
    edge neighbours (:attr:`PanelMesh.neighbours`), rows weighted by 1 / distance.

    Each neighbour's centroid is unfolded about the shared edge into the panel's plane
    (rotated about the edge line, keeping its distance from the edge and its position
    along it), so the offsets follow the surface round a curved leading edge or onto a
    closed tip.  On a structured grid this is a central difference, one-sided at its
    edges.  The neighbour graph never crosses the Kutta trailing edge (a cut, where mu
    jumps) or a degenerate edge.

    A triangle (a quad with a collapsed edge: sphere poles, the corners of a closed wing
    tip) has only three edge neighbours, all but one on the same side, too few at a pole
    where the flow stagnates: there the stencil is every panel sharing a vertex
    (:func:`vertex_gradient`), which keeps the sphere's pole error at its old value
    (max |Cp - exact| 0.0026 at 2048 panels instead of 0.0042).

    Why edges elsewhere, not every panel sharing a vertex: on an 18-panel section the
    diagonal neighbours round the nose bias the chordwise gradient, and the pressure CL of
    the Katz & Plotkin program 14 wing came out 0.486 against the circulation CL 0.459;
    with edge neighbours it is 0.465 (tests/validation/test_wing_flow.py).
    """
    return SurfaceGradient.of(mesh)(values)


def vertex_gradient(mesh: PanelMesh, values: np.ndarray) -> np.ndarray:
    """Surface gradient (n, 3) by least squares (rows weighted by 1 / distance) over the
    panels sharing a vertex with each panel (:attr:`PanelMesh.stencil`: never across the
    Kutta cut or onto a panel facing the other way), offsets projected into the panel's
    tangent plane and stretched back to their full length."""
    return SurfaceGradient(*_vertex_stencil(mesh))(values)


def _pad(a: np.ndarray, width: int, fill: float) -> np.ndarray:
    widths = [(0, 0), (0, width - a.shape[1])] + [(0, 0)] * (a.ndim - 2)
    return np.pad(a, widths, constant_values=fill)


def _edge_stencil(mesh: PanelMesh) -> tuple[np.ndarray, np.ndarray]:
    nb = mesh.neighbours
    own = np.arange(mesh.n_panels)[:, None]
    has = nb >= 0
    j = np.where(has, nb, own)
    a = mesh.corners  # edge k runs from corner k to corner k + 1
    e = np.roll(mesh.corners, -1, axis=1) - a
    elen = np.linalg.norm(e, axis=2)
    has &= elen > 0
    e = e / np.where(elen > 0, elen, 1.0)[..., None]
    c = mesh.centroids
    rq = c[j] - a
    along = np.einsum("ikc,ikc->ik", rq, e)
    off = np.linalg.norm(
        rq - along[..., None] * e, axis=2
    )  # neighbour's distance from the edge line
    # the direction in this panel's plane, perpendicular to the edge, away from this panel
    t = np.cross(e, mesh.normals[:, None, :])
    side = np.einsum("ikc,ikc->ik", c[:, None, :] - a, t)
    t = np.where((side > 0)[..., None], -t, t)
    tlen = np.linalg.norm(t, axis=2)
    t = t / np.where(tlen > 0, tlen, 1.0)[..., None]
    d = a + along[..., None] * e + off[..., None] * t - c[:, None, :]
    l = mesh.frames[:, 0]
    mvec = mesh.frames[:, 1]
    dl = np.einsum("ikc,ic->ik", d, l)
    dm = np.einsum("ikc,ic->ik", d, mvec)
    dist = np.hypot(dl, dm)
    wgt = np.where(has & (dist > 0), 1.0 / np.where(dist > 0, dist, 1.0), 0.0)
    return j, _lsq_weights(dl * wgt, dm * wgt, wgt, l, mvec)


def _vertex_stencil(mesh: PanelMesh) -> tuple[np.ndarray, np.ndarray]:
    nb = mesh.stencil
    own = np.arange(mesh.n_panels)[:, None]
    has = nb >= 0
    j = np.where(has, nb, own)
    d = mesh.centroids[j] - mesh.centroids[:, None, :]
    l = mesh.frames[:, 0]
    mvec = mesh.frames[:, 1]
    dl = np.einsum("ikc,ic->ik", d, l)
    dm = np.einsum("ikc,ic->ik", d, mvec)
    dist = np.linalg.norm(d, axis=2)
    tang = np.hypot(dl, dm)
    scale = np.where(tang > 0, dist / np.where(tang > 0, tang, 1.0), 0.0)
    wgt = np.where(has & (dist > 0), 1.0 / np.where(dist > 0, dist, 1.0), 0.0)
    return j, _lsq_weights(dl * scale * wgt, dm * scale * wgt, wgt, l, mvec)


#: A stencil whose offsets all lie within this sine of one direction sees that direction
#: only (a panel between two cuts, whose neighbours are the two along the strip between
#: them): its gradient is taken along that direction alone.
ONE_DIRECTION_SINE = 0.02


def _lsq_weights(dl, dm, wgt, l, mvec):
    """Weights (n, K, 3) of the tangential least-squares gradient from weighted offset
    rows (n, K) ``dl``, ``dm`` (in the frame l, m), each row's value difference to be
    multiplied by ``wgt``; a tiny ridge keeps a one-direction stencil finite.

    A stencil that sees one direction only (:data:`ONE_DIRECTION_SINE`) gets the
    least-squares gradient along it and none across it: between two body lines that
    close on a tail's apex, the two neighbours along the strip are a hair off its axis,
    and the two-direction solve would read the strip's own change along it as a
    gradient across it, divided by that hair."""
    a11 = (dl * dl).sum(1)
    a12 = (dl * dm).sum(1)
    a22 = (dm * dm).sum(1)
    reg = 1e-12 * (a11 + a22 + 1e-300)
    det = (a11 + reg) * (a22 + reg) - a12 * a12
    wl = ((a22 + reg)[:, None] * dl - a12[:, None] * dm) * wgt / det[:, None]
    wm = ((a11 + reg)[:, None] * dm - a12[:, None] * dl) * wgt / det[:, None]
    # the stencil's main direction (u1, u2), the top eigenvector of its normal matrix
    theta = 0.5 * np.arctan2(2.0 * a12, a11 - a22)
    u1, u2 = np.cos(theta), np.sin(theta)
    length = np.hypot(dl, dm)
    across = np.abs(dl * u2[:, None] - dm * u1[:, None])
    one = np.all(across <= ONE_DIRECTION_SINE * length, axis=1) & np.any(length > 0, axis=1)
    if np.any(one):
        along = dl[one] * u1[one, None] + dm[one] * u2[one, None]
        lam = (along * along).sum(1)
        w = along * wgt[one] / np.where(lam > 0, lam, 1.0)[:, None]
        wl[one] = w * u1[one, None]
        wm[one] = w * u2[one, None]
    return wl[..., None] * l[:, None, :] + wm[..., None] * mvec[:, None, :]
