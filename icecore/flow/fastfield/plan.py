"""The plan: where the grids go and how the panels are grouped (:class:`_Plan`), for one
wing (:func:`_plan_wing`) or several bodies (:func:`_plan_bodies`), and the release grids
along the leading edge the pieces leave (:class:`ReleaseLine`, :func:`release_levels`)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import scipy.cluster.vq


@dataclass(frozen=True)
class ReleaseLine:
    """Where the pieces leave a lifting surface's leading edge: the release points (m),
    the edge's direction there and the local chord (m), as tuples of floats (hashable by
    value: a flow caches its fast field under it).  Build with :meth:`of`."""

    points: tuple
    axis: tuple
    chord: float

    @classmethod
    def of(cls, points, axis, chord: float) -> ReleaseLine:
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return cls(
            tuple(tuple(float(v) for v in p) for p in pts),
            tuple(float(v) for v in np.asarray(axis, dtype=np.float64).reshape(3)),
            float(chord),
        )


#: The release grids (:func:`release_levels`), finest first: the spacing along the stream,
#: along the edge and across it, and how far the box reaches beyond the release points
#: along the same three axes (lower, upper), all in chords.  The finest spacing that passes
#: the fast field's check where the pieces start, in the smallest boxes that hold their
#: first steps, for the shortest set-up and flight (measurements: docs/developer/history.md).
RELEASE_LEVELS = (
    ((0.002, 0.15, 0.002), (-0.02, -0.15, -0.04), (0.03, 0.15, 0.04)),
    ((0.015, 0.15, 0.015), (-0.06, -0.3, -0.14), (0.25, 0.3, 0.14)),
)


def release_levels(line: ReleaseLine | None, levels=RELEASE_LEVELS) -> list:
    """The release grids' levels about ``line``: [(o (3,), b (3, 3), n (3,))], node
    (i, j, k) at ``o + b @ (i, j, k)``.  The lattice's axes are the stream (x), the edge
    and their normal, so the coarse spacing along the edge follows a swept one; none for
    an edge within 25 degrees of the stream (no leading edge to follow)."""
    if line is None:
        return []
    a = np.asarray(line.axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    x = np.array([1.0, 0.0, 0.0])
    if abs(a[0]) > math.cos(math.radians(25.0)):
        return []
    n3 = np.cross(x, a)
    axes = np.column_stack([x, a, n3 / np.linalg.norm(n3)])
    pts = np.asarray(line.points, dtype=np.float64).reshape(-1, 3)
    p0 = pts[0]
    c = np.linalg.solve(axes, (pts - p0).T).T
    out = []
    for h, lo, hi in levels:
        h = np.asarray(h, dtype=np.float64) * line.chord
        i0 = np.floor((c.min(axis=0) + np.asarray(lo) * line.chord) / h).astype(np.int64) - 1
        i1 = np.ceil((c.max(axis=0) + np.asarray(hi) * line.chord) / h).astype(np.int64) + 1
        b = axes * h
        out.append((p0 + b @ i0, b, i1 - i0 + 1))
    return out


@dataclass(frozen=True, eq=False)
class _Plan:
    """Where the grids go and how the panels are grouped (:func:`build_fast_field`).

    ``boxes``/``spacings``: the whole-body levels, finest first.  ``labels`` (N_body,):
    the tree's panel clusters, ordered so that each of the first ``own`` clusters is its
    own cluster-tier group and the rest form one more group (none when ``own`` equals the
    cluster count).  ``tier_box``/``tier_h``: the cluster tier's grid.  ``tree_labels``:
    the same clusters in an order that does not depend on where the pieces start, for the
    whole-body levels' tree sums (their values are then shared by every plan on the
    geometry, :class:`_NodeStore`; default ``labels``).  ``release``: the release grids'
    levels (:func:`release_levels`), none without a release line."""

    boxes: list
    spacings: list
    labels: np.ndarray
    own: int
    tier_box: tuple
    tier_h: float
    info: dict
    tree_labels: np.ndarray | None = None
    release: list = dataclasses.field(default_factory=list)


def _kmeans(points: np.ndarray, k: int) -> np.ndarray:
    """Labels 0 .. k'-1 (k' <= k: empty clusters dropped) of a seeded k-means."""
    if k <= 1 or len(points) <= 1:
        return np.zeros(len(points), dtype=np.int64)
    _, labels = scipy.cluster.vq.kmeans2(points, k, seed=0, minit="++")
    return np.unique(labels, return_inverse=True)[1].reshape(-1).astype(np.int64)


#: How far upstream of its release points (in local chords) a piece is tabulated for:
#: released just ahead of a leading edge, the pieces move downstream.  Measured, 1,000
#: pieces each on the Table 3.2 wing at -5, 0, 5 and 13 degrees, with the fastest and
#: widest initial motions of the sensitivity ranges, the release 3 cm ahead, the lightest
#: and smallest plates, and on a 30 degree swept wing: none came more than 0.09 chord
#: upstream of its release point (at 13 degrees).
UPSTREAM_REACH = 0.25


def _span_slab(corners: np.ndarray, y0: float, y1: float) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) (3,) m of the panels ``corners`` (N, 4, 3) that reach into the span stations
    [y0, y1]: a bound on the part of the surface there (the whole surface where none do)."""
    y = corners[..., 1]
    sel = (y.max(axis=1) >= y0) & (y.min(axis=1) <= y1)
    pts = corners[sel if sel.any() else slice(None)].reshape(-1, 3)
    return pts.min(axis=0), pts.max(axis=0)


