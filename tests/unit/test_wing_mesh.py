"""Wing and mesh geometry conventions, one by one (README "Frame and geometry conventions")."""

import math

import numpy as np
import pytest

from icecore.geometry import bodies
from icecore.geometry.mesh import MeshError, PanelMesh
from icecore.geometry.wing import wing_mesh
from icecore.specs import SpecError, WingSpec


def _le_te(mesh, spec, j_station):
    """Leading-edge (min x) and trailing-edge nodes of the section at a span station."""
    y = mesh.vertices[:, 1]
    sec = mesh.vertices[np.isclose(y, j_station)]
    return sec[np.argmin(sec[:, 0])], sec[np.argmax(sec[:, 0])]


def test_table32_counts_and_closed():
    spec = WingSpec.thesis_mesh()
    m = wing_mesh(spec)
    assert m.n_panels == 18 * 5 + 2 * 18  # 2 caps of 18 panels (9 per side)
    assert m.closed
    # volume of a 12 % NACA 4-digit section: 0.68088 t c^2 (exact integral), times span;
    # 9 panels per side under-resolve the nose: 3 %
    assert m.volume == pytest.approx(0.68088 * 0.12 * 5.0, rel=0.03)
    assert m.trailing_edge.n_strips == 5


def test_sweep_is_of_the_leading_edge():
    spec = WingSpec.thesis_mesh(sweep_deg=30.0, taper=0.5)
    m = wing_mesh(spec)
    le, te = _le_te(m, spec, spec.span)
    assert le[0] == pytest.approx(spec.span * math.tan(math.radians(30.0)), abs=1e-9)
    assert te[0] - le[0] == pytest.approx(0.5, abs=1e-9)  # tip chord = taper x root chord


def test_dihedral_raises_tip_and_keeps_sections_vertical():
    spec = WingSpec.thesis_mesh(dihedral_deg=10.0)
    m = wing_mesh(spec)
    le, te = _le_te(m, spec, spec.span)
    dz = spec.span * math.tan(math.radians(10.0))
    assert le[2] == pytest.approx(dz, abs=1e-9) and te[2] == pytest.approx(dz, abs=1e-9)
    # every node of the tip section has y = span exactly (sheared, not rolled)
    assert np.sum(np.isclose(m.vertices[:, 1], spec.span)) >= spec.n_chord


def test_twist_nose_up_about_quarter_chord():
    spec = WingSpec.thesis_mesh(twist_deg=5.0, sweep_deg=20.0, dihedral_deg=5.0)
    m = wing_mesh(spec)
    le, te = _le_te(m, spec, spec.span)
    x_le = spec.span * math.tan(math.radians(20.0))
    z_le = spec.span * math.tan(math.radians(5.0))
    t = math.radians(5.0)
    # LE at -c/4 from the quarter chord, rotated nose-up by 5 deg about the quarter chord
    assert le[2] - z_le == pytest.approx(0.25 * math.sin(t), abs=2e-3)
    assert te[2] - z_le == pytest.approx(-0.75 * math.sin(t), abs=1e-9)
    assert te[0] - x_le == pytest.approx(0.25 + 0.75 * math.cos(t), abs=1e-9)
    # the root is untwisted
    le0, te0 = _le_te(m, spec, 0.0)
    assert te0[2] == pytest.approx(0.0, abs=1e-12)


def test_mirror_adds_image_without_root_cap():
    half = WingSpec.thesis_mesh(n_span=4, close_tips=True)
    full = WingSpec.thesis_mesh(n_span=4, mirror=True)
    mh, mf = wing_mesh(half), wing_mesh(full)
    assert mf.n_panels == 2 * 18 * 4 + 2 * 18
    assert mf.closed
    assert mf.vertices[:, 1].min() == pytest.approx(-5.0) and mf.vertices[
        :, 1
    ].max() == pytest.approx(5.0)
    assert mf.volume == pytest.approx(2 * mh.volume, rel=1e-9)
    assert full.area == pytest.approx(2 * half.area)
    # symmetric about y = 0
    v = mf.vertices
    mirrored = v * np.array([1, -1, 1])
    d = np.min(np.linalg.norm(v[:, None] - mirrored[None], axis=2), axis=1)
    assert d.max() < 1e-9


