"""Where a lifting surface's wake meets a body downstream: the path that takes it round.

A flat wake shed along +x runs into whatever lies behind its trailing edge.  The thesis
wing-body's nacelle hangs with its lip's lower edge on the wing's chord plane: a wake
through the lip gave Cp = -240 there, and a wake stopped just ahead of it leaves its end,
a line vortex of the strip's whole strength, 2.5 cm from the lip (Cp = -16 there, and the
nacelle's load doubling between mesh levels).  A wake that is free to move is carried
round the body by the flow it induces, as a relaxed wake would be; here each strip's wake
that would enter a body instead bends smoothly under it (or over it, whichever is
nearer), keeping a clearance of a quarter of the body's half-height, and runs on beyond
at the lower level.  The bend is a cosine ramp ten times as long as its depth (a slope
of 9 degrees at most) that ends one clearance ahead of the body.  The drop is a function
of the point along the trailing edge alone, so neighbouring strips share their edges and
no free vortex line appears between them; strips whose edges need no drop keep their
straight wakes.  Where the bend does not fit between the trailing edge and the body, its
path would enter a body, or a strip it moves also sheds along a body line, the strips'
wakes stop before the body instead
(:func:`icecore.flow.problem.wake_panels`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from icecore.geometry.mesh import PanelMesh, WakeDetour

__all__ = ["detour_wakes", "first_entry"]

X = np.array([1.0, 0.0, 0.0])
#: the clearance kept from the body, in its half-height (half its larger y or z extent)
CLEARANCE = 0.25
#: the half-width of the band beside a point whose body it clears, in clearances
WINDOW = 2.0
#: the ramp's length in multiples of its largest drop
RAMP = 10.0
#: steps along the ramp
STEPS = 8
#: the points across a strip at which rays are cast downstream
ACROSS = np.array([0.1, 0.5, 0.9])


def surface_triangles(mesh: PanelMesh) -> tuple[np.ndarray, np.ndarray]:
    """The mesh's panels as triangles (2N, 3, 3) and the panel each came from."""
    c = mesh.corners
    tris = np.concatenate([c[:, [0, 1, 2]], c[:, [0, 2, 3]]])
    return tris, np.concatenate([np.arange(mesh.n_panels)] * 2)


def first_entry(
    origins: np.ndarray, d: np.ndarray, tris: np.ndarray, skip: float
) -> tuple[float, int]:
    """Smallest distance beyond ``skip`` at which rays from ``origins`` (k, 3) along the
    unit vector ``d`` enter a closed surface of triangles (T, 3, 3) (Moller-Trumbore), and
    the triangle entered (inf and -1 if none)."""
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    e1, e2 = b - a, c - a
    entering = np.cross(e1, e2) @ d < 0.0  # the outward normal faces the ray
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, p)
    ok = entering & (np.abs(det) > 1e-300)
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    best, which = np.inf, -1
    for o in origins:
        t_vec = o - a
        u = np.einsum("ij,ij->i", t_vec, p) * inv
        q = np.cross(t_vec, e1)
        v = (q @ d) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
        sel = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > skip)
        if sel.any():
            k = np.flatnonzero(sel)[np.argmin(t[sel])]
            if t[k] < best:
                best, which = float(t[k]), int(k)
    return best, which


def strip_hits(mesh: PanelMesh, d: np.ndarray, origins_of=None) -> list[tuple[float, int]]:
    """Per trailing-edge strip, the distance along ``d`` at which rays cast from across it
    first enter a panel of the mesh, and that panel's component (inf, -1 if none); hits
    within 1 mm (the surface the strip leaves from) are ignored.  ``origins_of(s)`` gives
    the rays' origins, by default across the strip's trailing-edge segment."""
    te = mesh.trailing_edge
    tris, panel = surface_triangles(mesh)
    out = []
    for s in range(te.n_strips):
        if origins_of is None:
            origins = te.start[s] + ACROSS[:, None] * (te.end[s] - te.start[s])
        else:
            origins = origins_of(s)
        hit, k = first_entry(origins, d, tris, skip=1e-3)
        out.append((hit, int(mesh.component[panel[k]]) if k >= 0 else -1))
    return out


def detour_wakes(mesh: PanelMesh) -> PanelMesh:
    """The mesh with a :class:`~icecore.geometry.mesh.WakeDetour` for each strip whose
    +x wake bends round a body of another component (see the module docstring)."""
    te = mesh.trailing_edge
    if te is None or len(mesh.component_names) < 2 or te.detours:
        return mesh
    own = mesh.component[te.upper]
    hits = strip_hits(mesh, X)
    blocked: dict[int, list[int]] = {}
    for s, (dist, comp) in enumerate(hits):
        if np.isfinite(dist) and comp != own[s]:
            blocked.setdefault(comp, []).append(s)
    detours: dict[int, WakeDetour] = {}
    tris, panel = surface_triangles(mesh)
    for comp, strips in sorted(blocked.items()):
        found = _detours_round(mesh, comp, strips, tris, panel)
        if found and not set(found) & set(detours):
            detours.update(found)
    if not detours:
        return mesh
    te = dataclasses.replace(te, detours=tuple(detours[s] for s in sorted(detours)))
    return dataclasses.replace(mesh, trailing_edge=te)


