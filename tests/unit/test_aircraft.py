"""The aircraft's specs, its component meshes and their union into one watertight surface."""

import math

import numpy as np
import pytest

import icecore as ic
from icecore.flow.kernels.velocity import solid_angle_sum
from icecore.geometry.aircraft import aircraft_mesh, component_meshes, unite
from icecore.geometry.components import nacelle_mesh, surface_mesh
from icecore.specs import (
    AircraftSpec,
    FuselageSpec,
    NacelleSpec,
    SpecError,
    SurfaceSpec,
    dumps_toml,
    loads_toml,
)

SMALL_WING = ic.WingSpec(n_chord=24, n_span=4, mirror=True)


def mirrored_wing_body() -> AircraftSpec:
    """A mirrored wing on a longer fuselage (not the shared ``small_wing_body`` fixture)."""
    return AircraftSpec(
        components=[
            SurfaceSpec(name="wing", wing=SMALL_WING, position=(0.0, 0.0, -0.1)),
            FuselageSpec(
                position=(-3.0, 0.0, 0.0),
                length=10.0,
                width=1.2,
                height=1.2,
                nose_length=1.5,
                tail_length=4.0,
                n_axial=24,
                n_around=16,
            ),
        ]
    )


@pytest.mark.parametrize("preset", ["aft_engine_jet", "thesis_wing_body"])
def test_presets_round_trip_through_toml(preset):
    spec = getattr(AircraftSpec, preset)()
    assert loads_toml(dumps_toml(spec)) == spec
    assert len(set(spec.component_names)) == len(spec.component_names)


def test_bad_components_name_the_field():
    with pytest.raises(SpecError, match=r"NacelleSpec.highlight_radius = 0.3: must lie between"):
        NacelleSpec(highlight_radius=0.3, fan_radius=0.4)
    with pytest.raises(SpecError, match=r"FuselageSpec.nose_length \+ tail_length"):
        FuselageSpec(length=5.0, nose_length=3.0, tail_length=3.0)
    with pytest.raises(SpecError, match=r"AircraftSpec.components .*names must be unique"):
        AircraftSpec(components=[FuselageSpec(), FuselageSpec()])
    with pytest.raises(SpecError, match=r"SurfaceSpec.roll_deg = 200.0: must be <= 180"):
        SurfaceSpec(roll_deg=200.0)


def test_roll_puts_a_fin_span_up_and_incidence_lowers_the_trailing_edge():
    fin = surface_mesh(
        SurfaceSpec(wing=ic.WingSpec(n_chord=16, n_span=2), roll_deg=90.0, position=(1, 0, 2))
    )
    te = fin.trailing_edge
    # span along +z from the root at z = 2, the root leading edge at x = 1
    assert np.allclose(te.start[0], (2.0, 0.0, 2.0), atol=1e-12)
    assert te.end[-1][2] == pytest.approx(2.0 + 5.0)
    tail = surface_mesh(SurfaceSpec(wing=ic.WingSpec(n_chord=16, n_span=2), incidence_deg=10.0))
    # nose-up: the root trailing edge (chord 1 m behind the leading edge) goes down
    assert tail.trailing_edge.start[0][2] == pytest.approx(-math.sin(math.radians(10.0)))
    assert tail.trailing_edge.start[0][0] == pytest.approx(math.cos(math.radians(10.0)))


def test_mirrored_components_are_images_with_outward_normals():
    spec = AircraftSpec(components=[NacelleSpec(position=(0, 2.0, 0), mirror=True)])
    (n_r, right), (n_l, left) = component_meshes(spec)
    assert (n_r, n_l) == ("nacelle_r", "nacelle_l")
    assert left.volume == pytest.approx(right.volume, rel=1e-12) and left.volume > 0
    assert np.allclose(np.sort(left.centroids[:, 1]), np.sort(-right.centroids[:, 1]))


