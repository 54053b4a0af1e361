"""Read a surface mesh written by another tool (STL, OBJ, VTK, Gmsh) into a checked
:class:`~icecore.geometry.mesh.PanelMesh`.

* Formats: ``.stl`` (ASCII, several named solids, or binary) and ``.obj`` (groups ``g`` /
  objects ``o``, polygons, ``l`` lines) are read here, so the names of solids and groups
  survive (meshio drops them); ``.vtk``, ``.vtu`` and ``.msh`` (Gmsh 2.2 and 4.1) through
  meshio.
* Panels: triangles become quads with a repeated last corner, quads stay quads, polygons
  are split into a fan of triangles, second-order cells keep their corner nodes.
* Components: one per region of the file: Gmsh physical surface groups (named from the
  file's physical names), VTK ``CellEntityIds`` or another integer cell array, OBJ groups,
  STL solids.  ``components`` keeps and renames a subset.
* Trailing edges: Gmsh line elements (or OBJ ``l`` lines) in a group named
  ``trailing_edge...``, ``te`` or ``kutta...``; vertex-index pairs or polylines passed in;
  or sharp convex edges found from the angle between neighbouring panels.  They become the
  mesh's :class:`~icecore.geometry.mesh.TrailingEdge` in the same convention as
  :func:`icecore.geometry.wing.wing_mesh`, and cuts in the neighbour graph.
* Checks: every refusal is a :class:`~icecore.geometry.mesh.MeshError` that names what is
  wrong, how often and where (vertex and panel indices, coordinates): unreadable or
  unsupported file, no panels, NaN coordinates, too many panels, zero-area panels, open
  edges (holes), non-manifold edges, inconsistent or inward normals (``fix_normals=True``
  reorients them instead).
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import re
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from icecore.geometry.checks import check_topology
from icecore.geometry.mesh import (
    MeshError,
    PanelMesh,
    TrailingEdge,
    _merge_vertices,
    panel_geometry,
)
from icecore.geometry.topology import _pt, edge_topology, locate_degenerate
from icecore.specs import MAX_PANELS

__all__ = ["FORMATS", "UNITS", "read_mesh"]

#: file suffix -> reader
FORMATS = {".stl": "stl", ".obj": "obj", ".vtk": "vtk", ".vtu": "vtu", ".msh": "gmsh"}

#: length unit of the file's coordinates -> metres
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254, "ft": 0.3048}

# integer cell arrays that tag regions, in the order they are looked for (meshio names)
_TAG_KEYS = ("gmsh:physical", "CellEntityIds", "component", "region", "medit:ref", "tag")

# a panel whose area is below this fraction of its size (longest diagonal) squared is
# degenerate: an aspect ratio of a million, far past any usable panel
_DEGENERATE = 1e-6

# group names that mark trailing-edge lines
_TE_NAME = re.compile(r"^(trailing[ _-]?edge.*|te|te[ _-].*|kutta.*)$", re.IGNORECASE)

# a trailing-edge segment must make at least this angle with the stream (x)
_TE_MIN_ANGLE_DEG = 10.0
# a detected trailing edge's wedge must point downstream within this angle of +x
_TE_MAX_WEDGE_TILT_DEG = 75.0


@dataclass
class _Raw:
    """What a reader found: points, polygons (lists of point indices) with a region index
    each, region names, and marked trailing-edge lines (point-index pairs)."""

    points: np.ndarray
    faces: list = field(default_factory=list)  # list of (k,) int arrays
    region: list = field(default_factory=list)  # one int per face
    names: list = field(default_factory=list)
    te_lines: list = field(default_factory=list)  # (a, b) pairs
    other_cells: dict = field(default_factory=dict)  # cell type -> count (volume cells)


# ------------------------------------------------------------------------------ readers
def _read_stl(path: Path) -> _Raw:
    data = path.read_bytes()
    if len(data) >= 84:
        (n_tri,) = struct.unpack("<I", data[80:84])
        if 84 + 50 * n_tri == len(data):
            rec = np.frombuffer(
                data,
                dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]),
                count=n_tri,
                offset=84,
            )
            pts = rec["v"].reshape(-1, 3).astype(np.float64)
            faces = np.arange(3 * n_tri).reshape(-1, 3)
            return _Raw(pts, list(faces), [0] * n_tri, [""])
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError as exc:
        raise MeshError(
            f"cannot read {path}: neither a binary STL (size {len(data)} bytes does not match "
            f"its triangle count) nor ASCII text ({exc.reason} at byte {exc.start})"
        ) from None
    if not text.lstrip().lower().startswith("solid"):
        raise MeshError(f"cannot read {path}: an ASCII STL must start with 'solid'")
    pts: list = []
    region: list = []
    names: list = []
    current = -1
    for lineno, line in enumerate(text.splitlines(), start=1):
        words = line.split()
        if not words:
            continue
        key = words[0].lower()
        if key == "solid":
            names.append(" ".join(words[1:]))
            current = len(names) - 1
        elif key == "vertex":
            try:
                pts.append([float(w) for w in words[1:4]])
            except ValueError:
                raise MeshError(
                    f"cannot read {path}: bad vertex on line {lineno}: {line.strip()!r}"
                ) from None
            if len(words) != 4:
                raise MeshError(
                    f"cannot read {path}: bad vertex on line {lineno}: {line.strip()!r}"
                )
        elif key == "endloop":
            region.append(current)
    if len(pts) != 3 * len(region):
        raise MeshError(
            f"cannot read {path}: {len(pts)} vertices for {len(region)} facets (an STL facet "
            "has 3 vertices)"
        )
    p = np.asarray(pts, dtype=np.float64).reshape(-1, 3)
    faces = np.arange(p.shape[0]).reshape(-1, 3)
    return _Raw(p, list(faces), region, names or [""])


def _read_obj(path: Path) -> _Raw:
    try:
        text = path.read_text()
    except UnicodeDecodeError as exc:
        raise MeshError(f"cannot read {path}: not an OBJ text file ({exc.reason})") from None
    pts: list = []
    faces: list = []
    region: list = []
    names: list = [""]
    lines: list = []
    line_group: list = []
    current = 0

    def index(word: str, lineno: int) -> int:
        try:
            i = int(word.split("/")[0])
        except ValueError:
            raise MeshError(f"cannot read {path}: bad index {word!r} on line {lineno}") from None
        # OBJ counts from 1; negative indices count back from the last vertex read
        return i - 1 if i > 0 else len(pts) + i

    for lineno, line in enumerate(text.splitlines(), start=1):
        words = line.split()
        if not words or words[0].startswith("#"):
            continue
        key = words[0]
        if key == "v":
            try:
                pts.append([float(w) for w in words[1:4]])
            except ValueError:
                raise MeshError(f"cannot read {path}: bad vertex on line {lineno}") from None
        elif key in ("g", "o"):
            name = " ".join(words[1:]) or f"group_{len(names)}"
            if name in names:
                current = names.index(name)
            else:
                names.append(name)
                current = len(names) - 1
        elif key == "f":
            faces.append(np.array([index(w, lineno) for w in words[1:]], dtype=np.int64))
            region.append(current)
        elif key == "l":
            idx = [index(w, lineno) for w in words[1:]]
            for a, b in zip(idx[:-1], idx[1:]):
                lines.append((a, b))
                line_group.append(current)
    raw = _Raw(np.asarray(pts, dtype=np.float64).reshape(-1, 3), faces, region, names)
    raw.te_lines = [ab for ab, g in zip(lines, line_group) if _TE_NAME.match(names[g])]
    # a group holding only trailing-edge lines is no surface component
    return raw


def _read_meshio(path: Path, fmt: str) -> _Raw:
    import meshio

    said = io.StringIO()
    try:
        # meshio prints its reader's complaint and then calls sys.exit(1): keep the words
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
            m = meshio.read(str(path), file_format=fmt)
    except (Exception, SystemExit) as exc:  # any of meshio's failures means "cannot read"
        detail = " ".join(said.getvalue().split()) or f"{type(exc).__name__}: {exc}"
        raise MeshError(f"cannot read {path} as {fmt}: {detail}") from None
    key = next((k for k in _TAG_KEYS if k in m.cell_data), None)
    # Gmsh physical names: (tag, dimension) -> name
    phys = {(int(v[0]), int(v[1])): name for name, v in (m.field_data or {}).items() if len(v) >= 2}
    raw = _Raw(np.asarray(m.points, dtype=np.float64))
    if raw.points.ndim == 2 and raw.points.shape[1] == 2:
        raw.points = np.column_stack([raw.points, np.zeros(len(raw.points))])
    tag_of: dict = {}
    corners = {"triangle": 3, "triangle6": 3, "triangle7": 3, "quad": 4, "quad8": 4, "quad9": 4}
    for b, block in enumerate(m.cells):
        tags = (
            np.asarray(m.cell_data[key][b]).reshape(-1).astype(np.int64)
            if key is not None
            else np.zeros(len(block.data), dtype=np.int64)
        )
        if block.type in corners:
            k = corners[block.type]
            for cell, t in zip(np.asarray(block.data)[:, :k], tags):
                t = int(t)
                if t not in tag_of:
                    tag_of[t] = len(raw.names)
                    name = phys.get((t, 2))
                    if name is None:
                        name = f"component_{t}" if key is not None else ""
                    raw.names.append(name)
                raw.faces.append(cell)
                raw.region.append(tag_of[t])
        elif block.type in ("polygon",) or block.type.startswith("polygon"):
            for cell, t in zip(np.asarray(block.data), tags):
                t = int(t)
                if t not in tag_of:
                    tag_of[t] = len(raw.names)
                    raw.names.append(phys.get((t, 2), f"component_{t}" if key else ""))
                raw.faces.append(cell)
                raw.region.append(tag_of[t])
        elif block.type in ("line", "line3"):
            for cell, t in zip(np.asarray(block.data)[:, :2], tags):
                name = phys.get((int(t), 1), "")
                if _TE_NAME.match(name):
                    raw.te_lines.append((int(cell[0]), int(cell[1])))
        elif block.type != "vertex":
            raw.other_cells[block.type] = raw.other_cells.get(block.type, 0) + len(block.data)
    return raw


# ---------------------------------------------------------------------- trailing edges
def _polyline_edges(vertices, edges, polylines, tol) -> list:
    """Mesh edges (pairs) whose two end points lie within ``tol`` of one segment of a
    polyline."""
    out = []
    pa, pb = vertices[edges[:, 0]], vertices[edges[:, 1]]
    for k, line in enumerate(polylines):
        line = np.asarray(line, dtype=np.float64)
        if line.ndim != 2 or line.shape[1] != 3 or line.shape[0] < 2:
            raise MeshError(
                f"trailing edge {k}: a polyline needs (P >= 2, 3) points; got shape {line.shape}"
            )
        hit = np.zeros(len(edges), dtype=bool)
        for s0, s1 in zip(line[:-1], line[1:]):
            hit |= (_seg_dist(pa, s0, s1) < tol) & (_seg_dist(pb, s0, s1) < tol)
        if not hit.any():
            raise MeshError(
                f"trailing edge {k}: no mesh edge lies on the polyline from {_pt(line[0])} to "
                f"{_pt(line[-1])} (within {tol:.3g} m)"
            )
        out.extend(map(tuple, edges[hit]))
    return out


def _seg_dist(p, s0, s1):
    d = s1 - s0
    t = np.clip(((p - s0) @ d) / max(float(d @ d), 1e-300), 0.0, 1.0)
    return np.linalg.norm(p - (s0 + t[:, None] * d), axis=1)


def _detect_edges(vertices, quads, topo, te_angle_deg) -> list:
    """Sharp convex edges whose wedge points downstream: the two panels' outward normals
    more than 180 - ``te_angle_deg`` degrees apart, each panel behind the other's plane,
    and the normals' bisector within 75 degrees of +x (a Kutta edge sheds its wake
    downstream; a sharp leading edge or a tip edge is no trailing edge)."""
    e_idx, a, b = topo.pairs()
    cen, nrm, _, _ = panel_geometry(vertices[quads])
    cos = np.einsum("ij,ij->i", nrm[a], nrm[b])
    sharp = cos < np.cos(np.radians(180.0 - te_angle_deg))
    convex = np.einsum("ij,ij->i", cen[b] - cen[a], nrm[a]) < 0.0
    bis = nrm[a] + nrm[b]
    blen = np.linalg.norm(bis, axis=1)
    down = bis[:, 0] > np.cos(np.radians(_TE_MAX_WEDGE_TILT_DEG)) * blen
    keep = sharp & convex & down
    return list(map(tuple, topo.edges[e_idx[keep]]))


def _chains(pairs: list) -> list:
    """Chain edges (vertex pairs) into polylines (vertex lists), split at junctions; a
    closed loop comes back to its first vertex."""
    adj: dict = {}
    for a, b in pairs:
        adj.setdefault(a, []).append(b)
        adj.setdefault(b, []).append(a)
    used: set = set()

    def walk(v0, v1):
        line = [v0, v1]
        used.add(frozenset((v0, v1)))
        while len(adj[line[-1]]) == 2:
            nxt = [w for w in adj[line[-1]] if frozenset((line[-1], w)) not in used]
            if not nxt:
                break
            used.add(frozenset((line[-1], nxt[0])))
            line.append(nxt[0])
        return line

    chains = []
    # open chains start at ends and junctions (degree != 2); what is left are loops
    for ends_only in (True, False):
        for v in sorted(adj):
            if ends_only and len(adj[v]) == 2:
                continue
            for w in adj[v]:
                if frozenset((v, w)) not in used:
                    chains.append(walk(v, w))
    return chains


def _trailing_edge(vertices, topo, pairs) -> tuple[TrailingEdge, list]:
    """The TrailingEdge of edges ``pairs`` (merged vertex indices) and the cut pairs.

    Convention of :func:`icecore.geometry.wing.wing_mesh`: each chain runs towards +y (a
    vertical one towards +z); ``upper`` is the panel that runs the segment from start to
    end, so the wake panel (start, start + L x, end + L x, end), whose normal is x × (end -
    start), faces it.
    """
    keys = topo.edges[:, 0] * (int(topo.edges.max()) + 1) + topo.edges[:, 1]
    width = int(topo.edges.max()) + 1
    order = np.argsort(keys)
    pairs = sorted({(min(a, b), max(a, b)) for a, b in pairs})
    for a, b in pairs:
        k = a * width + b
        pos = np.searchsorted(keys, k, sorter=order)
        e = order[pos] if pos < len(keys) else -1
        if e < 0 or keys[e] != k:
            raise MeshError(
                f"trailing edge (vertex {a}, vertex {b}) from {_pt(vertices[a])} to "
                f"{_pt(vertices[b])} is not an edge of the mesh"
            )
        if topo.count[e] != 2:
            raise MeshError(
                f"trailing edge (vertex {a}, vertex {b}) from {_pt(vertices[a])} to "
                f"{_pt(vertices[b])} is used by {topo.count[e]} panel(s); a Kutta edge lies "
                "between exactly two"
            )
    starts, ends, upper, lower = [], [], [], []
    for chain in _chains(pairs):
        p = vertices[chain]
        d = p[-1] - p[0]
        length = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
        flip = d[1] < 0 if abs(d[1]) > 1e-6 * length else d[2] < 0
        if flip:
            chain = chain[::-1]
        for a, b in zip(chain[:-1], chain[1:]):
            seg = vertices[b] - vertices[a]
            sin = np.linalg.norm(np.cross([1.0, 0.0, 0.0], seg)) / np.linalg.norm(seg)
            if sin < np.sin(np.radians(_TE_MIN_ANGLE_DEG)):
                raise MeshError(
                    f"trailing edge (vertex {a}, vertex {b}) from {_pt(vertices[a])} to "
                    f"{_pt(vertices[b])} runs within {_TE_MIN_ANGLE_DEG:g} degrees of the "
                    "stream (x): no wake can be shed from it"
                )
            lo, hi = min(a, b), max(a, b)
            e = order[np.searchsorted(keys, lo * width + hi, sorter=order)]
            s = topo.first[e]
            sides = topo.side_panel[s : s + 2]
            fwd = topo.side_forward[s : s + 2]
            runs_ab = fwd == (a < b)
            if runs_ab.sum() != 1:
                raise MeshError(
                    f"trailing edge (vertex {a}, vertex {b}): its panels {sides.tolist()} are "
                    "not consistently oriented"
                )
            starts.append(vertices[a])
            ends.append(vertices[b])
            upper.append(int(sides[runs_ab][0]))
            lower.append(int(sides[~runs_ab][0]))
    te = TrailingEdge(
        start=np.asarray(starts, dtype=np.float64).reshape(-1, 3),
        end=np.asarray(ends, dtype=np.float64).reshape(-1, 3),
        upper=np.asarray(upper, dtype=np.int64),
        lower=np.asarray(lower, dtype=np.int64),
    )
    return te, pairs


# --------------------------------------------------------------------------- read_mesh
def read_mesh(
    path,
    *,
    components=None,
    trailing_edges="auto",
    te_angle_deg: float = 60.0,
    max_panels: int | None = None,
    units: str = "m",
    scale: float = 1.0,
    fix_normals: bool = False,
    require_closed: bool = True,
    merge_tol: float = 1e-12,
    triangle_collocation: str = "centroid",
    info: dict | None = None,
) -> PanelMesh:
    """Read a surface mesh file into a checked, tagged :class:`PanelMesh`.

    Parameters
    ----------
    path : str or Path
        ``.stl``, ``.obj``, ``.vtk``, ``.vtu`` or ``.msh`` (see :data:`FORMATS`).
    components : None, sequence or mapping
        None: every surface region of the file is a component (one for a file without
        regions).  A sequence of region names (or integer tags): keep only those regions.
        A mapping {region name or tag: component name}: keep those regions and rename them
        (regions mapped to the same name become one component).
    trailing_edges : "auto", "marked", "detect", None, (E, 2) ints or list of polylines
        Where Kutta wakes are shed.  "auto": the file's marked trailing-edge lines if it has
        any, else "detect".  "marked": the file's lines in a group named
        ``trailing_edge...``, ``te`` or ``kutta...`` (Gmsh physical lines, OBJ ``l``).
        "detect": sharp convex edges whose wedge points downstream (+x), with an included
        angle below ``te_angle_deg``.  None: no trailing edge (a non-lifting body).  An
        integer array (E, 2): vertex-index pairs in the file's numbering.  A list of (P, 3)
        polylines, m (after ``units`` and ``scale``): every mesh edge lying on one, within
        1e-4 of the mesh size.
    te_angle_deg : float
        Largest included angle between the two surfaces at a detected trailing edge (60:
        normals more than 120 degrees apart), degrees.
    max_panels : int, optional
        Refuse larger meshes (default :data:`icecore.specs.MAX_PANELS`: the dense solve
        holds two N x N float64 matrices).
    units : {"m", "cm", "mm", "in", "ft"}
        Length unit of the file's coordinates.
    scale : float
        Further factor on the coordinates (after ``units``).
    fix_normals : bool
        Reorient inconsistent or inward panels instead of refusing them.
    require_closed : bool
        Refuse open edges (holes) and inward shells; keep True for ``solve_flow``.
    merge_tol : float
        Vertices closer than this fraction of the mesh extent are one (STL repeats every
        vertex per facet).
    triangle_collocation : {"centroid", "corner_mean"}
        Where a triangle is collocated: its centroid (default), or the mean of the four
        corners of the quad with a repeated corner that stores it (what
        :meth:`PanelMesh.from_quads` computes, a third of the way from the centroid towards
        the repeated corner).  Measured on all-triangle meshes: the icosphere's max
        |Cp - exact| is about 3 x smaller at the centroid, and a triangulated wing's CL
        came out 9-17 % high at the corner mean (not converging with the mesh) and within
        0.5 % of the quad wing at the centroid.
    info : dict, optional
        Added to ``mesh.info``: reference values such as ``area`` (m², for CL), ``span``
        (m, sets the wake length), ``mean_chord`` and ``moment_ref``.

    Returns
    -------
    PanelMesh
        With ``component`` / ``component_names`` per region and ``trailing_edge`` (None
        when there is none).

    Raises
    ------
    MeshError
        For an unreadable or unsupported file, no panels, non-finite coordinates, too many
        panels, zero-area panels, open, non-manifold or misoriented edges, inward normals,
        or a trailing edge that is not a two-panel edge across the stream; the message
        names the first offending vertices or panels and their coordinates.
    """
    path = Path(path)
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise MeshError(
            f"cannot read {path}: unsupported mesh format {path.suffix or '(no suffix)'!r}; "
            f"supported: {', '.join(FORMATS)}"
        )
    if not path.is_file():
        raise MeshError(f"cannot read {path}: no such file")
    if units not in UNITS:
        raise MeshError(f"units must be one of {sorted(UNITS)}; got {units!r}")
    if not (np.isfinite(scale) and scale > 0):
        raise MeshError(f"scale must be a positive finite number; got {scale!r}")
    if triangle_collocation not in ("centroid", "corner_mean"):
        raise MeshError(
            f"triangle_collocation must be 'centroid' or 'corner_mean'; got {triangle_collocation!r}"
        )
    if not 0.0 < te_angle_deg < 180.0:
        raise MeshError(f"te_angle_deg must lie in (0, 180) degrees; got {te_angle_deg}")
    limit = MAX_PANELS if max_panels is None else int(max_panels)

    if fmt == "stl":
        raw = _read_stl(path)
    elif fmt == "obj":
        raw = _read_obj(path)
    else:
        raw = _read_meshio(path, fmt)

    # panels: triangles as quads with a repeated last corner, polygons as triangle fans
    quads, region = [], []
    for f, r in zip(raw.faces, raw.region):
        f = np.asarray(f, dtype=np.int64)
        if f.size == 3:
            quads.append([f[0], f[1], f[2], f[2]])
            region.append(r)
        elif f.size == 4:
            quads.append(list(f))
            region.append(r)
        elif f.size > 4:
            for i in range(1, f.size - 1):
                quads.append([f[0], f[i], f[i + 1], f[i + 1]])
                region.append(r)
    if not quads:
        found = ", ".join(f"{n} {t}" for t, n in raw.other_cells.items()) or "nothing"
        raise MeshError(
            f"{path}: no panels (the file has no triangles or quads; found {found}); export "
            "the body's surface"
        )
    q = np.asarray(quads, dtype=np.int64)
    region = np.asarray(region, dtype=np.int64)
    pts = raw.points
    if q.min() < 0 or q.max() >= len(pts):
        bad = int(np.flatnonzero((q < 0).any(1) | (q >= len(pts)).any(1))[0])
        raise MeshError(
            f"{path}: panel {bad} refers to vertex indices {q[bad].tolist()} outside the "
            f"file's {len(pts)} vertices"
        )

    # components: which regions to keep and what to call them
    names = [
        n or (path.stem if len(raw.names) == 1 else f"component_{i}")
        for i, n in enumerate(raw.names)
    ]
    names = _unique(names)
    if components is not None:
        mapping = dict(components) if isinstance(components, dict) else {c: c for c in components}
        region_of_key = {}
        for key in mapping:
            if isinstance(key, str) and key in names:
                region_of_key[key] = names.index(key)
            elif isinstance(key, (int, np.integer)) and f"component_{int(key)}" in names:
                region_of_key[key] = names.index(f"component_{int(key)}")
            else:
                raise MeshError(f"{path}: no region {key!r}; regions in the file: {names}")
        new_names = _unique_keep_order([str(mapping[k]) for k in mapping])
        new_of_region = -np.ones(len(names), dtype=np.int64)
        for key, r in region_of_key.items():
            new_of_region[r] = new_names.index(str(mapping[key]))
        keep = new_of_region[region] >= 0
        q, region = q[keep], new_of_region[region[keep]]
        names = new_names
    else:
        used_regions = np.unique(region)
        new_of_region = -np.ones(len(names), dtype=np.int64)
        new_of_region[used_regions] = np.arange(used_regions.size)
        region = new_of_region[region]
        names = [names[r] for r in used_regions]

    if q.shape[0] > limit:
        n = q.shape[0]
        raise MeshError(
            f"{path}: {n} panels, more than the limit of {limit} (max_panels, by default "
            f"icecore.specs.MAX_PANELS: the dense solve holds two {n} x {n} float64 matrices, "
            f"{16 * n * n / 1e9:.3g} GB); coarsen the mesh, or pass max_panels={n} to allow it"
        )

    # coordinates: non-finite ones refused where a panel uses them
    used = np.unique(q)
    pts = pts * (UNITS[units] * scale)
    bad = used[~np.all(np.isfinite(pts[used]), axis=1)]
    if bad.size:
        p = int(np.flatnonzero(np.isin(q, bad[:1]).any(1))[0])
        raise MeshError(
            f"{path}: {bad.size} of the file's vertices have non-finite coordinates; first: "
            f"vertex {bad[0]} = {_pt(pts[bad[0]])}, used by panel {p}"
        )
    # drop unused points, merge coincident ones (STL repeats each vertex per facet)
    compact = -np.ones(len(pts), dtype=np.int64)
    compact[used] = np.arange(used.size)
    v, remap = _merge_vertices(pts[used], merge_tol)
    file_to_mesh = np.where(compact >= 0, remap[np.maximum(compact, 0)], -1)
    q = file_to_mesh[q]

    corners = v[q]
    _, _, areas, sizes = panel_geometry(corners)
    extent = float(np.ptp(v, axis=0).max()) or 1.0
    # a triangle may collapse to an edge once coincident vertices are merged; relative to
    # its own size, since float32 (binary STL) rounding leaves a collinear sliver an area
    # of about 1e-7 of its size squared
    distinct = np.array([len(set(r)) for r in q.tolist()])
    degenerate = np.flatnonzero(
        (areas <= _DEGENERATE * sizes**2) | (areas <= 0.5e-14 * extent**2) | (distinct < 3)
    )
    if degenerate.size:
        rule = ": area below 1e-6 of the size squared"
        raise MeshError(f"{path}: " + locate_degenerate(corners, degenerate, rule))
    try:
        q = check_topology(v, q, require_closed=require_closed, fix_normals=fix_normals)
    except MeshError as exc:
        raise MeshError(f"{path}: {exc}") from None

    topo = edge_topology(q)
    te, cut = None, []
    te_pairs = _te_pairs(trailing_edges, raw, v, q, topo, file_to_mesh, te_angle_deg, extent)
    if te_pairs:
        try:
            te, cut = _trailing_edge(v, topo, te_pairs)
        except MeshError as exc:
            raise MeshError(f"{path}: {exc}") from None
    meta = {
        "body": names[0] if len(names) == 1 else path.stem,
        "source": str(path),
        "format": fmt,
        "units": units,
        "scale": float(scale),
    }
    mesh = PanelMesh.from_quads(
        v,
        q,
        trailing_edge=te,
        require_closed=require_closed,
        cut_edges=cut,
        merge_tol=0.0,
        info={**meta, "collocation": triangle_collocation, **(info or {})},
        component=region,
        component_names=tuple(names),
    )
    if triangle_collocation == "corner_mean":
        return mesh
    return dataclasses.replace(mesh, centroids=distinct_corner_mean(mesh.quads, mesh.corners))


def distinct_corner_mean(quads: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Mean of each panel's distinct corners (N, 3): the centroid of a triangle stored as
    a quad with a repeated corner, the corner mean of a quad."""
    first = np.ones(quads.shape, dtype=bool)
    for k in range(1, 4):
        first[:, k] = np.all(quads[:, :k] != quads[:, k : k + 1], axis=1)
    w = first.astype(np.float64)
    return np.einsum("nk,nkc->nc", w, corners) / w.sum(axis=1)[:, None]


