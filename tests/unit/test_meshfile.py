"""Imported meshes (icecore.geometry.read_mesh) and the winding-number watertightness
check: formats, component tags, trailing edges, and the refusals with their messages.

Every file is written at test time into tmp_path, by trimesh, gmsh or meshio where the
point is that someone else wrote it.
"""

import numpy as np
import pytest

import icecore as ic
from icecore.geometry.checks import check_watertight, winding_numbers
from icecore.geometry.mesh import MeshError
from icecore.geometry.meshfile import read_mesh
from icecore.geometry.wing import wing_mesh

trimesh = pytest.importorskip("trimesh")
meshio = pytest.importorskip("meshio")

FLOW0 = ic.FlowSpec(speed=1.0, aoa_deg=0.0)


def _icosphere(tmp_path, subdivisions, name="sphere.stl", radius=1.0, centre=(0, 0, 0)):
    s = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    s.apply_translation(centre)
    path = tmp_path / name
    s.export(path)
    return path, s


def _triangles(quads):
    """Quads (triangles repeat a corner) -> triangles (0, 1, 2), (0, 2, 3) without the
    collapsed ones."""
    out = []
    for row in quads.tolist():
        u = [row[0]]
        for x in row[1:]:
            if x != u[-1] and x != u[0]:
                u.append(x)
        out.extend([u[0], u[i], u[i + 1]] for i in range(1, len(u) - 1))
    return np.asarray(out)


