"""The cluster tree: per-cluster exact tables on shared vertices (:func:`_cluster_tables`),
multipole expansions (:func:`multipole_coefficients`), the tree that sums them
(:class:`ClusterTree`, :func:`cluster_tree`) and the cluster tier's grids that stand in
for near clusters' exact sums (:class:`TierAid`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from icecore.flow.fastfield.checks import _flags
from icecore.flow.field import FieldTables
from icecore.flow.kernels.tabulate import tree_field_velocity
from icecore.flow.kernels.tree import sets_field_velocity
from icecore.geometry.mesh import panel_geometry


def group_vertices(tables: FieldTables, e_off, s_off) -> tuple[np.ndarray, np.ndarray]:
    """The vertices each group of ``tables`` uses (its edges ``e_off[c]:e_off[c+1]`` and
    source panels ``s_off[c]:s_off[c+1]``): ``v_list[v_off[c]:v_off[c+1]]``, sorted."""
    used = [
        np.unique(
            np.concatenate(
                [
                    tables.edges[e_off[c] : e_off[c + 1]].ravel(),
                    tables.squads[s_off[c] : s_off[c + 1]].ravel(),
                ]
            )
        )
        for c in range(len(e_off) - 1)
    ]
    v_off = np.cumsum([0] + [len(u) for u in used]).astype(np.int64)
    v_list = np.concatenate(used) if used else np.zeros(0)
    return np.ascontiguousarray(v_list, dtype=np.int64), v_off


def _tables(sol, include, compact=True, structural=False) -> FieldTables:
    sigma, mu = sol.strengths
    return sol.field_topology().tables(
        sigma, mu, np.zeros(3), include=include, compact=compact, structural=structural
    )


def wake_sums(wakes: list):
    """The exact velocity of the unit solutions' wakes ``wakes`` (K :class:`FieldTables`)
    at points (M, 3) m -> (M, K, 3) m/s: where they share their geometry (the strengths
    alone differ), one sum evaluates it once for all K
    (:func:`~icecore.flow.kernels.tree.sets_field_velocity`, each set's value that of its
    own sum to the bit); else each wake's own sum."""
    first = wakes[0]
    same = all(
        np.array_equal(getattr(first, a), getattr(w, a))
        for w in wakes[1:]
        for a in ("verts", "vcore2", "edges", "elen", "ecore2", "squads")
    )
    if not same or len(wakes) == 1:
        return lambda p: np.stack([w.velocity(p) for w in wakes], axis=1)
    gamma = np.ascontiguousarray(np.stack([w.gamma for w in wakes], axis=1))
    esrc = np.ascontiguousarray(np.stack([w.esrc for w in wakes], axis=1))
    ssrc = np.ascontiguousarray(np.stack([w.ssrc for w in wakes], axis=1))
    qinf = np.ascontiguousarray(np.stack([w.qinf for w in wakes]))
    args = (first.verts, first.vcore2, first.edges, first.elen, first.ecore2)
    return lambda p: sets_field_velocity(
        np.ascontiguousarray(p, dtype=np.float64), *args, gamma, esrc, first.squads, ssrc, qinf
    )


def _cluster_tables(
    sol, labels: np.ndarray, structural: bool = False
) -> tuple[FieldTables, np.ndarray, np.ndarray]:
    """Per-cluster exact tables, concatenated on the shared vertex set, with the offsets of
    each cluster's edges and source panels (``structural``: see
    :meth:`~icecore.flow.field.FieldTopology.tables`)."""
    nb = sol.mesh.n_panels
    n = sol.panels.n
    parts = []
    for c in range(labels.max() + 1):
        inc = np.zeros(n, dtype=bool)
        inc[:nb] = labels == c
        parts.append(_tables(sol, inc, compact=False, structural=structural))
    cat = lambda name: np.ascontiguousarray(np.concatenate([getattr(t, name) for t in parts]))  # noqa: E731
    e_off = np.cumsum([0] + [len(t.edges) for t in parts]).astype(np.int64)
    s_off = np.cumsum([0] + [len(t.squads) for t in parts]).astype(np.int64)
    first = parts[0]
    combined = FieldTables(
        first.verts,
        first.vcore2,
        cat("edges"),
        cat("elen"),
        cat("ecore2"),
        cat("gamma"),
        cat("esrc"),
        cat("squads"),
        cat("ssrc"),
        first.qinf,
    )
    return combined, e_off, s_off


