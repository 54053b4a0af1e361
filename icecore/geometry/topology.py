"""Edge topology of a panel mesh and sentences that locate its defects (which edges,
panels and coordinates), shared by :meth:`PanelMesh.from_quads` and
:mod:`icecore.geometry.checks`.  Pure NumPy and SciPy: it imports nothing from icecore,
so the mesh module and the checks both build on it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

__all__ = [
    "EdgeTopology",
    "edge_topology",
    "locate_degenerate",
    "locate_misoriented",
    "locate_nonmanifold",
    "locate_open_edges",
    "triangles_of",
]

# how many offending items a message lists before "..."
_SHOW = 3


def _pt(p) -> str:
    """A point as '(x, y, z)' with 4 significant digits."""
    return "(" + ", ".join(f"{float(c):.4g}" for c in p) + ")"


@dataclass(frozen=True)
class EdgeTopology:
    """The unique undirected edges of a panel mesh and the panels that use them.

    Attributes
    ----------
    edges : (E, 2) int64
        Vertex indices (low, high) of each unique non-degenerate edge.
    count : (E,) int64
        How many panel sides use each edge (2 on a closed manifold surface).
    first : (E,) int64
        Index into the ``side_*`` arrays of each edge's first use; its uses are
        ``first[e] : first[e] + count[e]``.
    side_panel, side_slot : (M,) int64
        Panel and corner index k (side k runs from corner k to k + 1) of each use, grouped
        by edge.
    side_forward : (M,) bool
        Whether the panel runs the edge from low to high vertex.
    """

    edges: np.ndarray
    count: np.ndarray
    first: np.ndarray
    side_panel: np.ndarray
    side_slot: np.ndarray
    side_forward: np.ndarray

    def panels(self, e: int) -> np.ndarray:
        """Panels using edge ``e``."""
        s = self.first[e]
        return self.side_panel[s : s + self.count[e]]

    @property
    def misoriented(self) -> np.ndarray:
        """Indices of two-panel edges that both panels run the same way."""
        two = np.flatnonzero(self.count == 2)
        s = self.first[two]
        return two[self.side_forward[s] == self.side_forward[s + 1]]

    def pairs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Edges used by exactly two panels: (edge index, panel a, panel b), with panel a
        the one that runs the edge from its low to its high vertex when the two are
        consistent."""
        two = np.flatnonzero(self.count == 2)
        s = self.first[two]
        fwd = self.side_forward[s]
        a = np.where(fwd, self.side_panel[s], self.side_panel[s + 1])
        b = np.where(fwd, self.side_panel[s + 1], self.side_panel[s])
        return two, a, b


