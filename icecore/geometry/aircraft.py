"""One watertight, tagged panel surface of a whole aircraft.

Each component (:mod:`icecore.geometry.components`) is meshed as a closed body; the bodies
are united with manifold3d's mesh boolean, which trims every panel inside another body and
makes the surfaces conform along their intersection lines (no gap, no overlap).  Panels
the union left whole are given back as the original quads; the panels it cut are
triangles.  Each panel keeps the component it came from (``PanelMesh.component``), and the
trailing edges are recovered from the edges that still join a surface's upper and lower
trailing-edge panels: a wing root trimmed by the fuselage sheds its wake from the
junction outward (the wake's inboard edge trails from the wing-fuselage junction along
+x beside the body; the fuselage itself has no Kutta condition).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from icecore.geometry.bodywake import attach_wakes
from icecore.geometry.clean import flip_edges, merge_slivers
from icecore.geometry.components import (
    fuselage_mesh,
    mirror_mesh,
    nacelle_mesh,
    surface_mesh,
    surface_span_coordinate,
)
from icecore.geometry.detour import detour_wakes
from icecore.geometry.mesh import MeshError, PanelMesh, TrailingEdge
from icecore.geometry.meshfile import distinct_corner_mean
from icecore.specs import AircraftSpec, FuselageSpec, NacelleSpec, SurfaceSpec

__all__ = ["component_meshes", "aircraft_mesh", "unite"]


def component_meshes(spec: AircraftSpec) -> list[tuple[str, PanelMesh]]:
    """Every component's closed mesh in the aircraft frame, mirrored images included,
    named as :attr:`AircraftSpec.component_names`."""
    meshes = []
    for c in spec.components:
        if isinstance(c, SurfaceSpec):
            mesh = surface_mesh(c)
        elif isinstance(c, FuselageSpec):
            mesh = fuselage_mesh(c)
        elif isinstance(c, NacelleSpec):
            mesh = nacelle_mesh(c)
        else:  # pragma: no cover - the spec's discriminated union admits no other kind
            raise TypeError(f"unknown component {type(c).__name__}")
        meshes.append(mesh)
    out = []
    for i, (c, mesh) in enumerate(zip(spec.components, meshes)):
        if isinstance(c, SurfaceSpec):
            others = [m for k, m in enumerate(meshes) if k != i]
            root, tip = buried_ends(c, mesh, others)
            if root is not None or tip is not None:
                mesh = surface_mesh(c, root, tip)
        if getattr(c, "mirror", False):
            out.append((f"{c.name}_r", mesh))
            out.append((f"{c.name}_l", mirror_mesh(mesh, f"{c.name}_l")))
        else:
            out.append((c.name, mesh))
    return out


def buried_ends(
    spec: SurfaceSpec, mesh: PanelMesh, others: Sequence[PanelMesh]
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Where a lifting surface leaves the body its root is buried in, and enters the body
    its tip is buried in (a pylon's in its nacelle, a fin's in a T-tail): for each
    chordwise node, the |y| (m, in the surface's own span coordinate) at which its
    spanwise line of panel edges first leaves a body it starts inside, and last enters
    one it ends inside.  Either is None where some node's line does not start (end)
    inside a body: that end is not buried along its whole chord.

    ``mesh`` is the surface's :func:`surface_mesh` (its strip panels first, strip by
    strip, in :func:`icecore.geometry.wing.wing_mesh`'s order)."""
    w = spec.wing
    n_strip = (2 if w.mirror else 1) * w.n_span * w.n_chord
    # a strip panel's first edge runs spanwise from its chordwise node's section to the next
    a = mesh.corners[:n_strip, 0]
    b = mesh.corners[:n_strip, 1]
    chord_node = np.arange(n_strip) % w.n_chord
    inboard = surface_span_coordinate(spec, b) < surface_span_coordinate(spec, a)
    root = np.full(w.n_chord, -np.inf)
    tip = np.full(w.n_chord, np.inf)
    for other in others:
        tris, _ = _triangles(other.quads)
        t = other.vertices[tris]  # (T, 3, 3)
        lo, hi = t.min(axis=(0, 1)), t.max(axis=(0, 1))
        near = np.flatnonzero(np.all((np.minimum(a, b) <= hi) & (np.maximum(a, b) >= lo), axis=1))
        if near.size == 0:
            continue
        seg, pts, exits = _pierce(a[near], b[near], t)
        y = surface_span_coordinate(spec, pts)
        exits = exits ^ inboard[near[seg]]  # leaving the body, going outward along the span
        node = chord_node[near[seg]]
        for k in np.unique(node):
            on = np.flatnonzero(node == k)
            first, last = on[np.argmin(y[on])], on[np.argmax(y[on])]
            if exits[first]:
                root[k] = max(root[k], y[first])
            if not exits[last]:
                tip[k] = min(tip[k], y[last])
    return (
        root if np.all(np.isfinite(root)) else None,
        tip if np.all(np.isfinite(tip)) else None,
    )