def test_nacelle_faces_balance_their_flux():
    spec = NacelleSpec(mfr=0.8)
    mesh = nacelle_mesh(spec)
    vn = mesh.info["vn_per_speed"]
    inflow = -np.sum(vn[vn < 0] * mesh.areas[vn < 0])
    outflow = np.sum(vn[vn > 0] * mesh.areas[vn > 0])
    assert inflow == pytest.approx(spec.mfr * spec.highlight_area, rel=1e-12)
    assert outflow == pytest.approx(inflow, rel=1e-12)
    # the inlet face looks upstream, the exhaust face downstream
    assert np.all(mesh.normals[mesh.info["inlet_panels"], 0] < -0.999)
    assert np.all(mesh.normals[mesh.info["exhaust_panels"], 0] > 0.999)


def winding(mesh, points):
    return solid_angle_sum(np.ascontiguousarray(points, dtype=float), mesh.corners)


def test_union_is_watertight_and_nothing_lies_inside_another_body():
    spec = mirrored_wing_body()
    parts = dict(component_meshes(spec))
    mesh = aircraft_mesh(spec)
    assert mesh.closed and mesh.volume > 0
    # winding number 1 just inside every panel, 0 just outside: no gap, no overlap
    h = 1e-3 * np.sqrt(mesh.areas)[:, None]
    inside = winding(mesh, mesh.centroids - h * mesh.normals)
    outside = winding(mesh, mesh.centroids + h * mesh.normals)
    assert np.allclose(inside, 1.0, atol=1e-6) and np.allclose(outside, 0.0, atol=1e-6)
    # a point inside both bodies counts once
    assert winding(mesh, [[0.5, 0.3, -0.1]])[0] == pytest.approx(1.0, abs=1e-9)
    # no panel of one component inside another component's closed body
    for k, name in enumerate(mesh.component_names):
        own = mesh.component == k
        for other, body in parts.items():
            if other != name:
                assert np.all(winding(body, mesh.centroids[own]) < 1e-6), (name, other)
    # the wing's trailing edge starts at the fuselage side (radius 0.6 at z = -0.1)
    te = mesh.trailing_edge
    y_in = np.sqrt(0.6**2 - 0.1**2)
    assert np.min(np.abs(te.start[:, 1])) == pytest.approx(y_in, rel=0.02)
    assert np.all(np.abs(np.concatenate([te.start[:, 1], te.end[:, 1]])) >= y_in * 0.98)
    assert np.all(mesh.component[te.upper] == mesh.component_names.index("wing"))


def test_untouched_panels_keep_their_quads():
    spec = mirrored_wing_body()
    parts = component_meshes(spec)
    mesh = unite(parts)
    tri = np.any(mesh.quads == np.roll(mesh.quads, -1, axis=1), axis=1)
    original_quads = sum(
        int(np.sum(~np.any(m.quads == np.roll(m.quads, -1, axis=1), axis=1))) for _, m in parts
    )
    # only the panels the union cut became triangles
    assert np.sum(~tri) > 0.8 * original_quads


def test_wing_root_starts_whole_at_the_body_side():
    from icecore.geometry.wing import JUNCTION_MARGIN, span_stations

    spec = AircraftSpec.aft_engine_jet()
    wing = next(c for c in spec.components if c.name == "wing")
    mesh = aircraft_mesh(spec)
    on_wing = mesh.component == mesh.component_names.index("wing")
    tri = mesh.quads[:, 2] == mesh.quads[:, 3]
    longest = np.linalg.norm(np.roll(mesh.corners, -1, axis=1) - mesh.corners, axis=2).max(axis=1)
    # the fuselage trims only the narrow strip inboard of the station along its side: the
    # wing's cut triangles are no longer than that strip is wide (a strip's 5 %, 3 cm,
    # where the side's height changes along the chord; 0.47 m before, a whole strip)
    margin = JUNCTION_MARGIN * wing.wing.span / wing.wing.n_span
    assert longest[on_wing & tri].max() < 3 * margin
    # the side's station takes the place of those within a quarter strip of it; the
    # others stay where they were
    half = wing.wing.replace(mirror=False)
    nominal = span_stations(half)
    for side, dropped in ((0.7, 1), (0.3, 0)):
        y = span_stations(half, np.array([side - 0.1, side]))
        assert y[1] == pytest.approx(side + margin)
        assert np.array_equal(y[2:], nominal[1 + dropped :])


