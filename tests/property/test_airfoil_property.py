"""Random and hostile airfoil files and coordinate lists: each one gives a clean unit-chord
contour (and, on a small wing, a finite flow) or raises AirfoilError / MeshError / SpecError."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from icecore_strategies import FAST, FEW, message_ok, naca0012_dat

from icecore.flow.solver import solve_flow
from icecore.geometry import airfoil as af
from icecore.geometry.mesh import MeshError
from icecore.geometry.wing import wing_mesh
from icecore.specs import FlowSpec, SpecError, WingSpec

BASE = naca0012_dat(30)
SEPARATORS = [" ", "  ", "\t", ",", ";", ", "]


def check_contour(foil) -> None:
    x, z = np.asarray(foil.x), np.asarray(foil.z)
    assert np.all(np.isfinite(x)) and np.all(np.isfinite(z))
    assert x[0] == x[-1] and z[0] == z[-1]  # closed at the TE
    assert x.min() >= -0.06 and x.max() <= 1.06 and np.abs(z).max() <= 0.51
    assert foil.area > 0  # counter-clockwise


@st.composite
def perturbed_contours(draw):
    """The NACA 0012 file moved, scaled, rotated, noised, reordered, thinned, duplicated."""
    pts = np.array(BASE, dtype=float)
    if draw(st.booleans()):
        pts = pts[::-1]
    scale = draw(st.sampled_from([1.0, 1000.0, 1e-6, 0.3, -1.0]))
    angle = math.radians(draw(st.floats(-30, 30)))
    c, s = math.cos(angle), math.sin(angle)
    pts = pts @ np.array([[c, s], [-s, c]]) * scale + np.array(
        draw(st.tuples(st.floats(-5, 5), st.floats(-5, 5)))
    )
    noise = draw(st.sampled_from([0.0, 0.0, 0.0, 1e-9, 1e-4, 1e-2, 0.2]))
    if noise:
        rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
        pts = pts + rng.normal(0.0, noise * abs(scale), pts.shape)
    for _ in range(draw(st.sampled_from([0, 0, 0, 1, 2]))):
        k = draw(st.integers(0, len(pts) - 1))
        op = draw(st.sampled_from(["drop", "dup", "swap", "nan", "inf", "far"]))
        if op == "drop":
            pts = np.delete(pts, k, axis=0)
        elif op == "dup":
            pts = np.insert(pts, k, pts[k], axis=0)
        elif op == "swap" and k + 1 < len(pts):
            pts[[k, k + 1]] = pts[[k + 1, k]]
        elif op in ("nan", "inf"):
            pts[k, draw(st.integers(0, 1))] = math.nan if op == "nan" else math.inf
        elif op == "far":
            pts[k] *= 1e6
    if draw(st.integers(0, 7)) == 0:
        pts = pts[: draw(st.integers(0, len(pts)))]
    return pts


def as_dat(pts, sep, header, crlf, fmt):
    lines = ([header] if header is not None else []) + [f"{x:{fmt}}{sep}{z:{fmt}}" for x, z in pts]
    return ("\r\n" if crlf else "\n").join(lines)


@FAST
@given(
    perturbed_contours(),
    st.sampled_from(SEPARATORS),
    st.one_of(st.none(), st.text(max_size=30)),
    st.booleans(),
    st.sampled_from([".6f", ".17g", "e"]),
)
def test_perturbed_dat_files(pts, sep, header, crlf, fmt):
    text = as_dat(pts, sep, header, crlf, fmt)
    try:
        foil = af.parse_dat(text)
    except af.AirfoilError as exc:
        message_ok(exc)
        return
    check_contour(foil)


@FAST
@given(st.text(max_size=400))
def test_random_text_is_not_an_airfoil(text):
    """Random text is refused with a clean message (a parser that accepted it fails here)."""
    with pytest.raises(af.AirfoilError) as err:
        af.parse_dat(text)
    message_ok(err.value)


@FAST
@given(st.binary(max_size=600))
def test_random_dat_files(tmp_path_factory, data):
    p = tmp_path_factory.mktemp("dat") / "upload.dat"
    p.write_bytes(data)
    try:
        foil = af.read_dat(p)
    except af.AirfoilError as exc:
        message_ok(exc)
        assert "upload.dat" in str(exc)  # names the file
        return
    check_contour(foil)


@FAST
@given(
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=40),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=40),
)
def test_random_coordinate_arrays(x, z):
    try:
        foil = af.from_coordinates(x, z)
    except af.AirfoilError as exc:
        message_ok(exc)
        return
    check_contour(foil)


@FEW
@given(
    perturbed_contours(),
    st.sampled_from([4, 6, 8]),
    st.integers(1, 2),
    st.booleans(),
    st.floats(-20, 20),
)
def test_wings_from_hostile_coordinates_solve_or_refuse(pts, n_chord, n_span, mirror, twist):
    """The whole path an uploaded file takes: spec, mesh, panel solve; a tiny wing."""
    try:
        wing = WingSpec(
            coordinates=[tuple(p) for p in pts],
            n_chord=n_chord,
            n_span=n_span,
            mirror=mirror,
            twist_deg=twist,
            span=2.0,
            chord_spacing="cosine",
        )
        mesh = wing_mesh(wing)
        sol = solve_flow(wing, FlowSpec(aoa_deg=4.0))
    except (SpecError, af.AirfoilError, MeshError) as exc:
        message_ok(exc)
        return
    assert mesh.n_panels > 0
    assert np.all(np.isfinite(sol.cp)) and math.isfinite(sol.cl) and math.isfinite(sol.cdi)
    v = sol.velocity(np.array([[-1.0, 0.5, 0.3], [3.0, 1.0, -0.2]]))
    assert np.all(np.isfinite(v))


@pytest.mark.parametrize(
    "name",
    [
        "NACA0000",
        "NACA9999",
        "NACA23112",
        "NACA 0012",
        "NACA001",
        "naca0012",
        "NACA",
        "",
        "\x00",
        "../x",
    ],
)
def test_airfoil_names(name):
    try:
        wing_mesh(WingSpec(airfoil=name, n_chord=6, n_span=1, chord_spacing="cosine"))
    except af.AirfoilError as exc:
        message_ok(exc)


@pytest.mark.parametrize("bad", [[object()] * 12, [1j] * 12, ["a"] * 12, [[1.0, 2.0]] * 12])
def test_from_coordinates_of_non_numbers(bad):
    with pytest.raises(af.AirfoilError):
        af.from_coordinates(bad, [0.0] * 12)