def _plan_wing(
    sol, plane_x, h_fine, h_coarse, panels_per_cluster, near_level, y_range, release_line=None
):
    """The one-wing plan: nested boxes about the whole wing, every cluster its own group.
    With ``y_range``, the levels next to the wing cover only the part of it near the release
    stations; with ``release_line``, no level reaches further upstream of the release
    points than :data:`UPSTREAM_REACH` chords."""
    mesh = sol.mesh
    chord = float(mesh.info.get("mean_chord", np.ptp(mesh.vertices[:, 0]) or 1.0))
    h1 = float(h_fine or 0.05 * chord)
    h0 = float(h_coarse or 0.25 * chord)
    lo = mesh.vertices.min(axis=0)
    hi = mesh.vertices.max(axis=0)
    if plane_x is None:
        plane_x = float(hi[0] + 6.5 * chord)
    span = float(np.ptp(mesh.vertices[:, 1]))
    nb = mesh.n_panels
    k = int(np.clip(round(nb / max(panels_per_cluster, 1)), min(8, nb), 63))
    labels = _kmeans(mesh.centroids, k)
    # whole-body tier: finest first; the coarse level covers the flight domain
    lo2 = np.array([lo[0] - 1.5 * chord, lo[1] - 0.4 * span - chord, lo[2] - 3.5 * chord])
    hi2 = np.array(
        [max(hi[0], plane_x) + 0.5 * chord, hi[1] + 0.4 * span + chord, hi[2] + 3.5 * chord]
    )
    # the box within 0.15 chord is the cluster tier's, and the near level's if it has one
    margins = [0.15 * chord, 0.3 * chord, 1.2 * chord]
    boxes = [(lo - m, hi + m) for m in margins]
    if y_range is not None:
        # next to the wing a piece is milliseconds from its release and close to its
        # release station: each near level reaches its own margin plus a quarter chord
        # either side of the stations (measured: the pieces over the wing stay within it),
        # and along the stream and across the wing its own margin about the part of the
        # wing there (a swept or tapered wing's other stations lie elsewhere); further out
        # the coarse level covers the spread of the footprint
        y0, y1 = sorted(float(v) for v in y_range)
        for (box_lo, box_hi), m in zip(boxes, margins):
            box_lo[1] = max(box_lo[1], y0 - m - 0.25 * chord)
            box_hi[1] = min(box_hi[1], y1 + m + 0.25 * chord)
            s_lo, s_hi = _span_slab(mesh.corners, box_lo[1], box_hi[1])
            box_lo[[0, 2]] = np.maximum(box_lo[[0, 2]], s_lo[[0, 2]] - m)
            box_hi[[0, 2]] = np.minimum(box_hi[[0, 2]], s_hi[[0, 2]] + m)
        lo2[1] = max(lo2[1], y0 - 0.4 * span - chord)
        hi2[1] = min(hi2[1], y1 + 0.4 * span + chord)
    boxes.append((lo2, hi2))
    if release_line is not None:
        x0 = min(p[0] for p in release_line.points) - UPSTREAM_REACH * release_line.chord
        for box_lo, _ in boxes:
            box_lo[0] = max(box_lo[0], x0)
    tier_box = boxes[0]
    if not near_level:
        boxes = boxes[1:]
    spacings = ([0.5 * h1] if near_level else []) + [h1, 2.0 * h1, h0]
    own = int(labels.max()) + 1
    info = {"plane_x": plane_x, "y_range": y_range}
    return _Plan(boxes, spacings, labels, own, tier_box, h1, info)