def test_open_tips_mesh_is_open():
    m = wing_mesh(WingSpec.thesis_mesh(close_tips=False))
    assert not m.closed and m.n_panels == 90


def test_normals_point_outward():
    m = wing_mesh(WingSpec.thesis_mesh(sweep_deg=15, dihedral_deg=5, taper=0.6))
    # offset centroids along their normals: all land outside the body
    from icecore.flow.kernels.velocity import solid_angle_sum

    out = solid_angle_sum(m.centroids + 1e-3 * m.normals, m.corners)
    inside = solid_angle_sum(m.centroids - 1e-3 * m.normals, m.corners)
    assert np.all(out < 0.25) and np.all(inside > 0.75)


@pytest.mark.parametrize(
    "field, value, words",
    [
        ("span", -1.0, "span"),
        ("root_chord", 0.0, "root_chord"),
        ("n_chord", 17, "even"),
        ("n_span", 0, ">= 1"),
        ("sweep_deg", 80.0, "< 80"),
        ("n_chord", 1000, "<= 400"),
        ("taper", 0.0, "taper"),
    ],
)
def test_wingspec_errors_name_the_field(field, value, words):
    with pytest.raises(SpecError, match=field) as err:
        WingSpec(**{field: value})
    assert words in str(err.value)


def test_from_quads_rejects_open_and_inward_meshes():
    m = bodies.sphere(1.0, 6, 8)
    with pytest.raises(MeshError, match="not closed"):
        PanelMesh.from_quads(m.vertices, m.quads[:-3])
    with pytest.raises(MeshError, match="inward"):
        PanelMesh.from_quads(m.vertices, m.quads[:, ::-1])
    flipped = m.quads.copy()
    flipped[0] = flipped[0, ::-1]
    with pytest.raises(MeshError, match="consistently oriented"):
        PanelMesh.from_quads(m.vertices, flipped)
    with pytest.raises(MeshError, match="NaN"):
        PanelMesh.from_quads(np.full((4, 3), np.nan), [[0, 1, 2, 3]])


def test_from_quads_cube_geometry():
    v = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    idx = lambda x, y, z: 4 * x + 2 * y + z  # noqa: E731
    quads = [
        [idx(0, 0, 0), idx(0, 0, 1), idx(0, 1, 1), idx(0, 1, 0)],  # x = 0, normal -x
        [idx(1, 0, 0), idx(1, 1, 0), idx(1, 1, 1), idx(1, 0, 1)],  # x = 1
        [idx(0, 0, 0), idx(1, 0, 0), idx(1, 0, 1), idx(0, 0, 1)],  # y = 0
        [idx(0, 1, 0), idx(0, 1, 1), idx(1, 1, 1), idx(1, 1, 0)],  # y = 1
        [idx(0, 0, 0), idx(0, 1, 0), idx(1, 1, 0), idx(1, 0, 0)],  # z = 0
        [idx(0, 0, 1), idx(1, 0, 1), idx(1, 1, 1), idx(0, 1, 1)],  # z = 1
    ]
    m = PanelMesh.from_quads(v, quads)
    assert m.volume == pytest.approx(1.0)
    np.testing.assert_allclose(m.areas, 1.0)
    np.testing.assert_allclose(np.abs(m.normals).sum(axis=1), 1.0)
    assert np.all(m.neighbours >= 0)
    np.testing.assert_allclose(np.einsum("ij,ij->i", m.normals, m.centroids - 0.5), 0.5)


def test_default_mesh_resolves_the_nose():
    # 112 x 6 "nose" panels: 56 per side, the first ones ~3 mm of arc (a nose radius of
    # 1.6 cm), and the section volume within 0.1 % of the exact integral
    m = wing_mesh(WingSpec())
    assert m.n_panels == 112 * 6 + 2 * 112 and m.closed
    assert m.volume == pytest.approx(0.68088 * 0.12 * 5.0, rel=1e-3)
    sec = m.vertices[np.isclose(m.vertices[:, 1], 0.0)]
    le = np.argmin(sec[:, 0])
    arc = np.linalg.norm(sec - sec[le], axis=1)
    assert 0.0 < np.sort(arc)[1] < 0.004
