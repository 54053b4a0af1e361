"""Where a lifting surface's wake meets a body: the line the wake's inboard edge follows.

A wing root trimmed by a fuselage sheds its wake from the junction outward.  Left as a
straight sheet along +x, the wake's inboard edge is a free vortex of the root strip's
whole strength trailing beside the body (the fuselage's tail cone falls away from it),
which pulls on the body as the square of the angle of attack.  Whole-aircraft panel codes
attach the wake to the body instead (VSAERO: Maskew, NASA CR-4023, 1987; the wake's
inboard edge lies on the body surface along panel edges, and the body's doublets take the
jump across it).  Here the root strip's wake plane (through its trailing-edge segment and
+x) is extended inboard to where it meets the body: the body panels it crosses behind the
junction are split along it, so the line is made of panel edges, and the wake then fills
the plane from that line to the strip's own wake (:func:`icecore.flow.problem.wake_panels`).
Where the line reaches the plane of symmetry (or the body ends), the wake runs on
downstream from there: the two halves' wakes meet at y = 0 with the same strength in a
symmetric flow, so no free vortex trails along the body or behind it.
"""

from __future__ import annotations

import numpy as np

from icecore.geometry.mesh import BodyLine, TrailingEdge

__all__ = ["attach_wakes"]

X = np.array([1.0, 0.0, 0.0])


def attach_wakes(
    verts: np.ndarray,
    quads: np.ndarray,
    origin: np.ndarray,
    body: np.ndarray,
    te: TrailingEdge | None,
    te_vertices: list[tuple[int, int]],
    tol: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, TrailingEdge | None, list[tuple[int, int]]]:
    """Split body panels along each junction's wake plane and record the body lines.

    Parameters
    ----------
    verts : (V, 3) float64
        Vertices of the united surface, m.
    quads : (N, 4) int64
        Its panels (triangles as quads with a repeated corner).
    origin : (N,) int64
        The original quad each panel came from (the pieces of a split panel keep it).
    body : (N,) int64
        The body (without a Kutta edge: fuselage, nacelle) each panel belongs to, -1 for
        lifting surfaces.
    te : TrailingEdge or None
        The surface's trailing edges.
    te_vertices : list of (int, int)
        Vertex indices of each strip's ``start`` and ``end``.
    tol : float
        Distance under which two points are the same, m.

    Returns
    -------
    verts, quads, origin, te, line_edges
        The mesh with the crossed body panels split (new panels appended, a split panel's
        first piece in its place, so earlier panel indices keep their meaning), the
        trailing edge with its ``body_lines``, and the vertex pairs of every body line
        (cut edges: the surface gradient does not difference across them).
    """
    if te is None:
        return verts, quads, origin, te, []
    body_of_vertex = -np.ones(verts.shape[0], dtype=np.int64)
    body_of_vertex[quads[body >= 0].ravel()] = np.repeat(body[body >= 0], 4)
    lines, line_edges = [], []
    verts, quads, origin, body = verts.copy(), quads.copy(), origin.copy(), body.copy()
    # edge -> the vertex a plane put on it: the two halves' planes of a symmetric aircraft
    # cross the edges on the plane of symmetry at the same points
    crossing: dict[tuple[int, int], int] = {}
    for s, (i, j) in enumerate(te_vertices):
        for at_start, v in ((True, i), (False, j)):
            b = body_of_vertex[v]
            if b < 0:
                continue
            t = te.end[s] - te.start[s]
            n = np.cross(t, X)
            if np.linalg.norm(n) < 1e-9 * np.linalg.norm(t):
                continue  # a trailing edge along the stream sheds no sheet to attach
            n /= np.linalg.norm(n)
            verts, quads, origin, body = _split(verts, quads, origin, body, b, v, n, tol, crossing)
            path = _walk(verts, quads, body, b, v, n, tol)
            if len(path) < 2:
                continue
            line_edges += list(zip(path[:-1], path[1:]))
            points = verts[path]
            # the wake needs panels only where the line leaves the strip's own edge line
            off = np.linalg.norm(np.cross(points - points[0], X), axis=1)
            first = max(int(np.argmax(off > tol)) - 1, 0) if np.any(off > tol) else None
            if first is None:
                continue
            lines.append(BodyLine(strip=s, at_start=at_start, points=points[first:].copy()))
    quads, origin, body = _conform(verts, quads, origin, body, crossing)
    if not lines and not line_edges:
        return verts, quads, origin, te, []
    te = TrailingEdge(te.start, te.end, te.upper, te.lower, body_lines=tuple(lines))
    return verts, quads, origin, te, line_edges


