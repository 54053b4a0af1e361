"""Edge and vertex tables of a solved flow, for the fast exact field-velocity kernel.

The body's doublet strength is taken as linear on each panel: its value at the panel's
centroid and the surface gradient there (:mod:`icecore.geometry.gradient`).  A linear doublet
panel is a vortex sheet of constant strength grad(mu) x n on the panel and a vortex
filament along its edges whose strength is mu there.  The sheet's velocity is the
strength crossed into the velocity of a unit source panel, which the source's own terms
already give: log terms along the edges and the panel's solid angle.  On an edge that two
panels share smoothly each side's filament takes its mu at the edge's midpoint, so the two
nearly cancel; across a cut (the Kutta trailing edge, a body's wake line) or an open edge
a panel keeps its centroid value, so the Kutta wake's trailing-edge segment cancels the
body's there as for constant panels.

Why not constant doublets: their edges are vortex filaments of strength delta mu, which a
point nearer the surface than a panel's width sees one by one, so the field there does
not converge as the panels shrink.  A centimetre ahead of a swept wing's nose it ripples
along the span with the strips, by 0.7 % U even with 48 strips a side; with linear
doublets by 0.03 % U (``docs/physics.md``, "The field next to the surface").

Summing the strengths of the panels that share an edge (the wake's included) leaves one
log and one Biot-Savart segment per unique edge, plus one solid angle per body panel.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field

import numpy as np

from icecore.flow.kernels.influence import EDGE_EPS
from icecore.flow.kernels.velocity import edge_field_velocity
from icecore.geometry.gradient import SurfaceGradient
from icecore.geometry.mesh import PanelMesh, panel_geometry

__all__ = ["FieldTables", "FieldTopology", "edge_widths"]


@dataclass(frozen=True, eq=False)
class FieldTables:
    """Arrays for :func:`icecore.flow.kernels.velocity.edge_point_velocity`, in its argument
    order."""

    verts: np.ndarray
    vcore2: np.ndarray
    edges: np.ndarray
    elen: np.ndarray
    ecore2: np.ndarray
    gamma: np.ndarray
    esrc: np.ndarray
    squads: np.ndarray
    ssrc: np.ndarray
    qinf: np.ndarray

    def args(self) -> tuple:
        return (
            self.verts,
            self.vcore2,
            self.edges,
            self.elen,
            self.ecore2,
            self.gamma,
            self.esrc,
            self.squads,
            self.ssrc,
            self.qinf,
        )

    def velocity(self, points: np.ndarray) -> np.ndarray:
        return edge_field_velocity(np.ascontiguousarray(points, dtype=np.float64), *self.args())


@dataclass(frozen=True, eq=False)
class FieldTopology:
    """The unique vertices and edges of a panel set, with each panel-edge's id and
    traversal, and the regularisation cores: what does not depend on the strengths."""

    verts: np.ndarray  # (V, 3) m
    quads: np.ndarray  # (N, 4) vertex ids
    pair: np.ndarray  # (E, 2) unique edges, low id first
    ea: np.ndarray  # (K,) per panel-edge: start and end vertex, panel, unique edge id
    eb: np.ndarray
    panel: np.ndarray
    eidx: np.ndarray
    nu: np.ndarray  # (K, 3) outward in-plane normal of each panel-edge (its source log term)
    normals: np.ndarray  # (N, 3)
    elen: np.ndarray  # (E,) m
    ecore: np.ndarray  # (E,) m
    vcore: np.ndarray  # (V,) m
    # (K, 3) m: a panel-edge's midpoint less its panel's centroid where the panel's doublet
    # is continued linearly to it (a body edge shared smoothly), else 0
    reach: np.ndarray
    gradient: SurfaceGradient | None  # the body's; None: constant doublets
    # the linear part of the last few strength sets: the tables of a flow's every cluster
    # read the same strengths (not pickled)
    _linear: dict = field(default_factory=dict, repr=False, compare=False)

    @classmethod
    def build(
        cls,
        corners: np.ndarray,
        n_body: int,
        core_ratio: float,
        mesh: PanelMesh | None = None,
        gradient: SurfaceGradient | None = None,
    ) -> FieldTopology:
        """Merge panels (N, 4, 3) m, body panels first (``n_body``), then wake panels.

        With the body's ``mesh`` (its first ``n_body`` panels are ``corners``' first) the
        body's doublets are linear on each panel (the module docstring), by ``gradient``
        (default: the mesh's :meth:`~icecore.geometry.gradient.SurfaceGradient.of`); without
        it every panel's doublet is constant.

        ``core_ratio`` sets the regularisation core as a fraction of the local mesh spacing
        *across* each edge (see :func:`edge_widths`): an edge's vortex segment gets
        ``core_ratio`` × the mean width of the body panels beside it (of the wake panels
        where no body panel touches it: a wake panel's width across the trailing edge is
        its length), a vertex (the source log terms) ``core_ratio`` × the smallest core of
        its edges.  The core so vanishes on refinement and stays a fixed fraction of the
        spacing of the discrete singularities it smooths."""
        n = corners.shape[0]
        pts = corners.reshape(-1, 3)
        extent = (
            float(np.ptp(pts[: 4 * n_body], axis=0).max())
            if n_body
            else float(np.ptp(pts, axis=0).max())
        )
        key = np.round(pts / (1e-9 * max(extent, 1e-12))).astype(np.int64)
        _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
        verts = np.ascontiguousarray(pts[first])
        quads = inv.reshape(n, 4)
        ea = quads.reshape(-1)
        eb = np.roll(quads, -1, axis=1).reshape(-1)
        panel = np.repeat(np.arange(n), 4)
        nondeg = ea != eb
        ea, eb, panel = ea[nondeg], eb[nondeg], panel[nondeg]
        pair, eidx = np.unique(
            np.stack([np.minimum(ea, eb), np.maximum(ea, eb)], axis=1), axis=0, return_inverse=True
        )
        eidx = eidx.reshape(-1)
        ne = len(pair)
        width = edge_widths(corners)[nondeg.reshape(n, 4)]
        ecore = np.zeros(ne)
        for mask in (panel < n_body, panel >= n_body):
            wsum = np.zeros(ne)
            wcnt = np.zeros(ne)
            np.add.at(wsum, eidx[mask], width[mask])
            np.add.at(wcnt, eidx[mask], 1.0)
            ecore = np.where(
                (ecore == 0.0) & (wcnt > 0), core_ratio * wsum / np.maximum(wcnt, 1.0), ecore
            )
        vcore = np.full(len(verts), np.inf)
        np.minimum.at(vcore, pair[:, 0], ecore)
        np.minimum.at(vcore, pair[:, 1], ecore)
        vcore[~np.isfinite(vcore)] = 0.0
        normals = panel_geometry(corners)[1]
        evec = verts[eb] - verts[ea]  # traversal direction of each panel's edge
        nu = (
            np.cross(evec, normals[panel])
            / np.maximum(np.linalg.norm(evec, axis=1), 1e-300)[:, None]
        )
        elen = np.linalg.norm(verts[pair[:, 1]] - verts[pair[:, 0]], axis=1)
        reach = np.zeros((len(panel), 3))
        if mesh is not None:
            gradient = SurfaceGradient.of(mesh) if gradient is None else gradient
            side = np.tile(np.arange(4), n)[nondeg]
            body = panel < n_body
            smooth = np.zeros(len(panel), dtype=bool)
            smooth[body] = mesh.neighbours[panel[body], side[body]] >= 0
            mid = 0.5 * (verts[ea] + verts[eb])
            reach[smooth] = mid[smooth] - mesh.centroids[panel[smooth]]
        else:
            gradient = None
        return cls(
            verts,
            quads,
            pair,
            ea,
            eb,
            panel,
            eidx,
            nu,
            normals,
            elen,
            ecore,
            vcore,
            reach,
            gradient,
        )

    def mu_gradient(self, mu: np.ndarray) -> np.ndarray:
        """Surface gradient (N, 3) of the doublet strengths ``mu`` (N,) m²/s over body and
        wake (0 on the wake, and everywhere for constant doublets), m/s."""
        return self._linear_part(mu)[0]

    def _linear_part(self, mu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(gradient, vortex sheet grad x n) (N, 3) of ``mu``, remembered for the last few
        strength sets."""
        mu = np.ascontiguousarray(mu, dtype=np.float64)
        key = hashlib.blake2b(mu.tobytes(), digest_size=16).digest()
        hit = self._linear.get(key)
        if hit is None:
            grad = np.zeros((len(mu), 3))
            if self.gradient is not None:
                nb = self.gradient.j.shape[0]
                grad[:nb] = self.gradient(mu[:nb])
            hit = (grad, np.cross(grad, self.normals))
            if len(self._linear) >= 8:
                self._linear.pop(next(iter(self._linear)))
            self._linear[key] = hit
        return hit

    def __getstate__(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k != "_linear"}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state, _linear={})

    def tables(
        self,
        sigma: np.ndarray,
        mu: np.ndarray,
        qinf: np.ndarray,
        include: np.ndarray | None = None,
        compact: bool = True,
        structural: bool = False,
    ) -> FieldTables:
        """Net edge strengths of the panels ``include`` (N,) bool (all by default), with
        source ``sigma`` (m/s) and doublet ``mu`` (m²/s) strengths (N,); the tables of
        complementary subsets add up to the whole.  ``compact``: keep only the vertices
        these panels use (False: every vertex, one numbering for all subsets).
        ``structural``: keep every edge and source panel of ``include`` whatever its
        strength (not only those that carry something), so that the tables of several
        strength sets on the same panels have the same rows."""
        # the gradient of every panel's strength, before the subset is taken: a subset's
        # panels keep their doublet distribution of the whole
        grad, sheet = self._linear_part(mu)  # sheet: the vortex sheet's strength, m/s
        if include is not None:
            keep_p = np.asarray(include, dtype=bool)
            sigma = np.where(keep_p, sigma, 0.0)
            mu = np.where(keep_p, mu, 0.0)
            grad = np.where(keep_p[:, None], grad, 0.0)
            sheet = np.where(keep_p[:, None], sheet, 0.0)
        else:
            keep_p = np.ones(len(sigma), dtype=bool)
        sel = keep_p[self.panel]
        ea, panel, eidx = self.ea[sel], self.panel[sel], self.eidx[sel]
        sign = np.where(ea == self.pair[eidx, 0], 1.0, -1.0)
        ne = len(self.pair)
        gamma = np.zeros(ne)
        np.add.at(
            gamma, eidx, sign * (mu[panel] + np.einsum("kc,kc->k", grad[panel], self.reach[sel]))
        )
        esrc = np.zeros((ne, 3))
        nu = self.nu[sel]
        np.add.at(esrc, eidx, sigma[panel][:, None] * nu + np.cross(sheet[panel], nu))
        # drop edges that carry nothing (the Kutta edge's circulation cancels with the wake's)
        scale = max(float(np.abs(mu).max(initial=0.0)), 1e-300)
        if structural:
            live = np.zeros(ne, dtype=bool)
            live[eidx] = True
            src = np.flatnonzero(keep_p)
        else:
            live = (np.abs(gamma) > 1e-14 * scale) | np.any(esrc != 0.0, axis=1)
            src = np.flatnonzero((sigma != 0.0) | np.any(sheet != 0.0, axis=1))
        live &= self.elen >= EDGE_EPS
        used = (
            np.unique(np.concatenate([self.pair[live].ravel(), self.quads[src].ravel()]))
            if compact
            else np.arange(len(self.verts))
        )
        renum = -np.ones(len(self.verts), dtype=np.int64)
        renum[used] = np.arange(len(used))
        return FieldTables(
            verts=np.ascontiguousarray(self.verts[used]),
            vcore2=np.ascontiguousarray(self.vcore[used] ** 2),
            edges=np.ascontiguousarray(renum[self.pair[live]].astype(np.int64)),
            elen=np.ascontiguousarray(self.elen[live]),
            ecore2=np.ascontiguousarray((self.ecore[live] * self.elen[live]) ** 2),
            gamma=np.ascontiguousarray(gamma[live]),
            esrc=np.ascontiguousarray(esrc[live]),
            squads=np.ascontiguousarray(renum[self.quads[src]].astype(np.int64)),
            ssrc=np.ascontiguousarray(
                sigma[src][:, None] * self.normals[src] + np.cross(sheet[src], self.normals[src])
            ),
            qinf=np.ascontiguousarray(qinf, dtype=np.float64),
        )


def edge_widths(corners: np.ndarray) -> np.ndarray:
    """(N, 4) width of each quad across each of its edges, m: the panel's area over the
    edge's length (the local mesh spacing normal to the edge, in the panel's plane).  An
    edge shorter than ``EDGE_EPS`` gets 0."""
    areas = panel_geometry(corners)[2]
    d = np.linalg.norm(np.roll(corners, -1, axis=1) - corners, axis=2)
    return np.where(d >= EDGE_EPS, areas[:, None] / np.maximum(d, EDGE_EPS), 0.0)