def _write_ascii_stl(path, solids):
    """solids: {name: (vertices, triangles)}; our own writer, for named solids."""
    lines = []
    for name, (v, t) in solids.items():
        lines.append(f"solid {name}")
        for tri in t:
            lines += ["  facet normal 0 0 0", "    outer loop"]
            lines += [f"      vertex {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in v[tri]]
            lines += ["    endloop", "  endfacet"]
        lines.append(f"endsolid {name}")
    path.write_text("\n".join(lines) + "\n")
    return path


def _cp_error(mesh):
    sol = ic.solve_flow(mesh, FLOW0)
    c = mesh.centroids
    theta = np.arccos(c[:, 0] / np.linalg.norm(c, axis=1))  # from +x, the free stream
    err = np.abs(sol.cp - (1.0 - 2.25 * np.sin(theta) ** 2))  # Lamb, Hydrodynamics
    return err.max(), np.sqrt(np.mean(err**2))


# --------------------------------------------------------------------- the done-when test
def test_sphere_stl_by_trimesh_matches_exact_cp(tmp_path):
    errors = []
    for sub in (2, 3):
        path, s = _icosphere(tmp_path, sub, f"ico{sub}.stl")
        mesh = read_mesh(path)
        assert mesh.n_panels == len(s.faces) and mesh.trailing_edge is None
        assert mesh.volume == pytest.approx(s.volume, rel=1e-6)
        errors.append(_cp_error(mesh))
    (max2, rms2), (max3, rms3) = errors
    # Icosphere triangles, 320 / 1280 panels (5120 measured once): max |Cp - exact| 0.0364,
    # 0.0226 (0.0115), rms 0.0136, 0.0060 (0.0028): first order, where the quad sphere of
    # tests/validation/test_bodies_flow.py is second order (0.0026 at 2048 panels); the
    # least-squares surface gradient on an unstructured triangle stencil is first order.
    # Collocated at the corner mean of the stored quad (triangle_collocation="corner_mean")
    # the errors are about 3 x larger: 0.126, 0.064 (0.031).  The bounds check the order
    # and the level with room for platform round-off, and the pin the value.
    assert np.log2(rms2 / rms3) > 0.9  # measured 1.19
    assert np.log2(max2 / max3) > 0.5  # measured 0.69 (1.0 from 1280 to 5120)
    assert max3 < 0.03 and rms3 < 0.008
    assert max3 == pytest.approx(0.02257, rel=0.02)  # regression pin


def test_holed_stl_is_refused_naming_the_hole(tmp_path):
    s = trimesh.creation.icosphere(subdivisions=2)
    s.update_faces(np.arange(len(s.faces)) >= 3)  # remove three neighbouring-ish faces
    path = tmp_path / "holed.stl"
    s.export(path)
    with pytest.raises(MeshError, match=r"not closed: \d+ open edge\(s\).*hole 1: .* around") as e:
        read_mesh(path)
    assert "holed.stl" in str(e.value) and "from (" in str(e.value)
    # the winding number sees the gap as a fraction
    m = read_mesh(path, require_closed=False)
    k = winding_numbers(m, [[0.0, 0.0, 0.0], [0.1, -0.2, 0.3]])
    assert np.all((k > 0.9) & (k < 1.0 - 1e-3))
    with pytest.raises(MeshError, match=r"winding number -?0\.\d+ \(should be 0 or 1\)"):
        check_watertight(m, n_points=200)


# ------------------------------------------------------------------------- round trips
def test_round_trips_stl_obj_vtk_vtu(tmp_path):
    ref = ic.bodies.sphere(1.0, 8, 16)
    tri = _triangles(ref.quads)
    files = {
        "binary.stl": lambda p: trimesh.Trimesh(ref.vertices, tri, process=False).export(p),
        "ascii.stl": lambda p: _write_ascii_stl(p, {"ball": (ref.vertices, tri)}),
        "quads.obj": lambda p: meshio.write(p, meshio.Mesh(ref.vertices, [("quad", ref.quads)])),
        "quads.vtk": lambda p: meshio.write(p, meshio.Mesh(ref.vertices, [("quad", ref.quads)])),
        "quads.vtu": lambda p: meshio.write(p, meshio.Mesh(ref.vertices, [("quad", ref.quads)])),
    }
    for name, write in files.items():
        write(tmp_path / name)
        m = read_mesh(tmp_path / name)
        n_expected = len(tri) if name.endswith(".stl") else ref.n_panels
        assert m.n_panels == n_expected, name
        assert m.volume == pytest.approx(ref.volume, rel=1e-6), name
        assert m.closed and len(m.component_names) == 1
    assert read_mesh(tmp_path / "ascii.stl").component_names == ("ball",)
    # the same sphere, in millimetres
    meshio.write(tmp_path / "mm.vtk", meshio.Mesh(1000 * ref.vertices, [("quad", ref.quads)]))
    m = read_mesh(tmp_path / "mm.vtk", units="mm", scale=2.0)
    assert m.volume == pytest.approx(8 * ref.volume, rel=1e-9)


def test_components_from_stl_solids_obj_groups_and_vtk_cell_ids(tmp_path):
    a = ic.bodies.sphere(0.5, 6, 12)
    b = ic.bodies.spheroid(1.0, 0.3, 6, 12)
    vb = b.vertices + [0.0, 3.0, 0.0]
    _write_ascii_stl(
        tmp_path / "two.stl",
        {"ball": (a.vertices, _triangles(a.quads)), "pod": (vb, _triangles(b.quads))},
    )
    m = read_mesh(tmp_path / "two.stl")
    assert m.component_names == ("ball", "pod")
    assert m.panels_of("pod").size == _triangles(b.quads).shape[0]
    assert np.all(m.centroids[m.panels_of("pod"), 1] > 2.0)
    # keep one, renamed
    only = read_mesh(tmp_path / "two.stl", components={"pod": "nacelle"})
    assert only.component_names == ("nacelle",) and np.all(only.centroids[:, 1] > 2.0)
    with pytest.raises(
        MeshError, match=r"no region 'wing'; regions in the file: \['ball', 'pod'\]"
    ):
        read_mesh(tmp_path / "two.stl", components=["wing"])

    # OBJ groups, written by hand as a user's exporter would
    lines = [f"v {x} {y} {z}" for x, y, z in np.vstack([a.vertices, vb])]
    lines.append("g ball")
    lines += ["f " + " ".join(str(i + 1) for i in q) for q in a.quads]
    lines.append("g pod")
    off = len(a.vertices)
    lines += ["f " + " ".join(str(i + 1 + off) for i in q) for q in b.quads]
    (tmp_path / "two.obj").write_text("\n".join(lines) + "\n")
    m = read_mesh(tmp_path / "two.obj")
    assert m.component_names == ("ball", "pod") and m.n_panels == a.n_panels + b.n_panels

    # VTK: an integer cell array tags the regions
    pts = np.vstack([a.vertices, vb])
    cells = [("quad", np.vstack([a.quads, b.quads + off]))]
    ids = np.r_[np.full(a.n_panels, 4), np.full(b.n_panels, 9)]
    meshio.write(tmp_path / "two.vtu", meshio.Mesh(pts, cells, cell_data={"CellEntityIds": [ids]}))
    m = read_mesh(tmp_path / "two.vtu", components={4: "ball", 9: "pod"})
    assert m.component_names == ("ball", "pod")
    np.testing.assert_array_equal(np.bincount(m.component), [a.n_panels, b.n_panels])


def _gmsh_wedge_and_ball(path):
    """A thin wedge wing (sharp edge at x = 1 along y) and a ball, meshed by gmsh with
    physical surfaces "wedge" and "ball" and the sharp edge as a physical line
    "trailing_edge"."""
    gmsh = pytest.importorskip("gmsh")
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("wedge")
        occ = gmsh.model.occ
        p = [occ.addPoint(0, 0, 0.06), occ.addPoint(0, 0, -0.06), occ.addPoint(1, 0, 0)]
        loop = occ.addCurveLoop(
            [occ.addLine(p[0], p[1]), occ.addLine(p[1], p[2]), occ.addLine(p[2], p[0])]
        )
        out = occ.extrude([(2, occ.addPlaneSurface([loop]))], 0, 2.0, 0)
        ball = occ.addSphere(0.5, 5.0, 0.0, 0.4)
        occ.synchronize()
        te = []
        for _, tag in gmsh.model.getEntities(1):
            x0, y0, _, x1, y1, _ = gmsh.model.getBoundingBox(1, tag)
            if x0 > 0.99 and y1 - y0 > 1.9:
                te.append(tag)
        wedge = [t for _, t in gmsh.model.getBoundary([(3, out[1][1])], oriented=False)]
        sph = [t for _, t in gmsh.model.getBoundary([(3, ball)], oriented=False)]
        gmsh.model.addPhysicalGroup(2, wedge, name="wedge")
        gmsh.model.addPhysicalGroup(2, sph, name="ball")
        gmsh.model.addPhysicalGroup(1, te, name="trailing_edge")
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.15)
        gmsh.model.mesh.generate(2)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()
    return path