def test_a_tip_buried_in_a_nacelle_gets_a_station_beside_it():
    from icecore.geometry.wing import JUNCTION_MARGIN, span_stations

    # the thesis wing-body's pylon runs from inside the fuselage to inside its nacelle:
    # the bodies trim only the narrow strips beyond the stations along their sides
    spec = AircraftSpec.thesis_wing_body()
    pylon = next(c for c in spec.components if c.name == "pylon")
    mesh = aircraft_mesh(spec)
    te = mesh.trailing_edge
    on_pylon = mesh.component[te.upper] == mesh.component_names.index("pylon_r")
    width = np.linalg.norm(te.end - te.start, axis=1)[on_pylon]
    margin = JUNCTION_MARGIN * pylon.wing.span / pylon.wing.n_span
    assert max(width[0], width[-1]) < 2 * margin
    assert len(width) == pylon.wing.n_span + 2
    # the root's wake runs along the tail cone to y = 0, where the other pylon's line
    # meets it: the fuselage panels along the lines are split, and the surface is closed
    root = np.flatnonzero(on_pylon)[0]
    line = next(b for b in te.body_lines if b.strip == root)
    assert abs(line.points[-1, 1]) < 1e-9 and mesh.closed
    # buried at the tip alone, the stations inboard stay where they were
    wing = pylon.wing.replace(span_spacing="uniform")
    nominal = span_stations(wing)
    y = span_stations(wing, None, np.array([2.4, 2.3]))
    assert y[-2] == pytest.approx(2.3 - margin) and y[-1] == nominal[-1]
    assert np.array_equal(y[:-2], nominal[nominal < 2.3 - margin - 0.25 * nominal[1]])
    # buried at both ends, the strips fill the span between the two bodies' sides, spaced
    # as the spec says (cosine here), whatever the bodies' positions
    for root_side in (0.3, 0.45):
        y = span_stations(pylon.wing, np.array([root_side - 0.1, root_side]), np.array([2.4, 2.3]))
        lo, hi = root_side + margin, 2.3 - margin
        s = 0.5 * (1 - np.cos(np.pi * np.linspace(0, 1, pylon.wing.n_span + 1)))
        assert y[0] == 0.0 and y[-1] == pylon.wing.span
        assert np.allclose(y[1:-1], lo + (hi - lo) * s, rtol=0, atol=1e-12)


def test_a_short_pylons_root_is_where_it_leaves_the_fuselage_and_its_tip_the_nacelle():
    from icecore.geometry.aircraft import buried_ends
    from icecore.geometry.components import fuselage_mesh

    # the jet's pylon enters its nacelle within the inner half of its span: the root is
    # told from the tip by which way each node's line crosses the body, not by the half
    spec = AircraftSpec.aft_engine_jet()
    pylon = next(c for c in spec.components if c.name == "pylon")
    fuselage = next(c for c in spec.components if isinstance(c, FuselageSpec))
    nacelle = next(c for c in spec.components if isinstance(c, NacelleSpec))
    others = [fuselage_mesh(fuselage), nacelle_mesh(nacelle)]
    root, tip = buried_ends(pylon, surface_mesh(pylon), others)
    # the fuselage's side and the nacelle's, from the bodies' own radii along the chord
    gap = nacelle.position[1] - nacelle.max_radius - pylon.position[1]
    assert root.max() < 0.5 * fuselage.width - pylon.position[1] + 0.01
    assert tip.min() > gap - 0.01 and tip.max() < pylon.wing.span