def _side(verts: np.ndarray, junction: int, tol: float) -> float:
    """+1 or -1: the half (y > 0 or y < 0) the junction lies in; 0 on the plane y = 0."""
    y = verts[junction, 1]
    return 0.0 if abs(y) <= tol else float(np.sign(y))


def _split(verts, quads, origin, body, which, junction, n, tol, crossing):
    """Split every panel of body ``which`` that the plane through ``verts[junction]`` with
    unit normal ``n`` crosses downstream of the junction, on the junction's side of y = 0."""
    is_body = body == which
    p0 = verts[junction]
    side = _side(verts, junction, tol)
    d = (verts - p0) @ n
    # vertices a hair off the plane go onto it rather than leave a sliver beside it, but
    # never by more than a tenth of their own shortest edge: on a pointed tail's last
    # rings the panels are far smaller than the body's, and a hair there would fold a
    # vertex onto its neighbour
    body_v = np.unique(quads[is_body].ravel())
    ea, eb, length = _body_edges(verts, quads, is_body)
    shortest = np.full(len(verts), np.inf)
    np.minimum.at(shortest, ea, length)
    np.minimum.at(shortest, eb, length)
    typical = float(np.median(length)) if length.size else 1.0  # the body's panel size
    hair = np.minimum(1e-3 * typical, 0.1 * shortest)
    near = body_v[(np.abs(d[body_v]) < hair[body_v])]
    near = near[(verts[near, 0] > p0[0] + tol) & (side * verts[near, 1] >= -tol)]
    verts[near] -= d[near, None] * n[None, :]
    d[near] = 0.0
    d[np.abs(d) <= tol] = 0.0
    new_verts: list[np.ndarray] = []
    out_quads, out_origin, out_body = [], [], []

    def cross_at(a: int, b: int) -> int:
        key = (a, b) if a < b else (b, a)
        known = crossing.get(key)
        if known is not None and known < verts.shape[0] and abs(d[known]) <= tol:
            return known
        if known is None or known < verts.shape[0]:
            # a mirror-invariant order of the end points (x, z, |y|), so both halves of a
            # symmetric aircraft get mirror-image vertices to the bit
            pa, pb = (a, b) if _order(verts[a]) <= _order(verts[b]) else (b, a)
            t = d[pa] / (d[pa] - d[pb])
            point = verts[pa] + t * (verts[pb] - verts[pa])
            if abs(verts[a, 1]) <= tol and abs(verts[b, 1]) <= tol:
                point[1] = 0.0
            crossing[key] = verts.shape[0] + len(new_verts)
            new_verts.append(point)
        return crossing[key]

    # the panels the plane crosses, and those with an edge in it, downstream of the
    # junction on its side of y = 0: (on-plane vertices, crossed edges) of each
    touched: dict[int, tuple[set, set]] = {}
    for p in np.flatnonzero(is_body):
        ring = _ring(quads[p])
        dp = d[ring]
        if side != 0.0 and np.any(side * verts[ring, 1] < -tol):
            continue
        on = {a for a in ring if d[a] == 0}
        crossed = set()
        on_x = [verts[a, 0] for a in on]
        for k, a in enumerate(ring):
            b = ring[(k + 1) % len(ring)]
            if d[a] * d[b] < 0:
                crossed.add((a, b) if a < b else (b, a))
                on_x.append(verts[a, 0] + d[a] / (d[a] - d[b]) * (verts[b, 0] - verts[a, 0]))
        if len(on_x) < 2 or min(on_x) < p0[0] - tol:
            continue  # not crossed, or crossed ahead of the junction
        touched[int(p)] = (on, crossed)
    # only the panels along the line from the junction: the plane may cut the body
    # elsewhere (a nacelle's duct behind a pylon), and those panels stay whole
    by_key: dict = {}
    for p, (on, crossed) in touched.items():
        for key in [*on, *crossed]:
            by_key.setdefault(key, []).append(p)
    along, todo, seen = set(), [junction], {junction}
    while todo:
        key = todo.pop()
        for p in by_key.get(key, ()):
            if p in along:
                continue
            along.add(p)
            for k2 in [*touched[p][0], *touched[p][1]]:
                if k2 not in seen:
                    seen.add(k2)
                    todo.append(k2)
    for p in sorted(along):
        ring = _ring(quads[p])
        dp = d[ring]
        if not (np.any(dp > 0) and np.any(dp < 0)):
            continue  # an edge in the plane: nothing to split
        above, below = [], []
        for k, a in enumerate(ring):
            b = ring[(k + 1) % len(ring)]
            if d[a] >= 0:
                above.append(a)
            if d[a] <= 0:
                below.append(a)
            if d[a] * d[b] < 0:
                c = cross_at(a, b)
                above.append(c)
                below.append(c)
        pieces = [q for poly in (above, below) for q in _quads_of(poly)]
        quads[p] = pieces[0]
        for q in pieces[1:]:
            out_quads.append(q)
            out_origin.append(origin[p])
            out_body.append(which)
    if new_verts:
        verts = np.concatenate([verts, np.asarray(new_verts)])
    if out_quads:
        quads = np.concatenate([quads, np.asarray(out_quads, dtype=np.int64)])
        origin = np.concatenate([origin, np.asarray(out_origin, dtype=np.int64)])
        body = np.concatenate([body, np.asarray(out_body, dtype=np.int64)])
    return verts, quads, origin, body