def test_gmsh_physical_groups_and_marked_trailing_edge(tmp_path):
    path = _gmsh_wedge_and_ball(tmp_path / "wedge.msh")
    m = read_mesh(path)
    assert m.component_names == ("wedge", "ball")
    te = m.trailing_edge
    assert te.n_strips > 5
    # along the sharp edge, towards +y; upper panels on top (the wing-mesh convention)
    np.testing.assert_allclose(te.start[:, [0, 2]], [[1.0, 0.0]] * te.n_strips, atol=1e-12)
    assert np.all(te.end[:, 1] > te.start[:, 1])
    assert np.all(m.normals[te.upper, 2] > 0.9) and np.all(m.normals[te.lower, 2] < -0.9)
    assert np.all(m.component[te.upper] == 0)
    # detection finds the same edge; the ball and the wedge's blunt corners are no edges
    det = read_mesh(path, trailing_edges="detect")
    assert _segments(det.trailing_edge) == _segments(te)
    assert read_mesh(path, trailing_edges=None).trailing_edge is None
    check_watertight(m, n_points=300)


def _segments(te):
    return sorted(tuple(np.round(np.r_[s, e], 9)) for s, e in zip(te.start, te.end))


# ----------------------------------------------------------------------- trailing edges
def _wing_info(wm):
    return {k: wm.info[k] for k in ("area", "mean_chord", "span", "moment_ref")}