def edge_topology(quads: np.ndarray) -> EdgeTopology:
    """Tabulate the edges of quads (N, 4) (a triangle repeats a corner; the zero-length
    side it makes is skipped)."""
    q = np.asarray(quads, dtype=np.int64)
    n = q.shape[0]
    a = q.reshape(-1)
    b = np.roll(q, -1, axis=1).reshape(-1)
    panel = np.repeat(np.arange(n, dtype=np.int64), 4)
    slot = np.tile(np.arange(4, dtype=np.int64), n)
    keep = a != b
    a, b, panel, slot = a[keep], b[keep], panel[keep], slot[keep]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    nv = int(q.max()) + 1 if q.size else 1
    key = lo * nv + hi
    order = np.argsort(key, kind="stable")
    key = key[order]
    uniq, first, count = np.unique(key, return_index=True, return_counts=True)
    edges = np.stack([uniq // nv, uniq % nv], axis=1)
    return EdgeTopology(
        edges=edges,
        count=count.astype(np.int64),
        first=first.astype(np.int64),
        side_panel=panel[order],
        side_slot=slot[order],
        side_forward=(a < b)[order],
    )


def triangles_of(quads: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split quads (N, 4) into triangles (0, 1, 2) and (0, 2, 3), dropping those with a
    repeated corner: (T, 3) vertex indices and the panel (T,) each came from."""
    q = np.asarray(quads, dtype=np.int64)
    t = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
    owner = np.concatenate([np.arange(q.shape[0])] * 2)
    ok = (t[:, 0] != t[:, 1]) & (t[:, 1] != t[:, 2]) & (t[:, 0] != t[:, 2])
    return t[ok], owner[ok]


def _shell_volumes(vertices, quads, labels, n_shells) -> np.ndarray:
    """Signed enclosed volume of each shell (the triangle decomposition of its panels,
    exact for a closed triangulated surface and independent of the origin), m³."""
    tri, owner = triangles_of(quads)
    p = vertices[tri]
    six = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2]))
    return np.bincount(labels[owner], weights=six, minlength=n_shells) / 6.0


def _shells(quads: np.ndarray, topo: EdgeTopology) -> tuple[int, np.ndarray]:
    """Connected sets of panels (through shared edges): count and label per panel."""
    n = quads.shape[0]
    two = np.flatnonzero(topo.count >= 2)
    s = topo.first[two]
    a, b = topo.side_panel[s], topo.side_panel[s + 1]
    g = coo_matrix((np.ones(a.size), (a, b)), shape=(n, n))
    return connected_components(g, directed=False)


def locate_open_edges(vertices, topo: EdgeTopology) -> str:
    """A sentence locating the one-panel edges: how many, how many holes (connected
    loops of them) and where the first edges and holes are."""
    open_e = np.flatnonzero(topo.count == 1)
    ed = topo.edges[open_e]
    # holes: connected components of the open edges' vertex graph
    verts, inv = np.unique(ed.reshape(-1), return_inverse=True)
    inv = inv.reshape(-1, 2)
    g = coo_matrix((np.ones(len(ed)), (inv[:, 0], inv[:, 1])), shape=(verts.size,) * 2)
    n_holes, lab = connected_components(g, directed=False)
    edge_lab = lab[inv[:, 0]]
    parts = []
    for e in open_e[:_SHOW]:
        i, j = topo.edges[e]
        parts.append(
            f"edge (vertex {i}, vertex {j}) of panel {topo.panels(e)[0]} "
            f"from {_pt(vertices[i])} to {_pt(vertices[j])}"
        )
    holes = []
    for h in range(min(n_holes, _SHOW)):
        pts = vertices[ed[edge_lab == h].reshape(-1)]
        holes.append(
            f"hole {h + 1}: {np.count_nonzero(edge_lab == h)} edge(s) around "
            f"{_pt(pts.mean(axis=0))}, width {float(np.ptp(pts, axis=0).max()):.4g} m"
        )
    more = ", ..." if open_e.size > _SHOW else ""
    return (
        f"mesh is not closed: {open_e.size} open edge(s) (used by one panel only) forming "
        f"{n_holes} hole(s); " + "; ".join(holes) + ". First open edges: " + "; ".join(parts) + more
    )


def _locate_edges(vertices, topo: EdgeTopology, which: np.ndarray) -> str:
    parts = []
    for e in which[:_SHOW]:
        i, j = topo.edges[e]
        panels = ", ".join(str(p) for p in topo.panels(e))
        parts.append(
            f"edge (vertex {i}, vertex {j}) from {_pt(vertices[i])} to {_pt(vertices[j])}, "
            f"panels {panels}"
        )
    return "; ".join(parts) + (", ..." if which.size > _SHOW else "")


def locate_misoriented(vertices, topo: EdgeTopology, hint: str = "") -> str:
    """A sentence locating the edges that both their panels run the same way (``hint``
    appended: how to fix it)."""
    bad = topo.misoriented
    return (
        f"mesh is not consistently oriented: {bad.size} edge(s) run the same way in both "
        f"their panels (one of each pair faces the other way); first: "
        + _locate_edges(vertices, topo, bad)
        + (f". {hint}" if hint else "")
    )


def locate_nonmanifold(vertices, topo: EdgeTopology) -> str:
    """A sentence locating the edges shared by more than two panels."""
    bad = np.flatnonzero(topo.count > 2)
    return (
        f"mesh is not manifold: {bad.size} edge(s) are shared by more than two panels "
        f"(bodies touching along an edge, a fin inside a body, or duplicated panels); "
        f"first: " + _locate_edges(vertices, topo, bad)
    )


def locate_degenerate(corners: np.ndarray, bad: np.ndarray, rule: str = "") -> str:
    """A sentence locating zero-area panels ``bad`` of corners (N, 4, 3) (``rule``: the
    threshold, said in words)."""
    parts = [
        f"panel {p} with corners " + ", ".join(_pt(c) for c in corners[p]) for p in bad[:_SHOW]
    ]
    return (
        f"{bad.size} panel(s) have zero area (collinear or repeated corners{rule}); first: "
        + "; ".join(parts)
        + (", ..." if bad.size > _SHOW else "")
    )
