"""Wing surface mesh with closed tips (docs/physics.md section 1, thesis 2.1.7).

Geometry conventions (README "Method"; each is tested in ``tests/unit/test_wing.py``):

* Frame: x downstream along the root chord from the root leading edge, y spanwise from the
  root (y = 0) to the tip (y = span), z up.
* Section at station y: chord ``c(y) = c_root (1 - (1 - taper) |y| / span)``; leading edge
  at ``x = |y| tan(sweep)`` (sweep is of the leading-edge line) and ``z = |y| tan(dihedral)``
  (positive dihedral raises the tip).  Sections stay parallel to the x-z plane: dihedral
  shears them up, it does not roll them, and twist does not follow dihedral.
* Twist varies linearly from 0 at the root to ``twist_deg`` at the tip, positive nose-up,
  applied to the section about its own quarter-chord point, before the section is placed.
* ``mirror=True`` adds the image of the surface in y -> -y, one continuous mesh from
  y = -span to y = +span with no root cap; the tips at +-span are closed.
* Without mirror both ends (root and tip) are closed when ``close_tips`` is set.
* Panels: ``n_chord`` around each section (the airfoil's nodes, Selig order: trailing edge
  over the upper surface to the leading edge and back under the lower surface), ``n_span``
  per modelled half; end caps as in eq. 2.33-2.34: a row of nodes on the mean line
  (midpoints of upper and lower nodes at the same x) and panels between it and each surface,
  triangles at the leading and trailing edges.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from icecore.geometry import airfoil as af
from icecore.geometry.mesh import PanelMesh, TrailingEdge
from icecore.specs import WingSpec

__all__ = ["leading_edge", "section_airfoil", "span_stations", "wing_mesh"]


def section_airfoil(spec: WingSpec) -> af.Airfoil:
    """The wing's airfoil resampled to ``n_chord / 2`` panels per surface."""
    n_half = spec.n_chord // 2
    if spec.coordinates is not None:
        pts = np.asarray(spec.coordinates, dtype=float)
        base = af.from_coordinates(pts[:, 0], pts[:, 1], name=spec.airfoil)
        return af.resample(base, n_half, spec.chord_spacing)
    if spec.airfoil.lower().endswith(".dat"):
        return af.resample(af.read_dat(spec.airfoil), n_half, spec.chord_spacing)
    return _named_airfoil(spec.airfoil, n_half, spec.chord_spacing)


@functools.lru_cache(maxsize=64)
def _named_airfoil(name: str, n_half: int, spacing: str) -> af.Airfoil:
    # a NACA section is a pure function of its name and panelling, and an Airfoil is
    # immutable: every chunk of a study asks for its release points' section again, and
    # building it took a fifth of a 500-piece study
    return af.from_name(name, n_half, spacing)


#: How far outboard of a body's side the wing's first whole strip starts, as a fraction of
#: that strip's width.
JUNCTION_MARGIN = 0.05