def test_wing_stl_round_trip_detects_its_trailing_edge_and_lift(tmp_path):
    spec = ic.WingSpec.thesis_mesh()
    wm = wing_mesh(spec)
    tri = _triangles(wm.quads)
    trimesh.Trimesh(wm.vertices, tri, process=False).export(tmp_path / "wing.stl")
    m = read_mesh(tmp_path / "wing.stl", info=_wing_info(wm))
    assert _segments(m.trailing_edge) == _segments(wm.trailing_edge)
    # the same panels on each side: an upper wing panel became the triangle on its TE edge
    up = m.centroids[m.trailing_edge.upper]
    assert np.all(up[:, 2] > 0) and np.all(m.centroids[m.trailing_edge.lower, 2] < 0)
    flow = ic.FlowSpec(aoa_deg=5.0)
    s0, s1 = ic.solve_flow(wm, flow), ic.solve_flow(m, flow)
    # triangles split every quad: other panels, so not the same CL to round-off.  Measured
    # (18 x 5 wing, 126 quads vs 244 triangles): pressure CL 0.3912 vs 0.3901, circulation
    # CL 0.3780 vs 0.3866 (the triangles' TE panels see another mu jump: 2.2 %)
    assert s1.cl == pytest.approx(s0.cl, rel=0.01)
    assert s1.cl_kutta_joukowski == pytest.approx(s0.cl_kutta_joukowski, rel=0.03)

    # quads kept (VTK): the same mesh, the same CL to round-off
    meshio.write(tmp_path / "wing.vtk", meshio.Mesh(wm.vertices, [("quad", wm.quads)]))
    mq = read_mesh(tmp_path / "wing.vtk", info=_wing_info(wm))
    assert _segments(mq.trailing_edge) == _segments(wm.trailing_edge)
    np.testing.assert_array_equal(np.sort(mq.trailing_edge.upper), np.sort(wm.trailing_edge.upper))
    np.testing.assert_array_equal(np.sort(mq.trailing_edge.lower), np.sort(wm.trailing_edge.lower))
    # the wing's cap triangles are collocated at their centroid here, at the corner mean by
    # wing_mesh: CL moves by 9e-5 relative (measured); with the wing's own convention the
    # solution is the same to round-off
    assert ic.solve_flow(mq, flow).cl == pytest.approx(s0.cl, rel=1e-3)
    mq = read_mesh(tmp_path / "wing.vtk", info=_wing_info(wm), triangle_collocation="corner_mean")
    assert ic.solve_flow(mq, flow).cl == pytest.approx(s0.cl, rel=1e-9)


def test_trailing_edge_from_pairs_and_polylines(tmp_path):
    wm = wing_mesh(ic.WingSpec.thesis_mesh())
    meshio.write(tmp_path / "wing.vtk", meshio.Mesh(wm.vertices, [("quad", wm.quads)]))
    # a straight polyline through the TE end points catches every edge on it
    line = [np.array([[1.0, 0.0, 0.0], [1.0, 5.0, 0.0]])]
    m = read_mesh(tmp_path / "wing.vtk", trailing_edges=line)
    assert _segments(m.trailing_edge) == _segments(wm.trailing_edge)
    # vertex pairs in the file's numbering
    te = wm.trailing_edge

    def vid(p):
        return int(np.flatnonzero(np.all(wm.vertices == p, axis=1))[0])

    pairs = [(vid(a), vid(b)) for a, b in zip(te.start, te.end)]
    m = read_mesh(tmp_path / "wing.vtk", trailing_edges=pairs)
    assert _segments(m.trailing_edge) == _segments(wm.trailing_edge)
    with pytest.raises(
        MeshError, match=r"trailing edge \(vertex \d+, vertex \d+\) .* is not an edge"
    ):
        read_mesh(tmp_path / "wing.vtk", trailing_edges=[(pairs[0][0], pairs[1][1])])
    with pytest.raises(MeshError, match="no mesh edge lies on the polyline"):
        read_mesh(tmp_path / "wing.vtk", trailing_edges=[np.array([[0.5, 0, 0.3], [0.5, 5, 0.3]])])
    with pytest.raises(MeshError, match="marks no trailing-edge lines"):
        read_mesh(tmp_path / "wing.vtk", trailing_edges="marked")


# ----------------------------------------------------------------------------- refusals
def _sphere_parts(sub=2):
    s = trimesh.creation.icosphere(subdivisions=sub)
    return np.asarray(s.vertices), np.asarray(s.faces)