def _conform(verts, quads, origin, body, crossing):
    """Split the panels that still hold an edge a plane put a vertex on: where a line
    stops short of the other half's (a single pylon's reaching y = 0, a plane that cuts a
    nacelle round to ahead of the junction) the neighbour beyond was not split, and the
    vertex would leave a hole in the surface there."""
    quads, origin, body = list(quads), list(origin), list(body)
    todo = list(range(len(quads)))
    while todo:
        p = todo.pop()
        ring = _ring(quads[p])
        for k, a in enumerate(ring):
            b = ring[(k + 1) % len(ring)]
            c = crossing.get((a, b) if a < b else (b, a))
            if c is not None and c < verts.shape[0]:
                # start at the new vertex: the first piece is then a whole quad
                pieces = _quads_of([c, *ring[k + 1 :], *ring[: k + 1]])
                quads[p] = np.asarray(pieces[0], dtype=np.int64)
                todo.append(p)  # another of its edges may hold a vertex too
                for q in pieces[1:]:
                    todo.append(len(quads))
                    quads.append(np.asarray(q, dtype=np.int64))
                    origin.append(origin[p])
                    body.append(body[p])
                break
    return np.asarray(quads, dtype=np.int64), np.asarray(origin), np.asarray(body)


def _walk(verts, quads, body, which, junction, n, tol) -> list[int]:
    """The edges of body ``which`` in the plane, from the junction downstream: vertex
    indices."""
    p0 = verts[junction]
    is_body = body == which
    wing_vertex = np.zeros(verts.shape[0], dtype=bool)
    wing_vertex[quads[body < 0].ravel()] = True
    d = (verts - p0) @ n
    on = np.abs(d) <= tol
    side = _side(verts, junction, tol)
    adj: dict[int, set[int]] = {}
    for q in quads[is_body]:
        ring = _ring(q)
        for k, a in enumerate(ring):
            b = ring[(k + 1) % len(ring)]
            if on[a] and on[b]:
                adj.setdefault(a, set()).add(b)
                adj.setdefault(b, set()).add(a)
    path, seen = [junction], {junction}
    while True:
        here = path[-1]
        if len(path) > 1 and side != 0.0 and abs(verts[here, 1]) <= tol:
            break  # the plane of symmetry: the other half's line goes on from here
        ahead = [
            b
            for b in adj.get(here, ())
            if b not in seen
            and not wing_vertex[b]
            and verts[b, 0] > verts[here, 0] + tol
            and (side == 0.0 or side * verts[b, 1] >= -tol)
        ]
        if not ahead:
            break
        nxt = max(ahead, key=lambda b: verts[b, 0])
        path.append(nxt)
        seen.add(nxt)
    return path


def _ring(q: np.ndarray) -> list[int]:
    """A panel's distinct corners in order."""
    q = [int(v) for v in q]
    return [v for k, v in enumerate(q) if v != q[k - 1]]


def _quads_of(poly: list[int]) -> list[list[int]]:
    """A convex polygon of 3 to 6 corners as quads (a triangle repeats its last corner)."""
    poly = [v for k, v in enumerate(poly) if v != poly[k - 1]]
    if len(poly) == 3:
        return [[*poly, poly[2]]]
    if len(poly) == 4:
        return [poly]
    if len(poly) == 5:
        return [poly[:4], [poly[0], poly[3], poly[4], poly[4]]]
    return [poly[:4], [poly[0], *poly[3:6]]]


def _order(p: np.ndarray) -> tuple[float, float, float]:
    return (float(p[0]), float(p[2]), abs(float(p[1])))


def _body_edges(verts, quads, is_body) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The nonzero sides of the body's panels: their end vertices and lengths (m)."""
    q = quads[is_body]
    a, b = q.ravel(), np.roll(q, -1, axis=1).ravel()
    length = np.linalg.norm(verts[a] - verts[b], axis=1)
    keep = length > 0
    return a[keep], b[keep], length[keep]