def test_the_jets_fin_ends_inside_its_tailplane():
    from icecore.geometry.aircraft import buried_ends
    from icecore.geometry.components import fuselage_mesh

    # a T-tail: every chordwise node's line of the fin ends inside the tailplane, within
    # the tailplane's thickness below the fin's tip (2.55-2.70 m above the axis where the
    # fin meets it); the fin's tip strip is then the narrow one beyond its station
    spec = AircraftSpec.aft_engine_jet()
    fin = next(c for c in spec.components if c.name == "fin")
    htail = next(c for c in spec.components if c.name == "htail")
    fuselage = next(c for c in spec.components if isinstance(c, FuselageSpec))
    root, tip = buried_ends(fin, surface_mesh(fin), [fuselage_mesh(fuselage), surface_mesh(htail)])
    assert root is not None and tip is not None
    tip_z = fin.position[2] + tip
    assert tip_z.min() > 2.5 and tip_z.max() < fin.position[2] + fin.wing.span
    mesh = aircraft_mesh(spec)
    te = mesh.trailing_edge
    on_fin = mesh.component[te.upper] == mesh.component_names.index("fin")
    width = np.linalg.norm(te.end - te.start, axis=1)[on_fin]
    strip = fin.wing.span / fin.wing.n_span
    assert width[-1] < 0.1 * strip and width[1:-1].min() > 0.5 * strip


def test_a_trimmed_quads_two_triangles_merge_back_when_convex():
    from icecore.geometry.aircraft import _pair_quad

    # a unit quad cut short at x = 0.3 on one side and 0.6 on the other: the boolean's two
    # triangles (counter-clockwise about +z) share the diagonal 1-3
    verts = np.array([[0.0, 0, 0], [0.3, 0, 0], [0.6, 1, 0], [0.0, 1, 0]])
    quad = _pair_quad(np.array([[0, 1, 3], [1, 2, 3]]), verts)
    corners = verts[quad]
    turn = np.cross(np.roll(corners, -1, axis=0) - corners, np.roll(corners, -2, axis=0) - corners)
    assert sorted(quad.tolist()) == [0, 1, 2, 3] and np.all(turn[:, 2] > 0)
    # two triangles whose union has a reflex corner stay triangles
    dart = np.array([[0.0, 0, 0], [1.0, 0, 0], [0.2, 0.2, 0], [0.0, 1, 0]])
    assert _pair_quad(np.array([[0, 1, 2], [0, 2, 3]]), dart) is None


def _area_ratio_on_bodies(spec):
    """The union's mesh, each panel's area over its edge neighbours' mean area, and which
    panels are a body's (no lifting surface, no nacelle face): those the cleaning treats."""
    mesh = aircraft_mesh(spec)
    nb = mesh.neighbours
    ratio = np.array(
        [mesh.areas[p] / np.mean(mesh.areas[nb[p][nb[p] >= 0]]) for p in range(mesh.n_panels)]
    )
    kinds = {c.name: isinstance(c, SurfaceSpec) for c in spec.components}
    lifting = [kinds.get(n, kinds.get(n[:-2])) for n in mesh.component_names]
    on_body = ~np.array(lifting, dtype=bool)[mesh.component]
    on_body &= np.asarray(mesh.info.get("face", np.zeros(mesh.n_panels))) == 0
    return mesh, ratio, on_body


def test_union_has_no_slivers(small_wing_body):
    # the union's ears along the wing-fuselage curve (three consecutive curve points, a
    # hundredth of their neighbours' area) are flipped into fans (icecore.geometry.clean)
    mesh, ratio, on_body = _area_ratio_on_bodies(small_wing_body)
    assert mesh.closed and mesh.volume > 0
    assert ratio.min() >= 0.01  # 0.009 before the cleaning
    assert ratio[on_body].min() >= 0.05  # 0.009 before, 3 body panels below 5 %


def test_cleaned_union_is_watertight_and_mirror_symmetric():
    from scipy.spatial import cKDTree

    mesh, ratio, on_body = _area_ratio_on_bodies(AircraftSpec.aft_engine_jet())
    assert mesh.closed and mesh.volume > 0
    # what the flips cannot mend (a short edge on the intersection curve, whose vertices
    # stay) is merged into a quad: no body panel is below 1/200 of its neighbours' mean
    # area (measured 0.0093; 210 below 1/100 before the flips, 8 below 1/200 after them)
    assert ratio[on_body].min() >= 0.005
    # cleaned on the half, then mirrored: each panel's mirrored centroid is another
    # panel's, but for 32 fuselage panels under the tail (x > 12) that have no image,
    # cleaned or not (the same 32 before the cleaning: not the cleaning's doing)
    c = mesh.centroids
    extent = float(np.ptp(mesh.vertices, axis=0).max())
    dist, image = cKDTree(c).query(c * (1.0, -1.0, 1.0))
    off = dist <= 1e-9 * extent
    assert np.sum(~off) <= 32 and np.all(c[~off, 0] > 12.0)
    image = image[off]
    assert np.allclose(mesh.areas[image], mesh.areas[off], rtol=1e-9, atol=0.0)
    mirrored = [
        n[:-2] + {"_r": "_l", "_l": "_r"}[n[-2:]] if n[-2:] in ("_r", "_l") else n
        for n in mesh.component_names
    ]
    names = list(mesh.component_names)
    assert np.array_equal(
        np.array([names.index(mirrored[k]) for k in mesh.component[image]]), mesh.component[off]
    )


