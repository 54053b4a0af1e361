"""Mesh checks that say what is wrong and where: edge topology, orientation, the winding
number.

The panel method needs one closed, consistently outward-oriented surface: every panel
edge shared by exactly two panels that run it in opposite directions, and a positive
enclosed volume per closed shell.  :func:`edge_topology` tabulates the edges once;
:func:`check_topology` raises :class:`~icecore.geometry.mesh.MeshError` naming the first
offending edges, panels and coordinates (or, with ``fix_normals``, reorients the panels);
:func:`winding_numbers` and :func:`check_watertight` test the surface as a whole with the
solid angle it subtends (4 pi k, k in {0, 1} everywhere off a closed non-overlapping
surface; a gap gives a fraction, two overlapping bodies give 2).

Pure NumPy: geometry sits below the flow layer, so it does not use the flow kernels'
``solid_angle_sum``.
"""

from __future__ import annotations

import numpy as np

from icecore.geometry.mesh import MeshError
from icecore.geometry.topology import (
    _SHOW,
    EdgeTopology,
    _locate_edges,
    _pt,
    _shell_volumes,
    _shells,
    edge_topology,
    locate_misoriented,
    locate_nonmanifold,
    locate_open_edges,
    triangles_of,
)

__all__ = [
    "EdgeTopology",
    "check_topology",
    "check_watertight",
    "edge_topology",
    "locate_open_edges",
    "triangles_of",
    "winding_numbers",
]


def _orient_consistently(quads: np.ndarray, topo: EdgeTopology, vertices) -> np.ndarray:
    """Flip panels so that every two-panel edge is run in opposite directions (a
    breadth-first walk over the edge graph from one panel per shell)."""
    n = quads.shape[0]
    two = np.flatnonzero(topo.count == 2)
    s = topo.first[two]
    a, b = topo.side_panel[s], topo.side_panel[s + 1]
    same = topo.side_forward[s] == topo.side_forward[s + 1]
    adj: list[list[tuple[int, bool]]] = [[] for _ in range(n)]
    for pa, pb, sm in zip(a.tolist(), b.tolist(), same.tolist()):
        adj[pa].append((pb, sm))
        adj[pb].append((pa, sm))
    flip = np.zeros(n, dtype=bool)
    seen = np.zeros(n, dtype=bool)
    for root in range(n):
        if seen[root]:
            continue
        seen[root] = True
        stack = [root]
        while stack:
            p = stack.pop()
            for r, sm in adj[p]:
                want = flip[p] ^ sm
                if not seen[r]:
                    seen[r] = True
                    flip[r] = want
                    stack.append(r)
    out = quads.copy()
    out[flip] = out[flip, ::-1]
    left = edge_topology(out).misoriented
    if left.size:
        raise MeshError(
            "mesh cannot be oriented consistently (a one-sided surface, such as a Moebius "
            "strip, or panels folded over each other); edges that stay misoriented: "
            + _locate_edges(vertices, edge_topology(out), left)
        )
    return out