def _write(path, v, f):
    trimesh.Trimesh(v, f, process=False).export(path)
    return path


def test_non_manifold_is_refused(tmp_path):
    v, f = _sphere_parts()
    # a second sphere sharing one edge's worth of panels: a fin glued into the surface
    f2 = np.vstack([f, f[:1, [1, 0, 2]]])
    v2 = v.copy()
    path = _write(tmp_path / "nm.stl", v2, f2)
    with pytest.raises(
        MeshError,
        match=r"not manifold: \d+ edge\(s\) are shared by more than two panels .*; first: edge "
        r"\(vertex \d+, vertex \d+\) from \(.*\) to \(.*\), panels \d+, \d+, \d+",
    ):
        read_mesh(path)


def test_inverted_and_inconsistent_normals(tmp_path):
    v, f = _sphere_parts()
    inv = _write(tmp_path / "inverted.stl", v, f[:, ::-1])
    with pytest.raises(
        MeshError,
        match=r"normals point inward: 1 of 1 closed shell.*-4\.\d+ m\^3.*fix_normals=True",
    ):
        read_mesh(inv)
    fixed = read_mesh(inv, fix_normals=True)
    assert fixed.volume > 4.0
    g = f.copy()
    g[[5, 17, 40]] = g[[5, 17, 40], ::-1]
    mixed = _write(tmp_path / "mixed.stl", v, g)
    with pytest.raises(
        MeshError,
        match=r"not consistently oriented: \d+ edge\(s\) run the same way.*panels \d+, \d+",
    ):
        read_mesh(mixed)
    fixed = read_mesh(mixed, fix_normals=True)
    np.testing.assert_allclose(fixed.normals, read_mesh(_write(tmp_path / "ok.stl", v, f)).normals)


def test_degenerate_too_many_and_bad_files(tmp_path):
    v, f = _sphere_parts()
    # a zero-area sliver on one edge (its third corner on the edge's midpoint)
    mid = 0.5 * (v[f[0, 0]] + v[f[0, 1]])
    vd = np.vstack([v, mid])
    fd = np.vstack([f, [[f[0, 0], f[0, 1], len(v)]]])
    with pytest.raises(
        MeshError, match=r"1 panel\(s\) have zero area .*first: panel 320 with corners \("
    ):
        read_mesh(_write(tmp_path / "sliver.stl", vd, fd))
    ok = _write(tmp_path / "ok.stl", v, f)
    with pytest.raises(
        MeshError, match=r"320 panels, more than the limit of 100 \(max_panels.*pass max_panels=320"
    ):
        read_mesh(ok, max_panels=100)
    with pytest.raises(
        MeshError, match=r"unsupported mesh format '\.ply'; supported: \.stl, \.obj"
    ):
        read_mesh(tmp_path / "x.ply")
    with pytest.raises(MeshError, match="no such file"):
        read_mesh(tmp_path / "missing.stl")
    (tmp_path / "junk.stl").write_bytes(b"\x00\xff" * 100)
    with pytest.raises(MeshError, match="cannot read .*junk.stl: neither a binary STL"):
        read_mesh(tmp_path / "junk.stl")
    (tmp_path / "junk.msh").write_text("this is not gmsh\n")
    with pytest.raises(MeshError, match=r"cannot read .*junk.msh as gmsh"):
        read_mesh(tmp_path / "junk.msh")
    (tmp_path / "empty.stl").write_text("solid empty\nendsolid empty\n")
    with pytest.raises(MeshError, match="no panels"):
        read_mesh(tmp_path / "empty.stl")
    vn = v.copy()
    vn[7] = np.nan
    _write_ascii_stl(tmp_path / "nan.stl", {"s": (vn, f)})
    with pytest.raises(
        MeshError,
        match=r"vertices have non-finite coordinates; first: vertex \d+ = \(nan, nan, nan\), used by panel",
    ):
        read_mesh(tmp_path / "nan.stl")


