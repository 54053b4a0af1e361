"""The Aircraft page under AppTest: it opens on the default preset (meshed, not solved),
a small uploaded AircraftSpec solves and shows its 3D Cp and loads per component, and bad
uploads (a holed or garbage mesh, a bad TOML) are messages, never exceptions.  The
presets themselves are not solved here (~6,000 panels, a minute on a busy 2-core CI
machine); the small aircraft is 272 panels."""

from __future__ import annotations

import json

import pytest

import icecore as ic
from icecore.specs import AircraftSpec, FuselageSpec, ReferenceSpec, SurfaceSpec, dumps_toml

PAGE = "pages/7_aircraft.py"

CUBE = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
CUBE_FACES = [
    (0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4),
    (1, 2, 6), (1, 6, 5), (2, 3, 7), (2, 7, 6), (3, 0, 4), (3, 4, 7),
]  # fmt: skip


def small_aircraft() -> AircraftSpec:
    return AircraftSpec(
        name="tiny wing-body",
        components=[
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
        ],
        reference=ReferenceSpec(area=10.0, chord=1.0, span=10.0),
    )


def ascii_stl(faces) -> bytes:
    out = ["solid cube"]
    for f in faces:
        out += ["facet normal 0 0 0", " outer loop"]
        out += [f"  vertex {CUBE[i][0]} {CUBE[i][1]} {CUBE[i][2]}" for i in f]
        out += [" endloop", "endfacet"]
    return ("\n".join(out + ["endsolid cube"]) + "\n").encode()


def ok(at) -> None:
    assert not at.exception, [e.value for e in at.exception]
    bugs = [e.value for e in at.error if e.value.startswith("Something went wrong")]
    assert not bugs, bugs


def errors(at) -> list[str]:
    return [e.value for e in at.error]


def figures(at) -> list[dict]:
    return [json.loads(c.proto.spec) for c in at.get("plotly_chart")]


def uploader(at, key: str):
    found = [u for u in at.get("file_uploader") if getattr(u, "key", None) == key]
    assert found, f"no file uploader {key!r}"
    return found[0]


@pytest.fixture
def page(app):
    def make():
        at = app()
        at.switch_page(PAGE).run()
        ok(at)
        return at

    return make


def test_opens_on_the_default_preset(page):
    at = page()
    assert at.radio(key="ac_source").value == "Preset"
    assert at.selectbox(key="ac_preset").value.startswith("Aft-engine jet")
    caps = " ".join(c.value for c in at.caption)
    assert "panels" in caps and "fuselage" in caps and "nacelle_r" in caps
    assert "Projected" in caps  # the solve's cost is shown before anyone presses Solve
    assert any("Press **Solve**" in i.value for i in at.info)
    assert not figures(at)  # nothing is solved on opening the page


def test_small_uploaded_spec_solves(page):
    at = page()
    at.radio(key="ac_source").set_value("Spec file (TOML)").run()
    ok(at)
    spec = small_aircraft()
    uploader(at, "ac_spec_upload").upload(
        "tiny.toml", dumps_toml(spec).encode(), "application/toml"
    )
    at.run()
    ok(at)
    assert not errors(at)
    at.button(key="btn_ac_solve").click().run()
    ok(at)
    figs = figures(at)
    assert len(figs) == 2
    cp = figs[0]
    assert cp["layout"]["title"]["text"].startswith("Cp on 2 of 2 components")
    assert [t["name"] for t in cp["data"] if t["type"] == "mesh3d"] == ["wing", "fuselage"]
    assert figs[1]["layout"]["title"]["text"].startswith("Loads per component")
    table = at.dataframe[0].value
    assert list(table.index) == ["wing", "fuselage", "total"]
    assert {"CL", "CD", "CY", "CM", "panels"} <= set(table.columns)
    labels = [m.label for m in at.metric]
    assert labels[:2] == ["CL (Kutta–Joukowski)", "CDi (Trefftz plane)"]
    sol = ic.solve_flow(spec, ic.FlowSpec())
    assert at.metric[0].value == f"{sol.cl_kutta_joukowski:.4f}"
    # a rerun (e.g. a widget change) still shows the solution, from the cache
    at.multiselect(key=at.multiselect[0].key).set_value(["wing"]).run()
    ok(at)
    cp = figures(at)[0]
    assert [t["name"] for t in cp["data"] if t["type"] == "mesh3d"] == ["wing"]
    # another angle of attack combines from the geometry's solved basis: no solve
    at.number_input(key="in_flow_aoa_deg").set_value(8.0).run()
    ok(at)
    caps = " ".join(c.value for c in at.caption)
    assert "Solved on this server at another flow" in caps and "Projected" not in caps
    at.button(key="btn_ac_solve").click().run()
    ok(at)
    at8 = ic.solve_flow(spec, ic.FlowSpec(aoa_deg=8.0))
    assert at.metric[0].value == f"{at8.cl_kutta_joukowski:.4f}" != f"{sol.cl_kutta_joukowski:.4f}"