def check_topology(
    vertices: np.ndarray,
    quads: np.ndarray,
    *,
    require_closed: bool = True,
    fix_normals: bool = False,
) -> np.ndarray:
    """Check that quads (N, 4) form closed, manifold, consistently outward shells.

    Parameters
    ----------
    vertices : (V, 3) float64
        Node coordinates (already merged), m.
    quads : (N, 4) int64
        Vertex indices of each panel (triangles repeat a corner).
    require_closed : bool
        Refuse open edges (holes); without it only manifoldness and orientation are
        checked (and the volume test is skipped).
    fix_normals : bool
        Reorient instead of refusing: flip panels to a consistent orientation (a walk over
        the edge graph), then flip every closed shell whose enclosed volume is negative.

    Returns
    -------
    (N, 4) int64
        The quads, reoriented where ``fix_normals`` asked for it.

    Raises
    ------
    MeshError
        Naming the problem, how many edges or shells have it, and the first ones with
        their vertex and panel indices and coordinates.
    """
    v = np.asarray(vertices, dtype=np.float64)
    q = np.asarray(quads, dtype=np.int64)
    topo = edge_topology(q)
    if np.any(topo.count > 2):
        raise MeshError(locate_nonmanifold(v, topo))
    if require_closed and np.any(topo.count == 1):
        raise MeshError(locate_open_edges(v, topo))
    if topo.misoriented.size:
        if not fix_normals:
            hint = "Pass fix_normals=True to reorient the panels consistently"
            raise MeshError(locate_misoriented(v, topo, hint))
        q = _orient_consistently(q, topo, v)
        topo = edge_topology(q)
    if not require_closed:
        return q
    n_shells, labels = _shells(q, topo)
    vol = _shell_volumes(v, q, labels, n_shells)
    inverted = np.flatnonzero(vol <= 0.0)
    if inverted.size and fix_normals:
        flip = np.isin(labels, inverted)
        q = q.copy()
        q[flip] = q[flip, ::-1]
    elif inverted.size:
        parts = []
        for s in inverted[:_SHOW]:
            members = np.flatnonzero(labels == s)
            centre = v[q[members].reshape(-1)].mean(axis=0)
            parts.append(
                f"shell {s} ({members.size} panels, first panel {members[0]}, around "
                f"{_pt(centre)}) encloses {vol[s]:.4g} m^3"
            )
        raise MeshError(
            f"mesh normals point inward: {inverted.size} of {n_shells} closed shell(s) have "
            f"a negative enclosed volume: " + "; ".join(parts) + ". Pass fix_normals=True "
            "to reorient them outward, or reverse the panels' vertex order"
        )
    return q