def _pierce(
    a: np.ndarray, b: np.ndarray, tris: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where the segments a -> b (S, 3) cross the triangles (T, 3, 3) (Moller-Trumbore,
    every pair): each crossing's segment (n,), point (n, 3) and whether it leaves the
    surface (n,) (crosses along the outward normal of a triangle wound counter-clockwise
    seen from outside).  Dot products are written
    out, not left to ``einsum`` or BLAS, whose rounding may depend on the arrays' memory
    alignment: the mesh, and every footprint after it, must have the same bits in every
    process."""

    def dot(x, y):
        return x[..., 0] * y[..., 0] + x[..., 1] * y[..., 1] + x[..., 2] * y[..., 2]

    d = b - a
    e1 = tris[:, 1] - tris[:, 0]
    e2 = tris[:, 2] - tris[:, 0]
    segs, pts, exits = [np.zeros(0, dtype=np.int64)], [np.zeros((0, 3))], [np.zeros(0, bool)]
    for lo in range(0, len(a), 256):
        dd = d[lo : lo + 256, None, :]
        pv = np.cross(dd, e2[None])
        det = dot(pv, e1[None])
        ok = np.abs(det) > 1e-14
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        tv = a[lo : lo + 256, None, :] - tris[None, :, 0]
        u = dot(tv, pv) * inv
        qv = np.cross(tv, e1[None])
        v = dot(dd, qv) * inv
        r = dot(qv, e2[None]) * inv
        # a little slack: a line along a body's own panel edge hits both triangles' sides
        eps = 1e-9
        hit = ok & (u >= -eps) & (v >= -eps) & (u + v <= 1 + eps) & (r >= 0) & (r <= 1)
        si, _ = np.nonzero(hit)
        segs.append(lo + si)
        pts.append(a[lo + si] + r[hit][:, None] * d[lo + si])
        exits.append(det[hit] < 0.0)  # det = -d . (e1 x e2)
    return np.concatenate(segs), np.concatenate(pts), np.concatenate(exits)


def _reference(spec: AircraftSpec) -> dict:
    ref = spec.reference
    main = spec.surfaces[0] if spec.surfaces else None
    w = main.wing if main is not None else None
    area = ref.area or (w.area * (2 if main.mirror else 1) if w is not None else 1.0)
    chord = ref.chord or (w.mean_chord if w is not None else 1.0)
    span = ref.span or (w.full_span * (2 if main.mirror else 1) if w is not None else 1.0)
    moment = ref.moment_ref
    if ref.moment_ref == (0.0, 0.0, 0.0) and main is not None:
        moment = (main.position[0] + 0.25 * w.root_chord, 0.0, main.position[2])
    return {
        "area": float(area),
        "mean_chord": float(chord),
        "span": float(span),
        "moment_ref": moment,
    }


def aircraft_mesh(spec: AircraftSpec) -> PanelMesh:
    """The aircraft's one watertight surface (see the module docstring), with the
    reference values of its coefficients in ``info`` (``area``, ``mean_chord``, ``span``,
    ``moment_ref``)."""
    return unite(component_meshes(spec), info=_reference(spec))


def _triangles(quads: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Triangles (T, 3) of quads (N, 4) (a quad with a repeated corner is one triangle) and
    the quad each came from."""
    tris, owner = [], []
    for p, q in enumerate(quads.tolist()):
        corners = [v for k, v in enumerate(q) if v != q[k - 1]]
        if len(corners) == 3:
            tris.append(corners)
            owner.append(p)
        else:
            tris += [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
            owner += [p, p]
    return np.asarray(tris, dtype=np.int64), np.asarray(owner, dtype=np.int64)


def unite(
    named: Sequence[tuple[str, PanelMesh]], *, info: dict | None = None, tol: float = 1e-9
) -> PanelMesh:
    """Unite closed meshes into one watertight, tagged surface (manifold3d boolean union).

    Parameters
    ----------
    named : sequence of (name, PanelMesh)
        Closed, outward meshes; trailing edges and ``info["vn_per_speed"]`` (face normal
        velocities) are carried over to the panels that remain.
    info : dict, optional
        Extra entries for the result's ``info`` (reference values).
    tol : float
        Relative distance (of the overall extent) under which a vertex of the union is the
        same point as an original vertex.

    Returns
    -------
    PanelMesh
        With ``component`` / ``component_names`` from ``named`` and one
        :class:`TrailingEdge` holding every surface's segments.
    """
    import manifold3d as mf

    names = [n for n, _ in named]
    if len(set(names)) != len(names):
        raise MeshError(f"component names must be unique; got {names}")
    quad_offset = np.cumsum([0] + [m.n_panels for _, m in named])
    all_corners = np.concatenate([m.corners for _, m in named])
    comp_of_quad = np.concatenate(
        [np.full(m.n_panels, k, dtype=np.int64) for k, (_, m) in enumerate(named)]
    )
    vn_of_quad = np.concatenate(
        [np.asarray(m.info.get("vn_per_speed", np.zeros(m.n_panels))) for _, m in named]
    )
    # which panels are a nacelle's inlet (1) and exhaust (2) faces, kept through the union
    # even where they carry no flow (mfr = 0): a piece that reaches an idle engine's fan
    # face is still ingested (icecore.particle.trajectory.intake_panels)
    face_of_quad = np.zeros(len(vn_of_quad), dtype=np.int8)
    for k, (_, m) in enumerate(named):
        for code, key in ((1, "inlet_panels"), (2, "exhaust_panels")):
            idx = np.asarray(m.info.get(key, ()), dtype=np.int64)
            face_of_quad[quad_offset[k] + idx] = code
    solids = []
    for k, (name, m) in enumerate(named):
        if not m.closed:
            raise MeshError(f"component {name!r} is not a closed, consistently oriented mesh")
        tris, owner = _triangles(m.quads)
        mesh = mf.Mesh64(
            vert_properties=np.ascontiguousarray(m.vertices, dtype=np.float64),
            tri_verts=np.ascontiguousarray(tris, dtype=np.uint64),
            face_id=np.ascontiguousarray(owner + quad_offset[k], dtype=np.uint32),
        )
        solid = mf.Manifold(mesh)
        if solid.status() != mf.Error.NoError:
            raise MeshError(f"component {name!r} is not a manifold: {solid.status()}")
        solids.append(solid)
    united = mf.Manifold.batch_boolean(solids, mf.OpType.Add) if len(solids) > 1 else solids[0]
    if united.status() != mf.Error.NoError:
        raise MeshError(f"the union of the components failed: {united.status()}")
    extent = float(np.ptp(all_corners.reshape(-1, 3), axis=0).max())
    mirror_of = _mirror_map(all_corners, tol * extent)
    lifting = np.array([m.trailing_edge is not None for _, m in named])
    # the panels the cleaning may change: a body's (no trailing edge), not a nacelle's face
    cleanable_quad = ~lifting[comp_of_quad] & (face_of_quad == 0)
    if mirror_of is None:
        verts, tris, face = _arrays(united)
        quads, origin = _merge_back(verts, tris, face, all_corners, tol * extent)
        quads, origin = _clean(verts, quads, origin, comp_of_quad, cleanable_quad)
    else:
        # cleaned on the half y >= 0, then mirrored: exactly symmetric
        verts, tris, face, on = _half(united, tol * extent)
        quads, origin = _merge_back(verts, tris, face, all_corners, tol * extent)
        quads, origin = _clean(verts, quads, origin, comp_of_quad, cleanable_quad)
        verts, quads, origin = _mirror_half(verts, quads, origin, on, mirror_of, all_corners)
    te, cuts = _trailing_edges(named, quad_offset, verts, quads, origin, tol * extent)
    body = np.where(lifting[comp_of_quad[origin]], -1, comp_of_quad[origin])
    verts, quads, origin, te, line_edges = attach_wakes(
        verts, quads, origin, body, te, cuts, tol * extent
    )
    cuts = cuts + line_edges
    component = comp_of_quad[origin]
    vn = vn_of_quad[origin]
    result_info = dict(info or {})
    result_info.update(body="aircraft", components=names)
    if line_edges:
        # a body line is a cut for the vertex stencils too (icecore.geometry.mesh.stencil)
        result_info["_line_vertices"] = frozenset(v for e in line_edges for v in e)
    if np.any(face_of_quad):
        result_info["face"] = face_of_quad[origin]
    if np.any(vn):
        result_info["vn_per_speed"] = vn
        _check_face_flux(named, quad_offset, vn_of_quad, origin, verts, quads)
    mesh = PanelMesh.from_quads(
        verts,
        quads,
        trailing_edge=te,
        cut_edges=cuts,
        info=result_info,
        component=component,
        component_names=names,
        merge_tol=0.0,
    )
    # the union's cut panels are triangles: collocate them at their centroid, not at the
    # mean of four corners with one repeated (a third of the way to that corner; a fin
    # root strip's wake strength came out 9x its neighbours' with it)
    mesh = dataclasses.replace(mesh, centroids=distinct_corner_mean(mesh.quads, mesh.corners))
    return detour_wakes(mesh)


def _clean(verts, quads, origin, comp_of_quad, cleanable_quad):
    """The bodies' small panels made good (:mod:`icecore.geometry.clean`): edge flips, then
    what they leave below a hundredth of its neighbours' area merged into quads."""
    comp, clean = comp_of_quad[origin], cleanable_quad[origin]
    quads, origin, _ = flip_edges(verts, quads, origin, comp, clean)
    comp, clean = comp_of_quad[origin], cleanable_quad[origin]
    quads, origin, _ = merge_slivers(verts, quads, origin, comp, clean)
    return quads, origin


def _arrays(solid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    out = solid.to_mesh64()
    verts = np.array(out.vert_properties, dtype=np.float64)[:, :3]
    return verts, np.array(out.tri_verts, dtype=np.int64), np.array(out.face_id, dtype=np.int64)


def _mirror_map(corners: np.ndarray, tol: float) -> np.ndarray | None:
    """For a set of panels symmetric in y -> -y, the index of each panel's mirror image
    (None if the set is not symmetric)."""
    from scipy.spatial import cKDTree

    centroids = corners.mean(axis=1)
    dist, image = cKDTree(centroids).query(centroids * (1.0, -1.0, 1.0))
    if dist.max() > tol:
        return None
    return image


def _half(united, tol: float):
    """The half y >= 0 of the union of a symmetric set of bodies, open on the plane y = 0
    (its vertices there put exactly on it, ``on``), to be cleaned and mirrored
    (:func:`_mirror_half`).  A boolean triangulates the regions it cuts in its own order,
    so a union of both halves at once is not mirror symmetric (a fin's root strip then
    carried 7 times the wake strength of its neighbours and a side force at zero
    sideslip)."""
    verts, tris, face = _arrays(united.trim_by_plane((0.0, 1.0, 0.0), 0.0))
    on = np.abs(verts[:, 1]) <= tol
    verts[on, 1] = 0.0
    cap = on[tris].all(axis=1)  # the plane's cut face that trim_by_plane adds
    tris, face = tris[~cap], face[~cap]
    used = np.zeros(verts.shape[0], dtype=bool)
    used[tris.ravel()] = True
    keep = np.flatnonzero(used)
    renum = -np.ones(verts.shape[0], dtype=np.int64)
    renum[keep] = np.arange(keep.size)
    return verts[keep], renum[tris], face, on[keep]


def _mirror_half(verts, quads, origin, on, mirror_of, orig_corners):
    """The half's panels and their images in y -> -y, joined on the plane y = 0: a
    triangle's image reversed (``[c', b', a', a']``), a whole quad's image in the corner
    order of its original (the mirrored component's own quad), a quad the cleaning made
    of two triangles reversed; panels ordered by origin, as :func:`_merge_back` orders
    them."""
    n = verts.shape[0]
    image = np.where(on, np.arange(n), n + np.cumsum(~on) - 1)
    verts = np.concatenate([verts, verts[~on] * (1.0, -1.0, 1.0)])
    img = image[quads]
    tri = quads[:, 2] == quads[:, 3]
    mq = np.empty_like(quads)
    mq[tri] = img[tri][:, [2, 1, 0, 0]]
    mo = mirror_of[origin]
    if np.any(~tri):
        q4 = img[~tri]
        oc = orig_corners[mo[~tri]]  # (N, 4, 3)
        d = np.linalg.norm(verts[q4][:, None, :, :] - oc[:, :, None, :], axis=3)
        whole = d.min(axis=2).max(axis=1) <= 1e-9 * max(float(np.abs(oc).max()), 1.0)
        mq[~tri] = np.where(
            whole[:, None], np.take_along_axis(q4, np.argmin(d, axis=2), axis=1), q4[:, ::-1]
        )
    quads = np.concatenate([quads, mq])
    origin = np.concatenate([origin, mo])
    order = np.argsort(origin, kind="stable")
    return verts, quads[order], origin[order]


def _merge_back(verts, tris, face, orig_corners, tol):
    """Quads (P, 4) of the united surface and the original quad each came from: an
    original quad whose two triangles came through the union whole is one panel again,
    with its original corner order; every other triangle is a panel of its own."""
    order = np.argsort(face, kind="stable")
    bounds = np.flatnonzero(np.diff(face[order])) + 1
    quads, origin = [], []
    for group in np.split(order, bounds):
        f = int(face[group[0]])
        t = tris[group]
        oc = orig_corners[f]
        uniq = [oc[k] for k in range(4) if np.linalg.norm(oc[k] - oc[k - 1]) > tol]
        if len(group) == 2 and len(uniq) == 4:
            ids = np.unique(t)
            if ids.size == 4:
                d = np.linalg.norm(verts[ids][:, None, :] - oc[None, :, :], axis=2)
                hit = np.argmin(d, axis=0)
                if np.all(d[hit, np.arange(4)] < tol) and np.unique(hit).size == 4:
                    quads.append(ids[hit])
                    origin.append(f)
                    continue
        pair = _pair_quad(t, verts) if len(group) == 2 else None
        if pair is not None:
            quads.append(pair)
            origin.append(f)
            continue
        for tri in t:
            quads.append(np.array([tri[0], tri[1], tri[2], tri[2]]))
            origin.append(f)
    return np.asarray(quads, dtype=np.int64), np.asarray(origin, dtype=np.int64)


def _pair_quad(t: np.ndarray, verts: np.ndarray) -> np.ndarray | None:
    """The two triangles (2, 3) of one trimmed quad as one convex quad, in the first's
    orientation, or None.  A quad that an intersection line crosses from one side to the
    opposite one is still a quad, and the triangles a boolean splits it into are as long as
    the strip is wide but only as wide as the quad is short: the field's linear doublets
    read such a fan badly (``docs/aircraft.md``, "The wing root")."""
    a, b = t
    shared = np.intersect1d(a, b)
    if shared.size != 2 or np.unique(t).size != 4:
        return None
    k = int(np.flatnonzero(~np.isin(a, shared))[0])
    a = np.roll(a, -k)  # a[0]: the first's own corner; a[1] -> a[2] the shared edge
    d = int(b[~np.isin(b, shared)][0])
    quad = np.array([a[0], a[1], d, a[2]])
    p = verts[quad]
    turn = np.cross(np.roll(p, -1, axis=0) - p, np.roll(p, -2, axis=0) - np.roll(p, -1, axis=0))
    normal = np.cross(p[1] - p[0], p[3] - p[0])
    return quad if np.all(turn @ normal > 0.0) else None


def _trailing_edges(named, quad_offset, verts, quads, origin, tol):
    """One :class:`TrailingEdge` over every surface: each edge of the united surface that
    joins a panel cut from a strip's upper trailing-edge panel and one from its lower
    panel, and lies on that strip's trailing-edge segment; oriented as the original
    segment (so each wake's normal still points to the upper side)."""
    by_origin: dict[int, list[int]] = {}
    for p, f in enumerate(origin.tolist()):
        by_origin.setdefault(f, []).append(p)
    starts, ends, uppers, lowers, cuts = [], [], [], [], []
    for k, (_, m) in enumerate(named):
        te = m.trailing_edge
        if te is None:
            continue
        for s in range(te.n_strips):
            a, b = te.start[s], te.end[s]
            ab = b - a
            length = float(np.linalg.norm(ab))
            up = by_origin.get(int(te.upper[s] + quad_offset[k]), [])
            lo = by_origin.get(int(te.lower[s] + quad_offset[k]), [])
            lo_edges = {}
            for p in lo:
                for e in _edges(quads[p]):
                    lo_edges[frozenset(e)] = p
            for p in up:
                for e in _edges(quads[p]):
                    key = frozenset(e)
                    if key not in lo_edges:
                        continue
                    i, j = e
                    ti = float((verts[i] - a) @ ab) / length**2
                    tj = float((verts[j] - a) @ ab) / length**2
                    off = max(
                        np.linalg.norm(verts[i] - a - ti * ab),
                        np.linalg.norm(verts[j] - a - tj * ab),
                    )
                    if off > tol:
                        continue
                    if ti > tj:
                        i, j = j, i
                    starts.append(verts[i])
                    ends.append(verts[j])
                    uppers.append(p)
                    lowers.append(lo_edges[key])
                    cuts.append((i, j))
    if not starts:
        return None, []
    te = TrailingEdge(
        start=np.asarray(starts),
        end=np.asarray(ends),
        upper=np.asarray(uppers, dtype=np.int64),
        lower=np.asarray(lowers, dtype=np.int64),
    )
    return te, cuts


def _edges(q) -> list[tuple[int, int]]:
    q = [int(v) for v in q]
    return [(q[k], q[(k + 1) % 4]) for k in range(4) if q[k] != q[(k + 1) % 4]]


def _check_face_flux(named, quad_offset, vn_of_quad, origin, verts, quads) -> None:
    """A nacelle face cut by another body would no longer carry its specified flux."""
    from icecore.geometry.mesh import panel_geometry

    areas = panel_geometry(verts[quads])[2]
    for k, (name, m) in enumerate(named):
        vn = np.asarray(m.info.get("vn_per_speed", np.zeros(m.n_panels)))
        if not np.any(vn):
            continue
        before = float(np.sum(np.abs(vn) * m.areas))
        sel = (origin >= quad_offset[k]) & (origin < quad_offset[k + 1])
        after = float(np.sum(np.abs(vn_of_quad[origin[sel]]) * areas[sel]))
        if abs(after - before) > 1e-6 * before:
            raise MeshError(
                f"an inlet or exhaust face of {name!r} is cut by another component: "
                f"move it clear (face flux {after:.4g} instead of {before:.4g} m^2 per unit speed)"
            )