def test_a_sliver_merges_into_a_convex_quad_and_a_dart_does_not():
    from icecore.geometry.clean import merge_slivers

    # a sliver (area 0.0025) on a short edge A-B beside a triangle of area 0.485: one
    # quad, its corners in the surface's order, the area kept
    verts = np.array([[0.0, 0, 0], [0.005, 0, 0], [0.5, 1, 0], [1.0, 0.05, 0]])
    tris = np.array([[0, 1, 2, 2], [1, 3, 2, 2]])
    ones = np.ones(2, dtype=bool)
    quads, origin, n = merge_slivers(verts, tris, np.array([0, 1]), np.zeros(2, int), ones)
    assert n == 1 and quads.tolist() == [[1, 3, 2, 0]] and origin.tolist() == [1]
    corners = verts[quads[0]]
    area = 0.5 * np.linalg.norm(np.cross(corners[2] - corners[0], corners[3] - corners[1]))
    assert area == pytest.approx(0.0025 + 0.485125)
    # a sliver whose apex lies next to its long edge would make a quad with a reflex
    # corner with either neighbour: left as it is
    verts = np.array([[0.0, 0, 0], [1.0, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.001, 0]])
    fan = np.array([[0, 1, 4, 4], [1, 2, 4, 4], [2, 3, 4, 4], [3, 0, 4, 4]])
    four = np.ones(4, dtype=bool)
    quads, _, n = merge_slivers(verts, fan, np.arange(4), np.zeros(4, int), four)
    assert n == 0 and np.array_equal(quads, fan)


def test_solve_flow_takes_a_list_of_bodies():
    sphere = ic.bodies.sphere(0.5, n_theta=8, n_phi=12)
    wing = ic.WingSpec(n_chord=16, n_span=2)
    moved = ic.PanelMesh.from_quads(
        sphere.vertices + (0.5, 8.0, 0.0), sphere.quads, info={"body": "sphere"}
    )
    sol = ic.solve_flow([wing, moved], ic.FlowSpec())
    assert sol.mesh.component_names == ("wing", "sphere")
    loads = sol.component_loads()
    assert list(loads.index) == ["wing", "sphere", "total"]
    assert loads.loc["total", "CL"] == pytest.approx(loads["CL"].iloc[:2].sum(), rel=1e-12)


def test_a_pointed_tail_keeps_its_last_rings_whole_under_the_wing_line():
    # the wing's root line runs along the tail cone to its apex; its plane pulls body
    # vertices a hair off it onto it, but at 160 axial panels the last ring is 0.4 mm
    # across, and a hair of the body's panel size folded a vertex onto its neighbour: the
    # panels there had two corners 4 microns apart and their Cp ran to -2.5e7
    base = AircraftSpec.thesis_wing_body()
    spec = base.replace(
        components=[
            c.replace(n_axial=160) if isinstance(c, FuselageSpec) else c for c in base.components
        ]
    )
    mesh = aircraft_mesh(spec)
    worst = np.inf
    for p in mesh.panels_of("fuselage"):
        pts = mesh.vertices[list(dict.fromkeys(mesh.quads[p].tolist()))]
        d = np.linalg.norm(pts[:, None] - pts[None], axis=2)
        worst = min(worst, d[np.triu_indices(len(pts), 1)].min() / d.max())
    assert worst > 0.01