# ----------------------------------------------------------------------- winding number
def _triangle_solid_angle_sum(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Sum over triangles tri (T, 3, 3) of their signed solid angles seen from points
    p (P, 3), (P,): Van Oosterom & Strackee (1983), tan(Omega / 2) = a.(b x c) /
    (|a||b||c| + (a.b)|c| + (a.c)|b| + (b.c)|a|), positive for a triangle
    counter-clockwise seen from the side away from the point.  Component by component on
    (P, T) arrays: about 3x quicker than cross and einsum over a trailing axis of 3."""
    ax, ay, az = (tri[None, :, 0, i] - p[:, i, None] for i in range(3))
    bx, by, bz = (tri[None, :, 1, i] - p[:, i, None] for i in range(3))
    cx, cy, cz = (tri[None, :, 2, i] - p[:, i, None] for i in range(3))
    la = np.sqrt(ax * ax + ay * ay + az * az)
    lb = np.sqrt(bx * bx + by * by + bz * bz)
    lc = np.sqrt(cx * cx + cy * cy + cz * cz)
    num = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
    den = (
        la * lb * lc
        + (ax * bx + ay * by + az * bz) * lc
        + (ax * cx + ay * cy + az * cz) * lb
        + (bx * cx + by * cy + bz * cz) * la
    )
    return 2.0 * np.arctan2(num, den).sum(axis=1)


def winding_numbers(mesh, points, *, chunk: int = 50_000) -> np.ndarray:
    """Winding number k of a panel surface about each point: its solid angle / 4 pi.

    Each panel counts as the two triangles (0, 1, 2) and (0, 2, 3); adjacent panels share
    these edges, so a closed mesh is a closed triangulated surface and k is an integer to
    round-off at every point off it: 1 inside an outward-oriented body, 0 outside, 2
    inside two overlapping bodies, a fraction next to a gap.

    Parameters
    ----------
    mesh : PanelMesh
        The surface (its ``vertices`` and ``quads``).
    points : (P, 3) array_like
        Where to evaluate, m.
    chunk : int
        Largest number of point-triangle pairs evaluated at once (memory: about 200 bytes
        each; small chunks stay in cache).

    Returns
    -------
    (P,) float64
    """
    pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must have shape (P, 3); got {np.shape(points)}")
    tri_idx, _ = triangles_of(mesh.quads)
    tri = mesh.vertices[tri_idx]
    out = np.zeros(pts.shape[0])
    n_tri = max(tri.shape[0], 1)
    step_p = max(1, chunk // n_tri)
    step_t = min(n_tri, chunk)
    for i in range(0, pts.shape[0], step_p):
        p = pts[i : i + step_p]
        acc = np.zeros(p.shape[0])
        for j in range(0, tri.shape[0], step_t):
            acc += _triangle_solid_angle_sum(p, tri[j : j + step_t])
        out[i : i + step_p] = acc
    return out / (4.0 * np.pi)


def check_watertight(
    mesh,
    *,
    n_points: int = 1000,
    seed: int = 0,
    offset: float = 0.05,
    tol: float = 1e-6,
) -> np.ndarray:
    """Check with the winding number that a mesh is one watertight, non-overlapping
    surface: k in {0, 1} (within ``tol``) at points just off every sampled panel and at
    random points in the bounding box.

    Parameters
    ----------
    mesh : PanelMesh
        The surface.
    n_points : int
        Number of panels sampled (a point on each side of each, all panels when there are
        fewer) plus as many random points in the bounding box (10 % larger than the mesh).
    seed : int
        Seeds the sampling (``numpy.random.SeedSequence``).
    offset : float
        Distance of the near-surface points from the panel centroid along the normal, as a
        fraction of the panel size; the warp of a non-planar panel (the distance between
        its diagonals' midpoints) is added, so the points clear the triangulated surface.
    tol : float
        Largest accepted distance of k from 0 or 1.

    Returns
    -------
    (P,) float64
        The winding numbers at the sample points (all within ``tol`` of 0 or 1).

    Raises
    ------
    MeshError
        At the point furthest from an allowed value: k there, where it is and which panel
        it was placed next to (fractional k: a gap; k = 2 or more: bodies overlap or a
        panel lies inside another body; negative k: inward normals).
    """
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    n = mesh.n_panels
    panels = np.arange(n) if n <= n_points else rng.choice(n, size=n_points, replace=False)
    c = mesh.corners[panels]
    warp = np.linalg.norm(0.5 * (c[:, 0] + c[:, 2]) - 0.5 * (c[:, 1] + c[:, 3]), axis=1)
    d = (offset * mesh.sizes[panels] + warp)[:, None] * mesh.normals[panels]
    cen = mesh.centroids[panels]
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    pad = 0.05 * (hi - lo) + 1e-9
    box = rng.uniform(lo - pad, hi + pad, size=(n_points, 3))
    pts = np.concatenate([cen + d, cen - d, box])
    near = np.concatenate([panels, panels, -np.ones(n_points, dtype=np.int64)])
    k = winding_numbers(mesh, pts)
    dev = np.minimum(np.abs(k), np.abs(k - 1.0))
    worst = int(np.argmax(dev))
    if dev[worst] > tol:
        n_bad = int(np.count_nonzero(dev > tol))
        kw = float(k[worst])
        if kw > 1.5:
            why = "bodies overlap (or a panel lies inside another body)"
        elif kw < -0.5:
            why = "normals point inward"
        else:
            why = "the surface has a gap"
        where = (
            f"next to panel {near[worst]} (centroid {_pt(mesh.centroids[near[worst]])})"
            if near[worst] >= 0
            else "a random point in the bounding box"
        )
        raise MeshError(
            f"mesh is not one watertight non-overlapping surface: winding number {kw:.6g} "
            f"(should be 0 or 1) at {_pt(pts[worst])}, {where}; {why}. {n_bad} of "
            f"{pts.shape[0]} sample points are off by more than {tol:g}"
        )
    return k