def span_stations(
    spec: WingSpec, junction: np.ndarray | None = None, tip: np.ndarray | None = None
) -> np.ndarray:
    """Section stations y (m), root to tip, or tip to tip with ``mirror``.

    ``junction`` (n_chord,) m: for each chordwise node, the |y| at which its spanwise line
    leaves a body the root is buried in.  A station then runs along the body's side,
    :data:`JUNCTION_MARGIN` of a strip's width outboard of it (its nominal y here is the
    largest; :func:`wing_mesh` places each node on its own), in place of the stations
    within a quarter of a strip's width of the body: the body trims only the narrow strip
    inboard of it, from the root, and the strips outboard keep their stations.  Where a
    body cuts a whole strip instead, the boolean's triangles are as long as the strip is
    wide and as narrow as a nose panel, which the field's linear doublets read badly
    (``docs/aircraft.md``, "The wing root").  ``tip`` (n_chord,) m: the same where the
    tip is buried in a body (the |y| at which each node's line enters it), with the
    station inboard of the body's side and the narrow strip beyond it, to the tip.  A
    surface buried at both ends (a pylon between a fuselage and a nacelle) has no free
    tip: its ``n_span`` strips, spaced as ``span_spacing`` says, fill the span between
    the two bodies' sides, so that every refinement places its stations alike there
    (kept where they fall, the stations beside a junction would be 0.3 to 1.25 of a
    strip wide, by where the bodies cut them: docs/aircraft.md, "The wing root")."""
    root = None if junction is None else float(_side(spec, junction).max())
    end = None if tip is None else float(_side(spec, tip, -1.0).min())
    if root is not None and end is not None and root < end:
        y = root + (end - root) * _distribution(spec, spec.n_span)
        y = np.concatenate([[0.0], y, [spec.span]])
    else:
        y = spec.span * _distribution(spec, spec.n_span)
        quarter = 0.25 * spec.span / spec.n_span
        if root is not None and root + quarter < spec.span:
            y = np.concatenate([[0.0], [root], y[y > root + quarter]])
        if end is not None:
            inner = y[y < end - quarter]
            if inner.size > 1 or (inner.size == 1 and root is None):
                y = np.concatenate([inner, [end], [spec.span]])
    if spec.mirror:
        y = np.concatenate([-y[:0:-1], y])
    return y


def _distribution(spec: WingSpec, n: int) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n + 1)
    if spec.span_spacing == "cosine":
        s = 0.5 * (1.0 - np.cos(np.pi * s))
    return s


def _side(spec: WingSpec, junction: np.ndarray, outward: float = 1.0) -> np.ndarray:
    """Where each node of the station along a body's side goes, |y| m (:func:`span_stations`):
    ``outward`` +1 at the root (the station outboard of the body), -1 at the tip."""
    margin = JUNCTION_MARGIN * spec.span / spec.n_span
    return np.asarray(junction, dtype=float) + outward * margin


def _section(spec: WingSpec, foil, y: float) -> np.ndarray:
    """Nodes (n_chord, 3) of the section at station y (the closing trailing-edge node
    is not repeated)."""
    eta = abs(y) / spec.span
    chord = spec.root_chord * (1.0 - (1.0 - spec.taper) * eta)
    twist = math.radians(spec.twist_deg * eta)
    x = chord * (np.asarray(foil.x)[:-1] - 0.25)
    z = chord * np.asarray(foil.z)[:-1]
    # nose-up rotation about the quarter chord (a rotation about +y)
    xr = x * math.cos(twist) + z * math.sin(twist) + 0.25 * chord
    zr = -x * math.sin(twist) + z * math.cos(twist)
    x_le = abs(y) * math.tan(math.radians(spec.sweep_deg))
    z_le = abs(y) * math.tan(math.radians(spec.dihedral_deg))
    return np.stack([xr + x_le, np.full_like(xr, y), zr + z_le], axis=1)


def leading_edge(spec: WingSpec, y: float, foil=None) -> np.ndarray:
    """The leading-edge point (3,) of the section at span station ``y`` (m): the
    most upstream point of the twisted section (x = |y| tan(sweep) without twist).
    ``foil``: the wing's :func:`section_airfoil`, when the caller has it already (many
    stations of one wing: building it is most of the cost)."""
    foil = section_airfoil(spec) if foil is None else foil
    sec = _section(spec, foil, float(y))
    return sec[int(np.argmin(sec[:, 0]))]