@dataclass(frozen=True, eq=False)
class ClusterTree:
    """The clusters' exact tables plus, per cluster, its vertices, centre, radius and
    multipole coefficients (:func:`icecore.flow.kernels.tabulate.tree_field_velocity`), for
    K strength sets on the same panels: ``gamma`` (E, K), ``esrc`` (E, K, 3), ``ssrc``
    (S, K, 3), ``coef`` (C, K, 10) (``tables`` holds the geometry)."""

    tables: FieldTables
    e_off: np.ndarray
    s_off: np.ndarray
    v_list: np.ndarray
    v_off: np.ndarray
    centres: np.ndarray
    radius2: np.ndarray
    coef: np.ndarray
    theta: float
    gamma: np.ndarray
    esrc: np.ndarray
    ssrc: np.ndarray

    @property
    def n(self) -> int:
        return len(self.e_off) - 1

    def args(self) -> tuple:
        """The tables as :func:`~icecore.flow.kernels.tabulate.tree_field_velocity` takes them."""
        t = self.tables
        return (
            t.verts,
            t.vcore2,
            t.edges,
            t.elen,
            t.ecore2,
            self.gamma,
            self.esrc,
            t.squads,
            self.ssrc,
            self.e_off,
            self.s_off,
            self.v_list,
            self.v_off,
            self.centres,
            self.radius2,
            self.coef,
        )

    def velocity(
        self,
        points: np.ndarray,
        c0: int = 0,
        c1: int | None = None,
        aid: TierAid | None = None,
    ) -> np.ndarray:
        """Perturbation velocity (M, K, 3) m/s of clusters c0 .. c1-1 at ``points`` (M, 3)
        m, for each of the K strength sets; near clusters from the tier ``aid`` where it
        is clean (default: none, every near cluster's exact sum)."""
        aid = aid or TierAid.none(self.gamma.shape[1])
        return tree_field_velocity(
            np.ascontiguousarray(points, dtype=np.float64),
            self.args(),
            self.theta**2,
            int(c0),
            int(self.n if c1 is None else c1),
            aid.args(),
        )


@dataclass(frozen=True, eq=False)
class TierAid:
    """The cluster tier's grids of single tree clusters, where a tree sum takes a near
    cluster's part from them (:func:`~icecore.flow.kernels.tabulate._lane_sums`):
    one lattice level (``origin`` (1, 3), ``h`` (1,), ``shape`` (1, 3)), strength set k of
    cluster c at rows ``(c K + k) n`` of ``values`` (n nodes a grid), ``clean`` (C, K,
    cells) where that grid passes its own check (:func:`tier_aid`)."""

    origin: np.ndarray
    h: np.ndarray
    shape: np.ndarray
    values: np.ndarray
    clean: np.ndarray

    @classmethod
    def none(cls, k: int) -> TierAid:
        """No tier: every near cluster takes its exact sum."""
        return cls(
            np.zeros((0, 3)),
            np.zeros(0),
            np.zeros((0, 3), dtype=np.int64),
            np.zeros((0, 3)),
            np.zeros((0, k, 0), dtype=np.uint8),
        )

    def args(self) -> tuple:
        return (self.origin, self.h, self.shape, self.values, self.clean)


def tier_aid(groups: list, limit: float) -> TierAid:
    """The tier's grids ``groups`` (per cluster, per strength set: (grids, centre errors)
    of one level, :func:`_tabulate_lattice`) as a :class:`TierAid`, clean where a set's
    centre error is within ``limit`` (m/s) in the cell and its neighbours
    (:func:`_flags`, each set on its own)."""
    g0 = groups[0][0][0]
    values = [g.values for per in groups for g, _ in per]
    clean = [[1 - _flags(g, err, limit) for g, err in per] for per in groups]
    return TierAid(
        np.ascontiguousarray(g0.origin[:1]),
        np.ascontiguousarray(g0.h[:1]),
        np.ascontiguousarray(g0.shape[:1]),
        np.ascontiguousarray(np.concatenate(values)),
        np.ascontiguousarray(np.array(clean, dtype=np.uint8)),
    )