def _detours_round(mesh, comp, strips, tris, panel) -> dict[int, WakeDetour]:
    """The detours of the strips of the lifting surfaces of ``strips`` round component
    ``comp`` (empty where the bend does not fit or would enter a body)."""
    te = mesh.trailing_edge
    own = mesh.component[te.upper]
    body = tris[mesh.component[panel] == comp]
    pts = body.reshape(-1, 3)
    half = 0.5 * max(np.ptp(pts[:, 1]), np.ptp(pts[:, 2]))
    clear = CLEARANCE * half
    te_z = np.concatenate([te.start[strips, 2], te.end[strips, 2]])
    under = pts[:, 2].mean() > te_z.mean()
    candidates = np.flatnonzero(np.isin(own, own[strips]))
    # a point's drop is what the body needs within WINDOW clearances to either side: a
    # function of the point alone, so neighbouring strips share their edges, and the sheet
    # between two edges within 2 WINDOW clearances of each other clears the body too
    points = np.concatenate([te.start[candidates], te.end[candidates]])
    drop = np.zeros(len(points))
    for i, p in enumerate(points):
        # the planes through the body's vertices in the band find its faceted extreme
        w = WINDOW * clear
        ys = np.concatenate(
            [p[1] + w * np.linspace(-1.0, 1.0, 25), pts[np.abs(pts[:, 1] - p[1]) <= w, 1]]
        )
        ext = _extreme_z(body, np.unique(ys), lowest=under)
        ext = ext[np.isfinite(ext)]
        if ext.size:
            gap = p[2] - ext.min() if under else ext.max() - p[2]
            drop[i] = max(0.0, gap + clear)
    if not np.any(drop > 0.0):
        return {}
    d_start, d_end = drop[: len(candidates)], drop[len(candidates) :]
    moved = (d_start > 0.0) | (d_end > 0.0)
    if set(candidates[moved].tolist()) & {line.strip for line in te.body_lines}:
        return {}  # a body line's wake runs straight along +x beside the strip's own
    x_front = pts[:, 0].min()
    x_b = x_front - clear
    x_a = x_b - RAMP * drop.max()
    te_x = np.concatenate([te.start[candidates[moved], 0], te.end[candidates[moved], 0]])
    if x_a <= te_x.max() + clear:
        return {}
    t = np.linspace(0.0, 1.0, STEPS + 1)
    ramp = 0.5 * (1.0 - np.cos(np.pi * t))
    sign = -1.0 if under else 1.0

    def path(p: np.ndarray, dz: float) -> np.ndarray:
        out = np.empty((STEPS + 2, 3))
        out[0] = p
        out[1:, 0] = x_a + (x_b - x_a) * t
        out[1:, 1] = p[1]
        out[1:, 2] = p[2] + sign * dz * ramp
        return out

    found = {}
    for s, ds, de in zip(candidates[moved], d_start[moved], d_end[moved], strict=True):
        a, b = path(te.start[s], ds), path(te.end[s], de)
        for line in (a, 0.5 * (a + b), b):
            for k in range(len(line) - 1):
                step = line[k + 1] - line[k]
                length = float(np.linalg.norm(step))
                hit, _ = first_entry(line[k : k + 1], step / length, tris, skip=1e-3)
                if hit < length:
                    return {}
            # beyond the bend the wake must clear the body it bends round
            hit, k = first_entry(line[-1:], X, tris, skip=1e-3)
            if k >= 0 and mesh.component[panel[k]] == comp:
                return {}
        found[int(s)] = WakeDetour(strip=int(s), start=a, end=b)
    return found


def _extreme_z(tris: np.ndarray, ys: np.ndarray, lowest: bool) -> np.ndarray:
    """The lowest (or highest) z of the triangles' surface on each plane y = ``ys``
    (inf or -inf where a plane misses it)."""
    y = tris[:, :, 1]
    out = np.full(len(ys), np.inf if lowest else -np.inf)
    for i, y0 in enumerate(ys):
        zs = []
        for j, k in ((0, 1), (1, 2), (2, 0)):
            ya, yb = y[:, j], y[:, k]
            cross = (ya - y0) * (yb - y0) <= 0.0
            cross &= ya != yb
            if cross.any():
                f = (y0 - ya[cross]) / (yb[cross] - ya[cross])
                zs.append(tris[cross, j, 2] + f * (tris[cross, k, 2] - tris[cross, j, 2]))
        if zs:
            z = np.concatenate(zs)
            out[i] = z.min() if lowest else z.max()
    return out
