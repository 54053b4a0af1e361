"""Small panels made good: edge flips in the triangles a mesh boolean left, then the
slivers the flips cannot mend merged into quads (:func:`merge_slivers`).

Where the union (:func:`icecore.geometry.aircraft.unite`) cuts a coarse fuselage panel
along a dense intersection curve, manifold3d triangulates what is left of the panel with
ears along the curve: triangles whose three corners are consecutive points of the curve,
with an area a ten-thousandth of their neighbours'.  :func:`flip_edges` turns the diagonal
of each pair of such triangles (Lawson's flips: a flip is made where it raises the
smaller of the pair's smallest angles), so the ears become a fan from the panel's far
corners.  A flip never touches

* an edge between two components (the intersection curve is a feature line and stays),
* a panel outside ``cleanable`` (a lifting surface's panels, with their trailing-edge
  strips, and a nacelle's inlet and exhaust faces), nor a quad,
* a pair whose new triangles' normals would turn from the old pair's area-weighted
  normal, or from each other, by more than ``max_turn_deg``, or face against either old
  normal (no inverted or folded panel), or whose flip would move the surface by more than
  ``max_gap`` of the pair's size (the volume between the old and the new pair over their
  area: across a crease of the curved surface only a sliver whose apex lies on the
  diagonal is flipped).

No vertex moves, so the surface stays watertight, consistently oriented and, when the
cleaning is done on one half before it is mirrored, exactly symmetric.  Each new triangle
takes the ``origin`` (original quad) of the parent that covers more of it; both parents
are of the same component.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["flip_edges", "merge_slivers", "min_angles"]


# Small-vector arithmetic on 3-tuples of Python floats: the flips test a few thousand
# pairs of triangles, and numpy's per-call overhead on 3-vectors made up most of their time.


def _sub(u, v) -> tuple[float, float, float]:
    return (u[0] - v[0], u[1] - v[1], u[2] - v[2])


def _add(u, v) -> tuple[float, float, float]:
    return (u[0] + v[0], u[1] + v[1], u[2] + v[2])


def _cross(u, v) -> tuple[float, float, float]:
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def _dot(u, v) -> float:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _norm(u) -> float:
    return math.sqrt(_dot(u, u))


def _tri_normal(a, b, c) -> tuple[float, float, float]:
    return _cross(_sub(b, a), _sub(c, a))


def _min_angle(a, b, c) -> float:
    """Smallest interior angle (radians) of the triangle with corners a, b, c."""
    best = math.pi
    p = (a, b, c)
    for k in range(3):
        u = _sub(p[(k + 1) % 3], p[k])
        v = _sub(p[(k + 2) % 3], p[k])
        nu, nv = _norm(u), _norm(v)
        if nu == 0.0 or nv == 0.0:
            return 0.0
        best = min(best, math.acos(min(1.0, max(-1.0, _dot(u, v) / (nu * nv)))))
    return best


def min_angles(verts: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """Smallest interior angle (degrees) of each triangle (a quad with its last corner
    repeated); NaN for a quad."""
    out = np.full(len(quads), np.nan)
    v = np.asarray(verts, dtype=np.float64).tolist()
    for p, q in enumerate(np.asarray(quads).tolist()):
        if q[2] == q[3]:
            out[p] = math.degrees(_min_angle(v[q[0]], v[q[1]], v[q[2]]))
    return out


def _edges(q: list[int]) -> list[tuple[int, int]]:
    """The directed edges (i, j) of a panel's corners ``q`` (4), a collapsed one left out."""
    return [(q[k], q[(k + 1) % 4]) for k in range(4) if q[k] != q[(k + 1) % 4]]


def _owners(quads: np.ndarray) -> dict[tuple[int, int], int]:
    """Directed edge -> panel, over every panel (quads included, to see which edges exist
    and which panel lies across)."""
    return {e: p for p, q in enumerate(quads.tolist()) for e in _edges(q)}


def _angle(n1, n2) -> float:
    """The angle (degrees) between two vectors."""
    c = _dot(n1, n2) / (_norm(n1) * _norm(n2))
    return math.degrees(math.acos(min(1.0, max(-1.0, c))))