BAD_MESHES = [
    ("holed.stl", ascii_stl(CUBE_FACES[:-2]), "mesh is not closed"),
    ("garbage.stl", b"\x00\x01garbage, not a mesh", "an ASCII STL must start with 'solid'"),
]
BAD_SPECS = [
    (b"[AircraftSpec]\ncomponents = []\n", "AircraftSpec.components"),
    (b"[AircraftSpec\n", "not valid TOML"),
    (dumps_toml(ic.WingSpec()).encode(), "needs an [AircraftSpec] table"),
]


def test_bad_mesh_upload_is_a_message(page):
    at = page()
    at.radio(key="ac_source").set_value("Mesh file").run()
    ok(at)
    for name, content, message in BAD_MESHES:
        uploader(at, "ac_mesh_upload").upload(name, content, "application/octet-stream")
        at.run()
        ok(at)
        assert any(m.startswith(name) and message in m for m in errors(at)), errors(at)
        assert not figures(at)


def test_bad_spec_upload_is_a_message(page):
    at = page()
    at.radio(key="ac_source").set_value("Spec file (TOML)").run()
    for content, message in BAD_SPECS:
        uploader(at, "ac_spec_upload").upload("bad.toml", content, "application/toml")
        at.run()
        ok(at)
        assert any(m.startswith("bad.toml: ") and message in m for m in errors(at)), errors(at)
        assert not figures(at)


def test_solve_over_the_run_budget_is_not_started(page, monkeypatch):
    monkeypatch.delenv("ICECORE_SINGLE_USER", raising=False)
    monkeypatch.setenv("ICECORE_RUN_BUDGET_S", "0.001")
    at = page()
    at.radio(key="ac_source").set_value("Spec file (TOML)").run()
    spec = small_aircraft().replace(name="over budget")
    uploader(at, "ac_spec_upload").upload("tiny.toml", dumps_toml(spec).encode(), "text/plain")
    at.run()
    ok(at)
    at.button(key="btn_ac_solve").click().run()
    ok(at)
    assert any(w.value.startswith("**Not started") for w in at.warning)
    assert any("ic.solve_flow(ac, flow)" in c.value for c in at.code)
    assert not figures(at)


def test_uploaded_closed_mesh_solves(page):
    at = page()
    at.radio(key="ac_source").set_value("Mesh file").run()
    uploader(at, "ac_mesh_upload").upload("cube.stl", ascii_stl(CUBE_FACES), "model/stl")
    at.run()
    ok(at)
    assert not errors(at)
    assert any("12 panels, 1 component (cube)" in c.value for c in at.caption)
    at.button(key="btn_ac_solve").click().run()
    ok(at)
    cp = figures(at)[0]
    assert [t["name"] for t in cp["data"] if t["type"] == "mesh3d"] == ["cube"]
    assert list(at.dataframe[0].value.index) == ["cube", "total"]
