"""Quadrilateral panel meshes: geometry arrays, neighbours and the closed/outward check."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from icecore.geometry import topology

__all__ = ["BodyLine", "MeshError", "PanelMesh", "TrailingEdge", "WakeDetour"]


class MeshError(ValueError):
    """A mesh is not usable: not closed, inconsistently or inward oriented, degenerate."""


@dataclass(frozen=True, eq=False)
class BodyLine:
    """Where a strip's wake runs along a body: the line on the body's surface that the
    wake's inboard edge follows from the wing-body junction downstream.

    Attributes
    ----------
    strip : int
        The trailing-edge strip whose wake this is.
    at_start : bool
        Whether the junction is the strip's ``start`` (else its ``end``).
    points : (K, 3) float64
        The line's vertices on the body surface, m, from the junction downstream (panel
        edges of the mesh: the body's doublets jump across it by the wake's strength).
    """

    strip: int
    at_start: bool
    points: np.ndarray


@dataclass(frozen=True, eq=False)
class WakeDetour:
    """Where a strip's wake bends to pass a body that lies in its way downstream
    (:func:`icecore.geometry.detour.detour_wakes`): the paths of its two edges.

    Attributes
    ----------
    strip : int
        The trailing-edge strip whose wake this is.
    start, end : (K, 3) float64
        The paths of the wake's edges from the strip's ``start`` and ``end`` downstream, m,
        through the same K stations; beyond the last point the wake runs on straight
        (:func:`icecore.flow.problem.wake_panels`).
    """

    strip: int
    start: np.ndarray
    end: np.ndarray


@dataclass(frozen=True, eq=False)
class TrailingEdge:
    """The Kutta edge of a lifting surface, one segment per spanwise strip.

    Attributes
    ----------
    start, end : (S, 3) float64
        End points of each strip's trailing-edge segment, m (``start`` at lower y).
    upper, lower : (S,) int64
        Body panels on the upper and lower side of each segment: the wake panel shed from
        it has doublet strength ``mu[upper] - mu[lower]``.
    body_lines : tuple of BodyLine
        Strips whose wake's inboard edge runs along a body (a wing root on a fuselage):
        the wake fills the space between the strip's own wake and the body line.
    detours : tuple of WakeDetour
        Strips whose wake bends round a body downstream instead of running straight.
    """

    start: np.ndarray
    end: np.ndarray
    upper: np.ndarray
    lower: np.ndarray
    body_lines: tuple[BodyLine, ...] = ()
    detours: tuple[WakeDetour, ...] = ()

    @property
    def n_strips(self) -> int:
        return int(self.upper.shape[0])

    @property
    def wake_strip(self) -> np.ndarray:
        """(W,) int64: the strip each wake panel takes its strength from, in the order
        :func:`icecore.flow.problem.wake_panels` builds them (one panel a strip, then each
        body line's panels: one between consecutive line points, and one downstream; then
        each detour's panels after its strip's first: one per further step of its path,
        and one downstream)."""
        per_line = [np.full(line.points.shape[0], line.strip) for line in self.body_lines]
        per_detour = [np.full(d.start.shape[0] - 1, d.strip) for d in self.detours]
        return np.concatenate([np.arange(self.n_strips), *per_line, *per_detour]).astype(np.int64)

    @property
    def wake_upper(self) -> np.ndarray:
        """(W,) int64: ``upper`` of each wake panel's strip."""
        return self.upper[self.wake_strip]

    @property
    def wake_lower(self) -> np.ndarray:
        """(W,) int64: ``lower`` of each wake panel's strip."""
        return self.lower[self.wake_strip]

    def trefftz_segments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The wake's cross-section far downstream as segments (start (T, 3), end (T, 3),
        strip (T,)), oriented as their strips: each strip's trailing-edge segment, and for
        each body line the segment from where the line leaves the body (or reaches the
        plane of symmetry) to the junction."""
        starts, ends, strips = [self.start], [self.end], [np.arange(self.n_strips)]
        for line in self.body_lines:
            junction, foot = line.points[0], line.points[-1].copy()
            foot[0] = junction[0]
            a, b = (foot, junction) if line.at_start else (junction, foot)
            starts.append(a[None])
            ends.append(b[None])
            strips.append(np.array([line.strip]))
        return np.concatenate(starts), np.concatenate(ends), np.concatenate(strips)


@dataclass(frozen=True, eq=False)
class PanelMesh:
    """A surface of quadrilateral panels (triangles as quads with a repeated corner).

    Attributes
    ----------
    vertices : (V, 3) float64
        Node coordinates, m.
    quads : (N, 4) int64
        Vertex indices of each panel, counter-clockwise seen from outside.
    corners : (N, 4, 3) float64
        ``vertices[quads]``, m.
    centroids, normals : (N, 3) float64
        Mean of the corners (the collocation point, as Katz & Plotkin and the thesis), m;
        unit outward normal (cross product of the diagonals).
    areas, sizes : (N,) float64
        Panel area (half the diagonals' cross product), m²; panel size (longest diagonal),
        m, which scales the far-field switch and the velocity core.
    frames : (N, 3, 3) float64
        Local frame rows (l, m, n): l along the first non-degenerate edge direction
        projected on the panel plane, m = n x l.
    neighbours : (N, 4) int64
        Panel across each edge k (corner k to k+1), -1 where there is none (an open
        boundary, a degenerate edge, or a cut such as the Kutta trailing edge).
    trailing_edge : TrailingEdge or None
        Where a lifting surface sheds its Kutta wake (the wake itself depends on the flow
        and is built by the solver).
    component : (N,) int64
        Index into ``component_names`` of the component each panel belongs to (all 0 for
        a single body).
    component_names : tuple of str
        One name per component (a single body is named by ``info["body"]``, else "body").
    """

    vertices: np.ndarray
    quads: np.ndarray
    corners: np.ndarray
    centroids: np.ndarray
    normals: np.ndarray
    areas: np.ndarray
    sizes: np.ndarray
    frames: np.ndarray
    neighbours: np.ndarray
    trailing_edge: TrailingEdge | None = None
    closed: bool = True
    info: dict = field(default_factory=dict)
    component: np.ndarray | None = None
    component_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        # a single body is one component; frozen, so set through object.__setattr__
        if self.component is None:
            object.__setattr__(self, "component", np.zeros(self.n_panels, dtype=np.int64))
        if not self.component_names:
            names = (str(self.info.get("body", "body")),)
            object.__setattr__(self, "component_names", names)
        if self.component.shape != (self.n_panels,):
            raise MeshError(
                f"component must have one tag per panel ({self.n_panels}); got {self.component.shape}"
            )
        if self.component.size and not (
            0 <= self.component.min() and self.component.max() < len(self.component_names)
        ):
            raise MeshError(
                f"component tags must lie in [0, {len(self.component_names) - 1}] "
                f"(one per name in component_names)"
            )

    def panels_of(self, name: str) -> np.ndarray:
        """Indices of the panels of component ``name``.

        Parameters
        ----------
        name : str
            One of :attr:`component_names`.

        Returns
        -------
        numpy.ndarray of int64
            Panel indices, increasing.

        Raises
        ------
        KeyError
            ``name`` is not a component of the mesh.
        """
        if name not in self.component_names:
            raise KeyError(f"no component {name!r}; components: {list(self.component_names)}")
        return np.flatnonzero(self.component == self.component_names.index(name))

    @property
    def n_panels(self) -> int:
        return int(self.quads.shape[0])

    @classmethod
    def from_quads(
        cls,
        vertices,
        quads,
        *,
        trailing_edge: TrailingEdge | None = None,
        require_closed: bool = True,
        cut_edges=(),
        merge_tol: float = 1e-12,
        info: dict | None = None,
        component=None,
        component_names=(),
    ) -> PanelMesh:
        """Build a mesh from vertices (V, 3) and quads (N, 4) of vertex indices.

        Vertices closer than ``merge_tol`` × the mesh extent are merged first, so a
        generator may repeat nodes (poles, seams).  ``cut_edges``: vertex-index pairs that
        are not crossed by the neighbour graph (the Kutta trailing edge).  With
        ``require_closed`` the mesh must be watertight, consistently oriented and outward
        (positive enclosed volume), else :class:`MeshError`.  ``component`` (N,) and
        ``component_names`` tag each panel with the component it belongs to.

        Parameters
        ----------
        vertices : (V, 3) array_like of float
            Vertex coordinates, m (finite).
        quads : (N, 4) array_like of int
            Vertex indices of each panel's corners, in order (counter-clockwise seen from
            outside for an outward normal); a repeated index makes a triangle.
        trailing_edge : TrailingEdge, optional
            The Kutta edge of a lifting surface, stored on the mesh.
        require_closed : bool, default True
            Require a watertight, consistently oriented mesh with outward normals.
        cut_edges : iterable of (int, int), default ()
            Vertex-index pairs (indices into ``vertices``) whose edges the neighbour graph
            does not cross.
        merge_tol : float, default 1e-12
            Vertices closer than this fraction of the mesh's largest extent are merged.
        info : dict, optional
            Free-form metadata kept in :attr:`info` (e.g. ``"body"``, the name of a single
            body).
        component : (N,) array_like of int, optional
            Component index of each panel into ``component_names`` (default all 0).
        component_names : sequence of str, default ()
            One name per component (default: ``info["body"]``, else ``"body"``).

        Returns
        -------
        PanelMesh
            The mesh with merged vertices, panel geometry, local frames and neighbours;
            ``closed`` tells whether it is watertight and consistently oriented.

        Raises
        ------
        MeshError
            Wrong shapes, no panels, NaN or inf vertices, indices out of range, degenerate
            (zero-area) panels, component tags out of range, or (``require_closed``) open,
            non-manifold or misoriented edges or inward normals; the message locates the
            first offending panels.
        """
        v = np.ascontiguousarray(vertices, dtype=np.float64)
        q = np.ascontiguousarray(quads, dtype=np.int64)
        if v.ndim != 2 or v.shape[1] != 3 or q.ndim != 2 or q.shape[1] != 4:
            raise MeshError(
                f"vertices must be (V, 3) and quads (N, 4); got {v.shape} and {q.shape}"
            )
        if q.shape[0] == 0:
            raise MeshError("mesh has no panels")
        if not np.all(np.isfinite(v)):
            bad = np.flatnonzero(~np.all(np.isfinite(v), axis=1))
            raise MeshError(
                f"vertices contain NaN or inf: {bad.size} vertex/vertices, first: vertex "
                f"{bad[0]} = {topology._pt(v[bad[0]])}"
            )
        if q.min() < 0 or q.max() >= v.shape[0]:
            raise MeshError(f"quad vertex indices must lie in [0, {v.shape[0] - 1}]")
        v, remap = _merge_vertices(v, merge_tol)
        q = remap[q]
        cut_edges = [(int(remap[a]), int(remap[b])) for a, b in cut_edges]
        corners = v[q]
        centroids, normals, areas, sizes = panel_geometry(corners)
        extent = float(np.ptp(v, axis=0).max()) or 1.0
        bad = np.flatnonzero(areas <= 0.5e-14 * extent * extent)
        if bad.size:
            raise MeshError(topology.locate_degenerate(corners, bad))
        frames = _frames(corners, normals)
        neighbours, boundary, misoriented, cut_pairs = _neighbours(
            q, {tuple(sorted(e)) for e in cut_edges}
        )
        closed = boundary == 0 and misoriented == 0
        if require_closed:
            # the messages name the first offending edges, panels and coordinates
            if boundary:
                raise MeshError(topology.locate_open_edges(v, topology.edge_topology(q)))
            if misoriented:
                topo = topology.edge_topology(q)
                if np.any(topo.count > 2):
                    raise MeshError(topology.locate_nonmanifold(v, topo))
                raise MeshError(topology.locate_misoriented(v, topo))
            volume = float(np.sum(np.einsum("ij,ij->i", centroids, normals) * areas) / 3.0)
            if volume <= 0.0:
                raise MeshError(
                    f"mesh normals point inward (enclosed volume {volume:.4g} m^3 < 0): reverse the quad order"
                )
        return cls(
            vertices=v,
            quads=q,
            corners=np.ascontiguousarray(corners),
            centroids=centroids,
            normals=normals,
            areas=areas,
            sizes=sizes,
            frames=frames,
            neighbours=neighbours,
            trailing_edge=trailing_edge,
            closed=closed,
            info={**(info or {}), "_cut_pairs": cut_pairs},
            component=None if component is None else np.asarray(component, dtype=np.int64),
            component_names=tuple(component_names),
        )

    @cached_property
    def stencil(self) -> np.ndarray:
        """(N, K) panels sharing a vertex with each panel (-1 padded), for surface
        gradients: without panels across a cut edge (the Kutta trailing edge, a body's
        wake line) or facing the other way (normals more than 120 degrees apart)."""
        n = self.n_panels
        by_vertex: dict[int, set[int]] = {}
        for p in range(n):
            for v in set(self.quads[p].tolist()):
                by_vertex.setdefault(v, set()).add(p)
        cut = self.info.get("_cut_pairs", set())
        line = self.info.get("_line_vertices", frozenset())
        rows = []
        for p in range(n):
            own = set(self.quads[p].tolist())
            near = set().union(*(by_vertex[v] for v in own)) - {p}
            keep = [
                q
                for q in near
                if (min(p, q), max(p, q)) not in cut
                and self.normals[p] @ self.normals[q] > -0.5
                # panels that meet only at points of a body's wake line lie across it
                and not (
                    line
                    and q not in self.neighbours[p]
                    and own.intersection(self.quads[q].tolist()) <= line
                )
            ]
            rows.append(sorted(keep))
        k = max((len(r) for r in rows), default=0)
        out = -np.ones((n, max(k, 1)), dtype=np.int64)
        for p, r in enumerate(rows):
            out[p, : len(r)] = r
        return out

    @property
    def volume(self) -> float:
        """Enclosed volume (divergence theorem), m³; meaningful for closed meshes."""
        return float(np.sum(np.einsum("ij,ij->i", self.centroids, self.normals) * self.areas) / 3.0)


def panel_geometry(corners: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Centroids (corner mean), unit normals and areas (from the cross product of the
    diagonals) and sizes (longest diagonal) of quads (N, 4, 3); a zero-area panel gets a
    zero normal."""
    d1 = corners[:, 2] - corners[:, 0]
    d2 = corners[:, 3] - corners[:, 1]
    cr = np.cross(d1, d2)
    twice = np.linalg.norm(cr, axis=1)
    normals = cr / np.where(twice > 0, twice, 1.0)[:, None]
    sizes = np.maximum(np.linalg.norm(d1, axis=1), np.linalg.norm(d2, axis=1))
    return corners.mean(axis=1), normals, 0.5 * twice, sizes