def _gap(a, b, c, d) -> float:
    """The volume (m^3) of the tetrahedron abcd."""
    return abs(_dot(_sub(b, a), _cross(_sub(c, a), _sub(d, a)))) / 6.0


def flip_edges(
    verts: np.ndarray,
    quads: np.ndarray,
    origin: np.ndarray,
    component: np.ndarray,
    cleanable: np.ndarray,
    *,
    max_turn_deg: float = 5.0,
    max_gap: float = 5e-3,
    max_passes: int = 100,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Lawson's edge flips between triangles of one component (see the module docstring).

    Parameters
    ----------
    verts : (V, 3) vertices.
    quads : (P, 4) panels; a triangle repeats its last corner (``[a, b, c, c]``).
    origin : (P,) the original quad each panel came from.
    component : (P,) each panel's component.
    cleanable : (P,) bool, the panels a flip may change.
    max_turn_deg : float
        Largest angle between a new triangle's normal and the old pair's area-weighted
        normal, and between the two new normals (neither may face against an old one).
    max_gap : float
        Largest mean gap between the old and the new pair (the volume between them over
        their area), relative to the square root of their area.

    Returns
    -------
    quads, origin, n_flips
        New arrays (the panels keep their places; a flipped pair's two slots are
        rewritten).
    """
    quads = np.array(quads, dtype=np.int64, copy=True)
    origin = np.array(origin, dtype=np.int64, copy=True)
    is_tri = (quads[:, 2] == quads[:, 3]) & cleanable
    owner = _owners(quads)
    V = np.asarray(verts, dtype=np.float64).tolist()

    def tri(p):
        return quads[p, :3].tolist()

    def try_flip(p1: int, a: int, b: int) -> bool:
        p2 = owner.get((b, a))
        if p2 is None or p2 == p1 or not is_tri[p2] or component[p2] != component[p1]:
            return False
        t1, t2 = tri(p1), tri(p2)
        c = t1[(t1.index(a) + 2) % 3]
        d = t2[(t2.index(b) + 2) % 3]
        if c == d or (c, d) in owner or (d, c) in owner:
            return False
        pa, pb, pc, pd = V[a], V[b], V[c], V[d]
        n1 = _tri_normal(pa, pb, pc)
        n2 = _tri_normal(pb, pa, pd)
        m1 = _tri_normal(pa, pd, pc)
        m2 = _tri_normal(pd, pb, pc)
        if min(_norm(m1), _norm(m2)) == 0.0:
            return False
        # the new pair lies in the old one's (area-weighted) plane and is not folded
        mean = _add(n1, n2)
        if _angle(m1, m2) > max_turn_deg:
            return False
        for m in (m1, m2):
            if _angle(m, mean) > max_turn_deg or _dot(m, n1) <= 0.0 or _dot(m, n2) <= 0.0:
                return False
        # and the surface moves little: the gap (the tetrahedron abcd over the pair's area)
        area = 0.5 * (_norm(n1) + _norm(n2))
        if _gap(pa, pb, pc, pd) / area > max_gap * math.sqrt(area):
            return False
        old = min(_min_angle(pa, pb, pc), _min_angle(pb, pa, pd))
        new = min(_min_angle(pa, pd, pc), _min_angle(pd, pb, pc))
        if new <= old * (1.0 + 1e-6) + 1e-12:
            return False
        # the parent covering more of the new pair: the one whose apex lies farther from ab
        ab = _sub(pb, pa)
        hc = _norm(_cross(_sub(pc, pa), ab))
        hd = _norm(_cross(_sub(pd, pa), ab))
        o = origin[p1] if hc >= hd else origin[p2]
        for e in ((a, b), (b, c), (c, a)):
            del owner[e]
        for e in ((b, a), (a, d), (d, b)):
            del owner[e]
        quads[p1] = (a, d, c, c)
        quads[p2] = (d, b, c, c)
        origin[p1] = origin[p2] = o
        for e in ((a, d), (d, c), (c, a)):
            owner[e] = p1
        for e in ((d, b), (b, c), (c, d)):
            owner[e] = p2
        return True

    n_flips = 0
    for _ in range(max_passes):
        flipped = 0
        for p in np.flatnonzero(is_tri).tolist():
            t = tri(p)
            for k in range(3):
                a, b = quads[p, k], quads[p, (k + 1) % 3]
                if a in t and b in t and try_flip(p, int(a), int(b)):
                    flipped += 1
                    break
        n_flips += flipped
        if not flipped:
            break
    return quads, origin, n_flips


def merge_slivers(
    verts: np.ndarray,
    quads: np.ndarray,
    origin: np.ndarray,
    component: np.ndarray,
    cleanable: np.ndarray,
    *,
    min_ratio: float = 0.01,
    max_turn_deg: float = 5.0,
    max_gap: float = 5e-3,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Merge each triangle smaller than ``min_ratio`` of its edge neighbours' mean area
    with a neighbouring triangle into one quad.

    What the flips (:func:`flip_edges`) leave small has a short edge on the intersection
    curve, whose vertices stay: a flip there cannot make it larger.  Its partner is a
    triangle across one of its other edges, of the same component and ``cleanable``; of
    the candidates the largest (not another sliver), provided the quad is convex in its
    plane and passes the flips' planarity tests
    (``max_turn_deg``, ``max_gap``; module docstring).  No vertex moves, so the surface
    stays watertight and consistently oriented.

    Parameters
    ----------
    verts, quads, origin, component, cleanable
        As :func:`flip_edges` takes them.
    min_ratio : float
        A triangle is a sliver below this fraction of its edge neighbours' mean area.

    Returns
    -------
    quads, origin, n_merged
        New arrays, without the merged triangles' slots (the quad takes the partner's).
    """
    quads = np.array(quads, dtype=np.int64, copy=True)
    origin = np.array(origin, dtype=np.int64, copy=True)
    P = np.asarray(verts, dtype=np.float64).tolist()
    is_tri = (quads[:, 2] == quads[:, 3]) & cleanable
    owner = _owners(quads)

    def area(p: int) -> float:
        c = [P[i] for i in quads[p].tolist()]
        return 0.5 * _norm(_cross(_sub(c[2], c[0]), _sub(c[3], c[1])))

    def neighbours(p: int) -> list[int]:
        return [owner[(j, i)] for i, j in _edges(quads[p].tolist()) if (j, i) in owner]

    def convex(q: list[int], normal) -> bool:
        for k in range(4):
            a, b, c = P[q[k - 1]], P[q[k]], P[q[(k + 1) % 4]]
            if _dot(_cross(_sub(c, b), _sub(a, b)), normal) <= 0.0:
                return False
        return True

    removed = np.zeros(len(quads), dtype=bool)
    n_merged = 0
    for p1 in np.flatnonzero(is_tri).tolist():
        if removed[p1] or not is_tri[p1]:
            continue
        nbs = neighbours(p1)
        if not nbs or area(p1) >= min_ratio * np.mean([area(o) for o in nbs]):
            continue
        t1 = quads[p1, :3].tolist()
        best = None
        for k in range(3):
            a, b = t1[k], t1[(k + 1) % 3]
            c = t1[(k + 2) % 3]
            p2 = owner.get((b, a))
            if p2 is None or removed[p2] or not is_tri[p2] or component[p2] != component[p1]:
                continue
            t2 = quads[p2, :3].tolist()
            d = t2[(t2.index(b) + 2) % 3]
            if d == c:
                continue
            n1 = _tri_normal(P[a], P[b], P[c])
            n2 = _tri_normal(P[b], P[a], P[d])
            normal = _add(n1, n2)
            if _angle(n1, n2) > max_turn_deg:
                continue
            a12 = 0.5 * (_norm(n1) + _norm(n2))
            if _gap(P[a], P[b], P[c], P[d]) / a12 > max_gap * math.sqrt(a12):
                continue
            quad = [a, d, b, c]
            if convex(quad, normal) and (best is None or area(p2) > best[0]):
                best = (area(p2), p2, quad)
        if best is None:
            continue
        _, p2, quad = best
        for q in (quads[p1].tolist(), quads[p2].tolist()):
            for e in _edges(q):
                del owner[e]
        big = p2 if area(p2) >= area(p1) else p1
        quads[p2] = quad
        origin[p2] = origin[big]
        for e in _edges(quad):
            owner[e] = p2
        removed[p1] = True
        is_tri[p2] = False
        n_merged += 1
    keep = ~removed
    return quads[keep], origin[keep], n_merged
