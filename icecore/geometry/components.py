"""Closed panel meshes of the aircraft's components, each in the aircraft frame.

* A lifting surface is the wing mesh of its :class:`~icecore.specs.WingSpec`, rotated by
  ``incidence_deg`` about its own y axis through the root leading edge, then by
  ``roll_deg`` about x, then moved to ``position`` (the order is the spec's docstring's).
* A fuselage is a body of elliptic sections on a centre line that may rise in the tail
  cone, with poles at the nose and tail tips.
* A nacelle is a body of revolution whose meridian runs from the axis at the exhaust face,
  out along the outer cowl to the inlet highlight, back along the inner lip to the fan
  face and down it to the axis again; the fan and exhaust faces carry a normal velocity
  (``info["vn_per_speed"]``: outward normal velocity per unit free-stream speed).

Each function returns a closed, outward :class:`~icecore.geometry.mesh.PanelMesh`;
:func:`icecore.geometry.aircraft.aircraft_mesh` unites them.
"""

from __future__ import annotations

import math

import numpy as np

from icecore.geometry.mesh import PanelMesh, TrailingEdge
from icecore.geometry.wing import leading_edge, wing_mesh
from icecore.specs import FuselageSpec, NacelleSpec, SurfaceSpec

__all__ = [
    "surface_mesh",
    "surface_leading_edge",
    "surface_span_coordinate",
    "fuselage_surface_point",
    "fuselage_mesh",
    "fuselage_sections",
    "nacelle_mesh",
    "nacelle_meridian",
    "revolve",
    "mirror_mesh",
]


def _rotation(incidence_deg: float, roll_deg: float) -> np.ndarray:
    """Matrix applying the nose-up incidence (about y) first, then the roll (about x)."""
    a = math.radians(incidence_deg)
    # nose-up: the leading edge (-x) goes up, so x -> x cos a + z sin a, z -> -x sin a + z cos a
    pitch = np.array(
        [[math.cos(a), 0.0, math.sin(a)], [0.0, 1.0, 0.0], [-math.sin(a), 0.0, math.cos(a)]]
    )
    r = math.radians(roll_deg)
    roll = np.array(
        [[1.0, 0.0, 0.0], [0.0, math.cos(r), -math.sin(r)], [0.0, math.sin(r), math.cos(r)]]
    )
    return roll @ pitch


def surface_mesh(
    spec: SurfaceSpec, junction: np.ndarray | None = None, tip: np.ndarray | None = None
) -> PanelMesh:
    """The lifting surface's closed mesh, placed on the aircraft (its trailing edge moved
    with it).  ``mirror`` is not applied here (see :func:`mirror_mesh`).  ``junction``
    and ``tip`` (n_chord,) m, in the surface's own span coordinate: where each chordwise
    node's line leaves the body its root, or enters the body its tip, is buried in
    (:func:`icecore.geometry.wing.span_stations`)."""
    base = wing_mesh(spec.wing, junction, tip)
    rot = _rotation(spec.incidence_deg, spec.roll_deg)
    pos = np.asarray(spec.position, dtype=float)

    def place(p):
        return p @ rot.T + pos

    te = base.trailing_edge if spec.lifting else None
    if te is not None:
        te = TrailingEdge(place(te.start), place(te.end), te.upper.copy(), te.lower.copy())
    info = {k: v for k, v in base.info.items() if not k.startswith("_")}
    info.update(body=spec.name, moment_ref=tuple(place(np.asarray(info["moment_ref"]))))
    cuts = _cut_vertex_pairs(base)
    return PanelMesh.from_quads(
        place(base.vertices),
        base.quads,
        trailing_edge=te,
        cut_edges=cuts if te is not None else (),
        info=info,
    )