#: The whole-body levels next to the shed surface of an aircraft, finest first: (spacing,
#: margin about its bounding box), both in units of its chord at the stations (the wing
#: plan's three levels); and next to each other component, in units of its size.  A
#: spacing of 0.2 of a size fails the check half a diameter from a nacelle, so the
#: pieces passing it would take exact sums; the shed surface's finest level on every
#: component would hold 2.5 times the nodes (the levels' arrays are whole though filled
#: where read: 2.8 million on the jet, a 1.6 GB flow, over the app's flow cache).
#: Measurements: docs/developer/history.md.
SHED_LEVELS = ((0.025, 0.15), (0.05, 0.3), (0.1, 1.2))
BODY_LEVELS = ((0.05, 0.3), (0.1, 1.2))


def _plan_bodies(sol, plane_x, panels_per_cluster, release):
    """The plan for several bodies (an aircraft), around where the pieces go.

    The surface the pieces leave (the component nearest the release points) gets the
    levels of :data:`SHED_LEVELS`, on its chord at the stations and cut to the release
    stations along its span, and the cluster tier; every other component those of
    :data:`BODY_LEVELS`, on its own size (the median of its bounding-box extents: a tail's
    chord, a fuselage's or nacelle's diameter).  All levels are cut to the flight corridor, the coarse level:
    from just upstream of the release points to past the collection plane, the
    footprint's spread across and above.  What lies outside every grid takes the exact
    sum, so this only decides speed."""
    mesh = sol.mesh
    comp = mesh.component
    corners = mesh.corners
    rel = np.atleast_2d(np.asarray(release, dtype=np.float64))
    r_lo, r_hi = rel.min(axis=0), rel.max(axis=0)
    centre = 0.5 * (r_lo + r_hi)
    s = int(comp[np.argmin(np.sum((mesh.centroids - centre) ** 2, axis=1))])
    n_comp = int(comp.max()) + 1
    lo_k = np.array([corners[comp == k].reshape(-1, 3).min(axis=0) for k in range(n_comp)])
    hi_k = np.array([corners[comp == k].reshape(-1, 3).max(axis=0) for k in range(n_comp)])
    ext = hi_k - lo_k
    scale = np.median(ext, axis=1)
    # the shed surface's span axis (its longest extent across the stream) and its chord
    # at the stations: the streamwise extent of its panels about each release point,
    # averaged (a swept edge's whole length would otherwise count its sweep as chord)
    ax = 1 + int(np.argmax(ext[s, 1:]))
    on_s = comp == s
    chords = []
    for p in rel:
        band = on_s & (np.abs(mesh.centroids[:, ax] - p[ax]) <= 0.5 * scale[s])
        if band.any():
            chords.append(float(np.ptp(corners[band][:, :, 0])))
    chord = float(np.mean(chords)) if chords else float(scale[s])
    scale[s] = chord
    if plane_x is None:
        plane_x = float(r_hi[0] + 6.5 * chord)
    # the footprint spreads with the span on the release side (a wing's half, not both)
    half = float(ext[s, ax])
    if lo_k[s, ax] < centre[ax] < hi_k[s, ax] and lo_k[s, ax] < 0.0 < hi_k[s, ax]:
        half = float(hi_k[s, ax] if centre[ax] >= 0.0 else -lo_k[s, ax])
    spread = 0.4 * half + chord
    lo2 = r_lo - np.array([1.5 * chord, spread, 3.5 * chord])
    hi2 = r_hi + np.array([0.0, spread, 3.5 * chord])
    hi2[0] = max(r_hi[0], plane_x) + 0.5 * chord
    levels = []
    for k in range(n_comp):
        for h, frac in SHED_LEVELS if k == s else BODY_LEVELS:
            hh = h * float(scale[k])
            m = frac * float(scale[k])
            a, b = lo_k[k] - m, hi_k[k] + m
            if k == s:
                a[ax] = max(a[ax], r_lo[ax] - m - 0.25 * chord)
                b[ax] = min(b[ax], r_hi[ax] + m + 0.25 * chord)
            a, b = np.maximum(a, lo2), np.minimum(b, hi2)
            if np.all(b > a):
                levels.append((hh, k == s, a, b))
    # finest first; at equal spacing the shed surface's level first
    levels.sort(key=lambda lv: (lv[0], not lv[1]))
    boxes = [(a, b) for _, _, a, b in levels] + [(lo2, hi2)]
    spacings = [hh for hh, _, _, _ in levels] + [0.25 * chord]
    # the cluster tier covers the shed surface's finest box, where the pieces start (a small
    # component, a pylon, may have a finer level of its own elsewhere)
    shed_boxes = [(a, b) for _, own, a, b in levels if own]
    tier_box = shed_boxes[0] if shed_boxes else boxes[0]
    # panel clusters per component (a cluster never straddles two bodies)
    ppc = max(panels_per_cluster, 1)
    labels = np.empty(mesh.n_panels, dtype=np.int64)
    nxt = 0
    for k in range(n_comp):
        idx = np.flatnonzero(comp == k)
        lab = _kmeans(mesh.centroids[idx], max(1, round(len(idx) / ppc)))
        labels[idx] = lab + nxt
        nxt += int(lab.max()) + 1
    # the cluster tier's own groups: the clusters that reach its box, of any component (a
    # fuselage's next to a wing root as well as the wing's own; summed exactly there they
    # cost a piece passing the junction twice the edges).  A cluster further away is
    # smooth there, and joins the rest
    reach = 0.5 * chord
    own_mask = np.zeros(nxt, dtype=bool)
    for c in range(nxt):
        sel = labels == c
        pts = corners[sel].reshape(-1, 3)
        own_mask[c] = bool(
            np.all(pts.max(axis=0) >= tier_box[0] - reach)
            and np.all(pts.min(axis=0) <= tier_box[1] + reach)
        )
    order = np.concatenate([np.flatnonzero(own_mask), np.flatnonzero(~own_mask)])
    rank = np.empty(nxt, dtype=np.int64)
    rank[order] = np.arange(nxt)
    canonical, labels = labels, rank[labels]
    info = {
        "plane_x": plane_x,
        "release": rel.tolist(),
        "shed_component": mesh.component_names[s],
        "scales": {mesh.component_names[k]: float(scale[k]) for k in range(n_comp)},
    }
    own = int(own_mask.sum())
    return _Plan(boxes, spacings, labels, own, tier_box, 0.05 * chord, info, canonical)