# ---------------------------------------------------------------------- winding number
def test_winding_number_sphere_gap_and_overlap():
    sphere = ic.bodies.sphere(1.0, 8, 16)
    k = winding_numbers(sphere, [[0, 0, 0], [0.5, 0.3, -0.2], [2, 0, 0], [0, -3, 1]])
    np.testing.assert_allclose(k, [1, 1, 0, 0], atol=1e-12)
    check_watertight(sphere)
    # a hole: a fraction everywhere
    holed = ic.PanelMesh.from_quads(sphere.vertices, sphere.quads[2:], require_closed=False)
    k = winding_numbers(holed, [[0, 0, 0], [3, 0, 0]])
    assert 0.9 < k[0] < 1 - 1e-3 and 1e-4 < abs(k[1]) < 0.1
    # two overlapping spheres: 2 where both enclose the point
    other = sphere.vertices + [0.8, 0.0, 0.0]
    both = ic.PanelMesh.from_quads(
        np.vstack([sphere.vertices, other]),
        np.vstack([sphere.quads, sphere.quads + len(sphere.vertices)]),
    )
    k = winding_numbers(both, [[0.4, 0, 0], [-0.9, 0, 0], [1.7, 0, 0], [5, 5, 5]])
    np.testing.assert_allclose(k, [2, 1, 1, 0], atol=1e-12)
    with pytest.raises(
        MeshError, match=r"winding number 2 \(should be 0 or 1\) at .*bodies overlap"
    ):
        check_watertight(both, n_points=200)
    # apart, they pass
    apart = ic.PanelMesh.from_quads(
        np.vstack([sphere.vertices, sphere.vertices + [3.0, 0, 0]]),
        np.vstack([sphere.quads, sphere.quads + len(sphere.vertices)]),
    )
    check_watertight(apart, n_points=200)


def test_read_mesh_is_reexported():
    assert ic.geometry.read_mesh is read_mesh


def test_from_quads_messages_locate_the_defect():
    m = ic.bodies.sphere(1.0, 6, 8)
    with pytest.raises(MeshError, match=r"not closed: \d+ open edge\(s\) .* 1 hole\(s\); hole 1: "):
        ic.PanelMesh.from_quads(m.vertices, m.quads[:-3])
    flipped = m.quads.copy()
    flipped[0] = flipped[0, ::-1]
    with pytest.raises(MeshError, match=r"consistently oriented: 3 edge\(s\) .* panels 0, \d+"):
        ic.PanelMesh.from_quads(m.vertices, flipped)
    with pytest.raises(MeshError, match=r"not manifold: .* panels \d+, \d+, \d+"):
        ic.PanelMesh.from_quads(m.vertices, np.vstack([m.quads, m.quads[:1, ::-1]]))
    v = m.vertices.copy()
    v[3] = [0.0, np.inf, 0.0]
    with pytest.raises(
        MeshError, match=r"NaN or inf: 1 vertex/vertices, first: vertex 3 = \(0, inf, 0\)"
    ):
        ic.PanelMesh.from_quads(v, m.quads)


def test_obj_trailing_edge_lines_and_chains(tmp_path):
    wm = wing_mesh(ic.WingSpec.thesis_mesh())
    te = wm.trailing_edge

    def vid(p):
        return int(np.flatnonzero(np.all(wm.vertices == p, axis=1))[0]) + 1

    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in wm.vertices.tolist()]
    lines += ["g wing"] + ["f " + " ".join(str(i + 1) for i in q) for q in wm.quads]
    # one polyline along the whole trailing edge, in its own group
    lines += ["g trailing_edge", "l " + " ".join(str(vid(p)) for p in [*te.start, te.end[-1]])]
    (tmp_path / "wing.obj").write_text("\n".join(lines) + "\n")
    m = read_mesh(tmp_path / "wing.obj")
    assert m.component_names == ("wing",)
    assert _segments(m.trailing_edge) == _segments(te)


def test_chains_split_at_junctions_and_keep_loops():
    from icecore.geometry.meshfile import _chains

    assert _chains([(1, 2), (2, 3), (3, 1)]) == [[1, 2, 3, 1]]
    assert sorted(_chains([(1, 2), (2, 3), (3, 4), (3, 5)])) == [[1, 2, 3], [3, 4], [3, 5]]
    assert _chains([(5, 4), (4, 3)]) == [[3, 4, 5]]