def surface_span_coordinate(spec: SurfaceSpec, points: np.ndarray) -> np.ndarray:
    """|y| (n,) m of aircraft-frame ``points`` (n, 3) in a placed lifting surface's own
    frame: its span coordinate, root at 0 (:func:`surface_mesh`'s placement undone).  The
    product is written out, not left to BLAS, whose rounding may follow the arrays' memory
    alignment: a mesh built from it has the same bits in every process."""
    rot = _rotation(spec.incidence_deg, spec.roll_deg)
    rel = np.asarray(points, dtype=float) - np.asarray(spec.position, dtype=float)
    return np.abs(rel[:, 0] * rot[0, 1] + rel[:, 1] * rot[1, 1] + rel[:, 2] * rot[2, 1])


def surface_leading_edge(spec: SurfaceSpec, y: float, image: bool = False, foil=None) -> np.ndarray:
    """The leading-edge point (3,) m of a placed lifting surface at span station ``y`` (m,
    in the surface's own frame, root to tip): :func:`icecore.geometry.wing.leading_edge`
    moved as :func:`surface_mesh` moves the surface (incidence, roll, position); with
    ``image`` its mirror image in y -> -y (the ``name_l`` copy of a mirrored surface).
    ``foil``: the surface's section airfoil, if the caller has it already."""
    p = leading_edge(spec.wing, float(y), foil) @ _rotation(spec.incidence_deg, spec.roll_deg).T
    p = p + np.asarray(spec.position, dtype=float)
    if image:
        p = p * np.array([1.0, -1.0, 1.0])
    return p