def wing_mesh(
    spec: WingSpec, junction: np.ndarray | None = None, tip: np.ndarray | None = None
) -> PanelMesh:
    """Panel the wing described by ``spec``; see the module docstring for conventions.
    ``junction`` and ``tip`` (n_chord,) m: a body's side at the root and at the tip
    (:func:`span_stations`)."""
    foil = section_airfoil(spec)
    nc = spec.n_chord
    half = nc // 2
    ys = span_stations(spec, junction, tip)
    ns = ys.size - 1
    verts = [_section(spec, foil, y) for y in ys]
    for where, outward, pick in ((junction, 1.0, np.max), (tip, -1.0, np.min)):
        if where is None:
            continue
        side = _side(spec, where, outward)
        for j in np.flatnonzero(np.isclose(np.abs(ys), pick(side), rtol=0.0, atol=1e-12)):
            sign = math.copysign(1.0, ys[j])
            verts[j] = np.array([_section(spec, foil, sign * side[k])[k] for k in range(nc)])
    vertices = np.concatenate(verts)

    def node(k, j):
        return j * nc + (k % nc)

    quads = []
    for j in range(ns):
        for k in range(nc):
            # contour direction x span direction points into the wing: go the other way
            quads.append((node(k, j), node(k, j + 1), node(k + 1, j + 1), node(k + 1, j)))
    strip_panels = [[j * nc + k for k in range(nc)] for j in range(ns)]
    n_wing = len(quads)

    # j = 0 is the root (or the left tip with mirror), j = ns the tip
    ends = [(0, -1.0), (ns, +1.0)] if spec.close_tips else []
    extra = [vertices]
    next_index = vertices.shape[0]
    for j, _ in ends:
        # mean-line nodes between upper node i and lower node nc - i (same x)
        mean_idx = {0: node(0, j), half: node(half, j)}
        pts = []
        for i in range(1, half):
            mean_idx[i] = next_index + len(pts)
            pts.append(0.5 * (vertices[node(i, j)] + vertices[node(nc - i, j)]))
        next_index += len(pts)
        extra.append(np.asarray(pts).reshape(-1, 3))
        for i in range(half):
            u0, u1 = node(i, j), node(i + 1, j)
            l0, l1 = node(nc - i, j), node(nc - i - 1, j)
            m0, m1 = mean_idx[i], mean_idx[i + 1]
            for quad in ((u0, u1, m1, m0), (m0, m1, l1, l0)):
                quads.append(quad)
    vertices = np.concatenate(extra)
    quads = np.asarray(quads, dtype=np.int64)
    # orient every end-cap panel outward (+y at the tip, -y at the root or left tip)
    cap_side = (
        np.concatenate([np.full(2 * half, side) for _, side in ends]) if ends else np.empty(0)
    )
    for c, side in enumerate(cap_side):
        q = quads[n_wing + c]
        cn = np.cross(vertices[q[2]] - vertices[q[0]], vertices[q[3]] - vertices[q[1]])
        if cn[1] * side < 0:
            quads[n_wing + c] = q[::-1]

    te_nodes = np.array([vertices[node(0, j)] for j in range(ns + 1)])
    trailing_edge = TrailingEdge(
        start=te_nodes[:-1].copy(),
        end=te_nodes[1:].copy(),
        upper=np.array([j * nc for j in range(ns)], dtype=np.int64),
        lower=np.array([j * nc + nc - 1 for j in range(ns)], dtype=np.int64),
    )
    cuts = [(node(0, j), node(0, j + 1)) for j in range(ns)]
    chords = spec.root_chord * (
        1.0 - (1.0 - spec.taper) * np.abs(0.5 * (ys[1:] + ys[:-1])) / spec.span
    )
    info = {
        "body": "wing",
        "span": spec.full_span,
        "area": spec.area,
        "mean_chord": spec.mean_chord,
        "moment_ref": (0.25 * spec.root_chord, 0.0, 0.0),
        "strip_panels": strip_panels,
        "strip_y": 0.5 * (ys[1:] + ys[:-1]),
        "strip_chord": chords,
        "n_wing_panels": n_wing,
    }
    return PanelMesh.from_quads(
        vertices,
        quads,
        trailing_edge=trailing_edge,
        require_closed=spec.close_tips,
        cut_edges=cuts,
        info=info,
    )