def _merge_vertices(v: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Merged vertices and the map from old to new indices."""
    if tol <= 0:
        return v, np.arange(v.shape[0])
    extent = float(np.ptp(v, axis=0).max()) or 1.0
    key = np.round(v / (tol * extent * 1e3)).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    return v[first], inverse.reshape(-1)


def _frames(corners: np.ndarray, normals: np.ndarray) -> np.ndarray:
    e = corners[:, 1] - corners[:, 0]
    alt = corners[:, 2] - corners[:, 1]
    short = np.linalg.norm(e, axis=1) < 1e-12
    e[short] = alt[short]
    e = e - np.einsum("ij,ij->i", e, normals)[:, None] * normals
    l = e / np.linalg.norm(e, axis=1)[:, None]
    m = np.cross(normals, l)
    return np.stack([l, m, normals], axis=1)


def _neighbours(q: np.ndarray, cuts: set) -> tuple[np.ndarray, int, int, set]:
    """Each panel's neighbour across each side (-1: none, or a cut edge), the counts of
    open edges and of edges that are shared by more than two sides or by two sides running
    the same way, and the panel pairs across the cut edges ``cuts`` (sorted vertex
    pairs)."""
    topo = topology.edge_topology(q)
    nb = -np.ones((q.shape[0], 4), dtype=np.int64)
    count = topo.count
    pair = np.flatnonzero(count == 2)
    s0, s1 = topo.first[pair], topo.first[pair] + 1
    p0, k0 = topo.side_panel[s0], topo.side_slot[s0]
    p1, k1 = topo.side_panel[s1], topo.side_slot[s1]
    boundary = int(np.sum(count == 1))
    misoriented = int(np.sum(count > 2)) + int(
        np.sum(topo.side_forward[s0] == topo.side_forward[s1])
    )
    cut = np.zeros(len(pair), dtype=bool)
    if cuts and q.size:
        nv = int(q.max()) + 1
        keys = np.array([a * nv + b for a, b in cuts if b < nv], dtype=np.int64)
        edges = topo.edges[pair]
        cut = np.isin(edges[:, 0] * nv + edges[:, 1], keys)
    nb[p0[~cut], k0[~cut]] = p1[~cut]
    nb[p1[~cut], k1[~cut]] = p0[~cut]
    cut_pairs = {(int(min(a, b)), int(max(a, b))) for a, b in zip(p0[cut], p1[cut])}
    return nb, boundary, misoriented, cut_pairs