def multipole_coefficients(
    corners: np.ndarray,
    sigma: np.ndarray,
    mu: np.ndarray,
    centre: np.ndarray,
    grad: np.ndarray | None = None,
    centroids: np.ndarray | None = None,
) -> np.ndarray:
    """(10,) expansion of constant source (``sigma``) and linear doublet quads (N, 4, 3)
    about ``centre``, as :func:`icecore.flow.kernels.tree.cluster_multipole_velocity` takes it.

    A quad's doublet strength is ``mu`` at its ``centroids`` (N, 3) m and varies by ``grad``
    (N, 3) m/s (None: constant, as :mod:`icecore.flow.field` has it).  Each quad is the two
    triangles (c0, c1, c2), (c0, c2, c3) the kernels use.  Sources give the monopole
    q = sum sigma A, the dipole sum sigma int s dS and the second moment
    Q = sum sigma int s s^T dS (s = Q - centre); doublets the dipole m = int mu n dS and
    M = int mu n s^T dS, exact for a linear mu: with g a triangle's centroid, mu_g its
    strength there and C its central second moment, int mu dS = mu_g A and
    int mu s dS = mu_g A g + C grad.  Then d = p + m and T = Q / 2 + sym(M)."""
    q = 0.0
    d = np.zeros(3)
    T = np.zeros((3, 3))
    linear = grad is not None
    for tri in ((0, 1, 2), (0, 2, 3)):
        w = corners[:, tri, :] - centre  # (N, 3 vertices, 3)
        av = 0.5 * np.cross(w[:, 1] - w[:, 0], w[:, 2] - w[:, 0])
        area = np.linalg.norm(av, axis=1)
        g = w.mean(axis=1)
        ssum = w.sum(axis=1)
        second = (area / 12.0)[:, None, None] * (
            np.einsum("nki,nkj->nij", w, w) + ssum[:, :, None] * ssum[:, None, :]
        )
        mu_g = mu + np.einsum("nc,nc->n", grad, g + centre - centroids) if linear else mu
        q += float(np.sum(sigma * area))
        d += (sigma * area) @ g + mu_g @ av
        T += 0.5 * np.einsum("n,nij->ij", sigma, second)
        M = np.einsum("n,ni,nj->ij", mu_g, av, g)
        if linear:
            central = second - area[:, None, None] * g[:, :, None] * g[:, None, :]
            arm = np.einsum("nij,nj->ni", central, grad) / np.maximum(area, 1e-300)[:, None]
            M += np.einsum("ni,nj->ij", av, arm)
        T += 0.5 * (M + M.T)
    return np.array([q, *d, T[0, 0], T[1, 1], T[2, 2], T[0, 1], T[0, 2], T[1, 2]])


def cluster_tree(
    sols, labels: np.ndarray, theta: float = 6.0, structural: bool | None = None
) -> ClusterTree:
    """The body panels of a solution (or of several on one mesh, ``sols`` a list: their
    sums are evaluated together) grouped by ``labels`` (N_body,) for tree sums; a
    cluster acts by its expansion beyond ``theta`` × its radius.  ``structural`` (default:
    for several solutions) keeps every edge whatever its strength
    (:meth:`~icecore.flow.field.FieldTopology.tables`), and every source panel some
    solution's strength reaches: each solution's sum is then the same to the last bit
    whichever others are evaluated with it."""
    sols = list(sols) if isinstance(sols, (list, tuple)) else [sols]
    if structural is None:
        structural = len(sols) > 1
    per = [_cluster_tables(s, labels, structural=structural) for s in sols]
    tables, e_off, s_off = per[0]
    ssrc = np.stack([t.ssrc for t, _, _ in per], axis=1)
    # a source panel no set's strength reaches (the tip caps' of the x and z unit streams,
    # a quarter of the default wing's) adds zeros: dropped, every set's sum keeps its bits
    live = np.any(ssrc != 0.0, axis=(1, 2))
    if not live.all():
        tables = dataclasses.replace(tables, squads=tables.squads[live], ssrc=tables.ssrc[live])
        ssrc = ssrc[live]
        kept = [int(live[a:b].sum()) for a, b in zip(s_off[:-1], s_off[1:])]
        s_off = np.cumsum([0] + kept).astype(np.int64)
    sol = sols[0]
    nb = sol.mesh.n_panels
    corners = sol.mesh.corners
    strengths = [s.strengths for s in sols]
    topology = sol.field_topology()
    grads = [topology.mu_gradient(mu)[:nb] for _, mu in strengths]
    v_list, v_off = group_vertices(tables, e_off, s_off)
    centres, radius2, coef = [], [], []
    for c in range(len(e_off) - 1):
        sel = np.flatnonzero(labels == c)
        area = panel_geometry(corners[sel])[2]
        centre = (area @ corners[sel].mean(axis=1)) / max(area.sum(), 1e-300)
        centres.append(centre)
        radius2.append(float(np.max(np.sum((corners[sel].reshape(-1, 3) - centre) ** 2, axis=1))))
        coef.append(
            [
                multipole_coefficients(
                    corners[sel],
                    sigma[:nb][sel],
                    mu[:nb][sel],
                    centre,
                    grad[sel],
                    sol.mesh.centroids[sel],
                )
                for (sigma, mu), grad in zip(strengths, grads)
            ]
        )

    def stack(name):
        return np.ascontiguousarray(np.stack([getattr(t, name) for t, _, _ in per], axis=1))

    return ClusterTree(
        tables,
        e_off,
        s_off,
        v_list,
        v_off,
        np.ascontiguousarray(centres),
        np.array(radius2),
        np.ascontiguousarray(coef),
        float(theta),
        stack("gamma"),
        stack("esrc"),
        np.ascontiguousarray(ssrc),
    )
