"""The whole-aircraft figures: Cp on every component (one trace each, one colour axis) and
the loads per component, on a tiny wing-body and a tiny wing-body-nacelle."""

from __future__ import annotations

import numpy as np
import pytest

import icecore as ic
from icecore import plots
from icecore.specs import AircraftSpec, FuselageSpec, NacelleSpec, ReferenceSpec, SurfaceSpec


def tiny_aircraft(nacelle: bool = False) -> AircraftSpec:
    comps = [
        SurfaceSpec(name="wing", wing=ic.WingSpec(n_chord=16, n_span=2, mirror=True)),
        FuselageSpec(
            position=(-2.0, 0.0, 0.0),
            length=5.0,
            width=0.6,
            height=0.6,
            nose_length=1.0,
            tail_length=2.0,
            n_axial=12,
            n_around=8,
        ),
    ]
    if nacelle:
        comps.append(
            NacelleSpec(
                position=(0.5, 0.0, 1.5), length=1.0, highlight_radius=0.2, max_radius=0.25,
                fan_radius=0.18, exit_radius=0.18, fan_depth=0.2, n_meridian=12, n_around=8,
            )
        )  # fmt: skip
    return AircraftSpec(
        name="tiny", components=comps, reference=ReferenceSpec(area=10.0, chord=1.0, span=10.0)
    )


@pytest.fixture(scope="module")
def sol():
    return ic.solve_flow(tiny_aircraft(), ic.FlowSpec())


@pytest.fixture(scope="module")
def sol_nacelle():
    return ic.solve_flow(tiny_aircraft(nacelle=True), ic.FlowSpec())


def _meshes(fig):
    return [t for t in fig.data if t.type == "mesh3d"]


def test_one_trace_per_component_on_one_colour_axis(sol):
    fig = plots.aircraft_cp_figure(sol)
    traces = _meshes(fig)
    assert [t.name for t in traces] == ["wing", "fuselage"]
    assert {t.coloraxis for t in traces} == {"coloraxis"}
    assert all(t.showlegend for t in traces)
    ca = fig.layout.coloraxis
    assert ca.colorbar.title.text == "Cp"
    assert ca.cmin < 0 < ca.cmax
    white = [pos for pos, c in ca.colorscale if c == "rgb(247,247,247)"]
    assert white == [pytest.approx(-ca.cmin / (ca.cmax - ca.cmin))]  # white at Cp = 0
    # every panel drawn once: its Cp on its one or two triangles
    n_cells = sum(len(t.i) for t in traces)
    tri_panels = int(sum(np.any(q == np.roll(q, 1)) for q in np.asarray(sol.mesh.quads)))
    assert n_cells == 2 * sol.mesh.n_panels - tri_panels
    wing = traces[0]
    sel = np.asarray(sol.mesh.component) == 0
    assert set(np.round(wing.intensity, 12)) == set(np.round(sol.cp[sel], 12))
    assert "wing" in wing.hovertemplate and "Cp" in wing.hovertemplate


def test_equal_aspect(sol):
    scene = plots.aircraft_cp_figure(sol).layout.scene
    assert scene.aspectmode == "manual"
    spans = [np.diff(getattr(scene, a).range)[0] for a in ("xaxis", "yaxis", "zaxis")]
    ratio = [scene.aspectratio.x, scene.aspectratio.y, scene.aspectratio.z]
    np.testing.assert_allclose(np.array(spans) / max(spans), ratio, rtol=1e-9)


def test_component_subset_and_unknown(sol):
    fig = plots.aircraft_cp_figure(sol, components=["fuselage"], edges=True)
    assert [t.name for t in _meshes(fig)] == ["fuselage"]
    assert any(t.type == "scatter3d" for t in fig.data)
    with pytest.raises(ValueError, match="unknown component.*'tail'.*wing"):
        plots.aircraft_cp_figure(sol, components=["tail"])


def test_nacelle_faces_are_their_own_trace(sol_nacelle):
    fig = plots.aircraft_cp_figure(sol_nacelle)
    names = [t.name for t in _meshes(fig)]
    assert "nacelle" in names and "nacelle: inlet/exhaust faces" in names
    group = {t.name: t.legendgroup for t in _meshes(fig)}
    assert group["nacelle: inlet/exhaust faces"] == "nacelle"


def test_component_loads_figure(sol):
    loads = sol.component_loads()
    fig = plots.component_loads_figure(loads)
    assert [t.name for t in fig.data] == ["CL", "CD", "CM"]
    assert list(fig.data[0].x) == ["wing", "fuselage"]
    np.testing.assert_allclose(fig.data[0].y, loads.loc[["wing", "fuselage"], "CL"])
    assert "total" in fig.layout.title.text
    with pytest.raises(ValueError, match="no column"):
        plots.component_loads_figure(loads, coefficients=("CZ",))