def fuselage_surface_point(
    spec: FuselageSpec, station_x: float, angle_deg: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """The point (3,) m of the fuselage's surface ``station_x`` m behind its nose tip, at
    ``angle_deg`` round the section (0 on top, 90 on the starboard side +y, 180 underneath),
    and the surface's outward unit normal (3,) there (of the smooth shape the mesh is
    drawn from, :func:`fuselage_sections`)."""
    th = math.radians(angle_deg)

    def at(s):
        a, b, zc = (float(v[0]) for v in fuselage_sections(spec, np.array([s])))
        return np.array([s, a * math.sin(th), zc + b * math.cos(th)])

    s = float(station_x)
    h = 1e-6 * spec.length
    lo, hi = max(s - h, 0.0), min(s + h, spec.length)
    p = at(s)
    d_s = (at(hi) - at(lo)) / (hi - lo)
    a, b, _ = (float(v[0]) for v in fuselage_sections(spec, np.array([s])))
    d_th = np.array([0.0, a * math.cos(th), -b * math.sin(th)])
    n = np.cross(d_th, d_s)
    n /= np.linalg.norm(n)
    if n @ (p - np.array([s, 0.0, p[2] - b * math.cos(th)])) < 0.0:
        n = -n
    return p + np.asarray(spec.position, dtype=float), n


def _cut_vertex_pairs(mesh: PanelMesh) -> list[tuple[int, int]]:
    """The vertex pairs of a mesh's trailing-edge segments."""
    te = mesh.trailing_edge
    if te is None:
        return []
    out = []
    for s, e in zip(te.start, te.end):
        a = int(np.argmin(np.linalg.norm(mesh.vertices - s, axis=1)))
        b = int(np.argmin(np.linalg.norm(mesh.vertices - e, axis=1)))
        out.append((a, b))
    return out


def mirror_mesh(mesh: PanelMesh, name: str) -> PanelMesh:
    """The image of a mesh in y -> -y (quads reversed so the normals stay outward; each
    trailing-edge segment reversed so its wake's normal still points to the upper side)."""
    flip = np.array([1.0, -1.0, 1.0])
    te = mesh.trailing_edge
    if te is not None:
        te = TrailingEdge(te.end * flip, te.start * flip, te.upper.copy(), te.lower.copy())
    info = {k: v for k, v in mesh.info.items() if not k.startswith("_")}
    info["body"] = name
    if "moment_ref" in info:
        info["moment_ref"] = tuple(np.asarray(info["moment_ref"]) * flip)
    out = PanelMesh.from_quads(
        mesh.vertices * flip,
        mesh.quads[:, ::-1],
        trailing_edge=te,
        info=info,
    )
    cuts = _cut_vertex_pairs(out)
    if cuts:
        out = PanelMesh.from_quads(
            out.vertices, out.quads, trailing_edge=te, cut_edges=cuts, info=out.info
        )
    return out


def revolve(
    meridian: np.ndarray,
    n_around: int,
    *,
    centre: np.ndarray | None = None,
    semi: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and quads of a closed surface swept from a meridian about the x axis.

    Parameters
    ----------
    meridian : (M, 2) float64
        (x, r) nodes, m, from the axis (r = 0) to the axis, run so that the outer side of
        the body lies on the left of the direction of travel when seen with +r up and
        +x to the left (the spheroid's order: aft to fore along the outside).
    n_around : int
        Panels round the axis.
    centre : (M, 2) float64, optional
        (y, z) of the section centre at each node (default: the x axis), m.
    semi : (M, 2) float64, optional
        Scale of y and z about the centre at each node (elliptic sections; default 1, 1).

    Returns
    -------
    vertices : (M * n_around, 3); quads : ((M - 1) * n_around, 4)
        Poles (r = 0) are repeated nodes; :meth:`PanelMesh.from_quads` merges them, so the
        panels there are triangles.
    """
    m = meridian.shape[0]
    phi = np.linspace(0.0, 2.0 * np.pi, n_around + 1)[:-1]
    cen = np.zeros((m, 2)) if centre is None else np.asarray(centre, dtype=float)
    sc = np.ones((m, 2)) if semi is None else np.asarray(semi, dtype=float)
    x = np.repeat(meridian[:, 0], n_around)
    r = meridian[:, 1][:, None]
    y = (cen[:, 0][:, None] + sc[:, 0][:, None] * r * np.cos(phi)[None, :]).ravel()
    z = (cen[:, 1][:, None] + sc[:, 1][:, None] * r * np.sin(phi)[None, :]).ravel()
    verts = np.stack([x, y, z], axis=1)
    i, j = np.meshgrid(np.arange(m - 1), np.arange(n_around), indexing="ij")
    jp = (j + 1) % n_around
    quads = np.stack(
        [i * n_around + j, (i + 1) * n_around + j, (i + 1) * n_around + jp, i * n_around + jp],
        axis=-1,
    ).reshape(-1, 4)
    return verts, quads


def fuselage_sections(spec: FuselageSpec, s: np.ndarray) -> tuple[np.ndarray, ...]:
    """Section half-width, half-height and centre-line height at x = s (m from the nose):
    :meth:`FuselageSpec.sections`."""
    return spec.sections(s)


def fuselage_mesh(spec: FuselageSpec) -> PanelMesh:
    """The fuselage's closed mesh: ``n_axial`` rings, clustered at nose and tail."""
    u = np.linspace(0.0, 1.0, spec.n_axial + 1)
    s = spec.length * 0.5 * (1.0 - np.cos(np.pi * u))
    a, b, zc = fuselage_sections(spec, s)
    # aft to fore along the outside (the spheroid's order), unit radius scaled per section
    order = slice(None, None, -1)
    meridian = np.stack([s[order], np.ones_like(s)], axis=1)
    meridian[[0, -1], 1] = 0.0
    semi = np.stack([a[order], b[order]], axis=1)
    centre = np.stack([np.zeros_like(s), zc[order]], axis=1)
    verts, quads = revolve(meridian, spec.n_around, centre=centre, semi=semi)
    verts += np.asarray(spec.position, dtype=float)
    info = {"body": spec.name, "length": spec.length}
    return PanelMesh.from_quads(verts, quads, info=info)


def _cluster(n: int, ends: str = "both") -> np.ndarray:
    """n + 1 nodes on [0, 1], clustered at both ends (cosine) or at the start only."""
    u = np.linspace(0.0, 1.0, n + 1)
    if ends == "both":
        return 0.5 * (1.0 - np.cos(np.pi * u))
    return 1.0 - np.cos(0.5 * np.pi * u)


def nacelle_meridian(spec: NacelleSpec) -> tuple[np.ndarray, np.ndarray]:
    """(x, r) nodes of the nacelle's meridian from the exhaust axis round to the fan axis,
    relative to the highlight centre, and a face label per segment (0 cowl, 1 fan face,
    2 exhaust face).

    Outer cowl ``r = r_hl + (r_max - r_hl) sqrt(1 - (1 - x/x_m)^2)`` to the maximum at
    x_m = 0.4 length, then a parabola down to ``exit_radius``; inner lip
    ``r = r_hl - (r_hl - r_fan) sqrt(x / fan_depth)``.  Both leave the highlight with a
    vertical tangent, so the lip is round.
    """
    n = spec.n_meridian
    n_face = max(3, n // 10)
    n_inner = max(4, n // 4)
    n_outer = max(6, n - 2 * n_face - n_inner)
    L, xf, xm = spec.length, spec.fan_depth, 0.4 * spec.length
    rh, rm, rf, re = spec.highlight_radius, spec.max_radius, spec.fan_radius, spec.exit_radius
    # exhaust face: axis -> exit radius at x = L
    ex = np.stack([np.full(n_face + 1, L), re * np.linspace(0.0, 1.0, n_face + 1)], axis=1)
    # outer cowl, aft to fore, dense at the lip and at the exit edge
    xo = L * (1.0 - _cluster(n_outer))
    fore = xo <= xm
    ro = np.empty_like(xo)
    ro[fore] = rh + (rm - rh) * np.sqrt(np.clip(1.0 - (1.0 - xo[fore] / xm) ** 2, 0.0, 1.0))
    ro[~fore] = rm - (rm - re) * ((xo[~fore] - xm) / (L - xm)) ** 2
    outer = np.stack([xo, ro], axis=1)
    # inner lip, highlight -> fan face, dense at the lip
    xi = xf * _cluster(n_inner)
    inner = np.stack([xi, rh - (rh - rf) * np.sqrt(xi / xf)], axis=1)
    fan = np.stack([np.full(n_face + 1, xf), rf * np.linspace(1.0, 0.0, n_face + 1)], axis=1)
    pts = np.concatenate([ex, outer[1:], inner[1:], fan[1:]])
    label = np.concatenate(
        [np.full(n_face, 2), np.zeros(n_outer + n_inner, dtype=int), np.full(n_face, 1)]
    )
    return pts, label


def nacelle_mesh(spec: NacelleSpec) -> PanelMesh:
    """The nacelle's closed mesh, with the outward normal velocity per unit free-stream
    speed on its faces in ``info["vn_per_speed"]`` (negative into the fan face, positive
    out of the exhaust face; the volume fluxes balance) and the face panels in
    ``info["inlet_panels"]``, ``info["exhaust_panels"]``."""
    meridian, label = nacelle_meridian(spec)
    verts, quads = revolve(meridian, spec.n_around)
    verts += np.asarray(spec.position, dtype=float)
    mesh = PanelMesh.from_quads(verts, quads, info={"body": spec.name})
    seg = np.repeat(label, spec.n_around)
    inlet = np.flatnonzero(seg == 1)
    exhaust = np.flatnonzero(seg == 2)
    vn = np.zeros(mesh.n_panels)
    # the panel areas of a faceted disc sum to slightly less than pi r^2: scale the face
    # speeds so the panels carry exactly the specified volume flux
    q = spec.mfr * spec.highlight_area
    vn[inlet] = -q / mesh.areas[inlet].sum() if inlet.size else 0.0
    vn[exhaust] = q / mesh.areas[exhaust].sum() if exhaust.size else 0.0
    mesh.info.update(
        {
            "vn_per_speed": vn,
            "inlet_panels": inlet,
            "exhaust_panels": exhaust,
            "mfr": spec.mfr,
            "highlight_area": spec.highlight_area,
        }
    )
    return mesh