def _te_pairs(spec, raw, v, q, topo, file_to_mesh, te_angle_deg, extent) -> list:
    """Trailing-edge vertex pairs (merged numbering) from the ``trailing_edges`` argument."""
    if spec is None or spec is False:
        return []
    if isinstance(spec, str):
        if spec not in ("auto", "marked", "detect"):
            raise MeshError(
                f"trailing_edges must be 'auto', 'marked', 'detect', None, vertex pairs or "
                f"polylines; got {spec!r}"
            )
        if spec in ("auto", "marked") and raw.te_lines:
            lines = np.asarray(raw.te_lines, dtype=np.int64)
            mapped = file_to_mesh[lines]
            if np.any(mapped < 0):
                a, b = lines[np.flatnonzero((mapped < 0).any(1))[0]]
                raise MeshError(
                    f"marked trailing-edge line (file vertex {a}, {b}) is not on any panel"
                )
            return [tuple(p) for p in mapped.tolist() if p[0] != p[1]]
        if spec == "marked":
            raise MeshError(
                "trailing_edges='marked' but the file marks no trailing-edge lines (a line "
                "group named 'trailing_edge', 'te' or 'kutta')"
            )
        return _detect_edges(v, q, topo, te_angle_deg)
    arr = np.asarray(spec, dtype=object)
    if (
        arr.ndim == 2
        and arr.shape[1] == 2
        and all(isinstance(x, (int, np.integer)) for x in arr.ravel())
    ):
        pairs = np.asarray(spec, dtype=np.int64)
        if pairs.min() < 0 or pairs.max() >= len(file_to_mesh) or np.any(file_to_mesh[pairs] < 0):
            raise MeshError(
                "trailing_edges vertex pairs must be indices of the file's vertices used by "
                f"panels (0 to {len(file_to_mesh) - 1})"
            )
        return [tuple(p) for p in file_to_mesh[pairs].tolist()]
    return _polyline_edges(v, topo.edges, list(spec), 1e-4 * extent)


def _unique(names: list) -> list:
    """Names made unique by a numeric suffix."""
    out: list = []
    for n in names:
        m, k = n, 1
        while m in out:
            k += 1
            m = f"{n}_{k}"
        out.append(m)
    return out


def _unique_keep_order(names: list) -> list:
    return list(dict.fromkeys(names))
