"""The Streamlit app under streamlit.testing.v1.AppTest: every page loads with the
defaults, parameters change the spec, bad input gives a message next to its widget (never
an exception), small studies run and their figures appear, uploads are checked."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

import icecore as ic
from icecore.specs import StudySpec, dumps_toml

ROOT = Path(__file__).resolve().parents[2]
PAGES = {
    "wing": "pages/1_wing_flow.py",
    "paths": "pages/2_trajectories.py",
    "footprint": "pages/3_footprint.py",
    "stats": "pages/4_statistics.py",
    "sweep": "pages/5_sweep.py",
}
EXACT = "velocity_model" in StudySpec.model_fields


def ok(at) -> None:
    """No exception element and no "something went wrong" message."""
    assert not at.exception, [e.value for e in at.exception]
    bugs = [e.value for e in at.error if e.value.startswith("Something went wrong")]
    assert not bugs, bugs


def figures(at) -> list[dict]:
    return [json.loads(c.proto.spec) for c in at.get("plotly_chart")]


def titles(at) -> list[str]:
    return [f["layout"].get("title", {}).get("text", "") for f in figures(at)]


def errors(at) -> list[str]:
    return [e.value for e in at.error]


def sidebar_errors(at) -> list[str]:
    return [e.value for e in at.sidebar.error]


def small(at, n: int = 40):
    """Small, quick run settings: n pieces, dt = 5e-4 s, the exact velocity model."""
    at.number_input(key="in_study_n_trajectories").set_value(n)
    at.number_input(key="in_study_dt").set_value(5e-4)
    if EXACT:
        at.selectbox(key="in_study_velocity_model").set_value("exact")
    return at.run()


def test_defaults_are_the_thesis_table_3_2_case(app):
    at = app()
    ok(at)
    assert at.session_state["spec"] == StudySpec()
    assert not sidebar_errors(at)
    # the wing page: the mesh coloured by Cp, the chordwise Cp and the coefficients
    assert len(figures(at)) == 2
    n = ic.WingSpec().n_chord * (
        ic.WingSpec().n_span + 2
    )  # the converged default mesh with its two tip caps
    assert titles(at)[0].startswith(f"Panel mesh, {n} panels, coloured by Cp")
    labels = [m.label for m in at.metric]
    assert labels[:3] == ["CL (pressure)", "CDi (pressure)", "CM (root ¼ chord)"]
    sol = ic.solve_flow(ic.WingSpec(), ic.FlowSpec())
    assert at.metric[0].value == f"{sol.cl:.4f}"


@pytest.mark.parametrize("page", list(PAGES))
def test_every_page_loads_with_defaults(app, page):
    at = app()
    at.switch_page(PAGES[page]).run()
    ok(at)
    assert len(at.sidebar.number_input) >= 15  # the shared sidebar is on every page
    if page == "wing":
        assert len(figures(at)) == 2
    elif page == "paths":
        t = titles(at)
        assert (
            t[0].startswith("Trajectories of 30 pieces (3D)")
            and t[1].startswith("Side view (XZ)")
            and t[2].startswith("Front view (YZ)")
        )
        assert sum(int(m.value) for m in at.metric) == 30
    elif page in ("footprint", "stats"):
        assert [b.label for b in at.button if b.label == "Run study"] == ["Run study"]
        assert any("Run study" in i.value for i in at.info)
    else:
        assert at.button(key="btn_run_sweep").label == "Run sweep"


def test_changing_a_parameter_changes_the_spec_on_every_page(app):
    at = app()
    at.number_input(key="in_flow_aoa_deg").set_value(8.0).run()
    ok(at)
    assert at.session_state["spec"].flow.aoa_deg == 8.0
    assert "AOA 8°" in titles(at)[0]
    at.switch_page(PAGES["footprint"]).run()
    ok(at)
    assert at.session_state["spec"].flow.aoa_deg == 8.0
    assert "AOA 8°" in at.caption[0].value
    at.number_input(key="in_wing_sweep_deg").set_value(30.0).run()
    assert (
        at.session_state["spec"].wing.sweep_deg == 30.0
        and at.session_state["spec"].flow.aoa_deg == 8.0
    )


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("in_wing_span", -1.0, "WingSpec.span = -1.0: must be > 0"),
        ("in_wing_n_chord", 17, "WingSpec.n_chord = 17: must be even"),
        ("in_plate_width", 0.5, "PlateSpec.width = 0.5: must be <= length"),
        ("in_flow_aoa_deg", 45.0, "FlowSpec.aoa_deg = 45.0: must be <= 30"),
        ("in_shed_span_y", 6.0, "StudySpec.shed.span_y = 6.0: must be within the wing"),
        (
            "in_study_plane_x",
            -3.0,
            "StudySpec.plane_x = -3.0: must be downstream of the shed point",
        ),
        ("in_study_n_trajectories", 0, "StudySpec.n_trajectories = 0: must be >= 1"),
    ],
)
def test_bad_input_is_a_message_next_to_its_widget(app, key, value, message):
    at = app()
    at.switch_page(PAGES["footprint"]).run()
    at.number_input(key=key).set_value(value).run()
    ok(at)
    assert at.session_state["spec"] is None
    side = sidebar_errors(at)
    assert any(m.startswith(message) for m in side), side
    # the message sits in the expander that holds the widget, right after it
    exp = [e for e in at.sidebar.expander if any(w.key == key for w in e.number_input)][0]
    assert any(m.value.startswith(message) for m in exp.error)
    assert any("not valid yet" in m for m in errors(at))  # and the page says why it shows nothing
    assert not at.get("plotly_chart")


def test_bad_naca_code_is_a_message(app):
    at = app()
    at.text_input(key="in_naca").set_value("NACA12x").run()
    ok(at)
    assert any("unknown airfoil name 'NACA12x'" in m for m in sidebar_errors(at))
    at.text_input(key="in_naca").set_value("naca 2412").run()
    ok(at)
    assert not sidebar_errors(at) and at.session_state["spec"].wing.airfoil == "naca 2412"
    assert len(figures(at)) == 2


def test_run_a_small_study_footprint_then_statistics(app):
    at = app()
    at.switch_page(PAGES["footprint"]).run()
    small(at)
    at.checkbox(key="in_inlet_on").check().run()
    t0 = time.perf_counter()
    at.button(key="btn_run_footprint").click().run()
    ok(at)
    spec = at.session_state["spec"]
    assert spec.n_trajectories == 40 and spec.inlet == ic.InletSpec()
    t = titles(at)
    assert t[0].startswith("Footprint at x = 6.5 m:") and "of 40 pieces crossed" in t[0]
    assert t[1].startswith("Density P(Y, Z) of ") and len(t) == 2
    # the 3D surface is drawn when asked for
    at.toggle(key="tog_density_surface").set_value(True).run()
    ok(at)
    surface = figures(at)[2]
    assert len(figures(at)) == 3 and surface["data"][0]["type"] == "surface"
    fp = figures(at)[0]
    assert any(tr.get("name", "").startswith("inlet (r = 0.5 m): P = ") for tr in fp["data"])
    assert fp["layout"]["yaxis"]["scaleanchor"] == "x"
    metrics = {m.label: m.value for m in at.metric}
    assert metrics["Pieces"] == "40" and "Ingestion probability" in metrics
    crossed = int(metrics["Crossed the plane"])
    assert 0 < crossed <= 40
    labels = [b.label for b in at.get("download_button")]
    for want in (
        "Footprints (CSV)",
        "Footprints (Parquet)",
        "Study spec (TOML)",
        "Figure (HTML)",
        "Download the study spec (TOML)",
    ):
        assert want in labels, labels
    first = time.perf_counter() - t0

    # the statistics page shows the same (cached) study at once
    t0 = time.perf_counter()
    at.switch_page(PAGES["stats"]).run()
    ok(at)
    t = titles(at)
    assert t[0].startswith("P(Y), KDE and normal fit") and t[1].startswith(
        "P(Z), KDE and binormal fit"
    )
    assert sum(x.startswith("ECDF and fitted CDF") for x in t) == 2
    assert [x for x in t if x.startswith("Convergence")] == [
        "Convergence of the mean of Y",
        "Convergence of the variance of Y",
        "Convergence of the mean of Z",
        "Convergence of the variance of Z",
    ]
    assert at.dataframe  # the fits table
    # back to the footprint page: still there, no new run (from the cache)
    at.switch_page(PAGES["footprint"]).run()
    ok(at)
    assert titles(at)[0].startswith("Footprint at x = 6.5 m:")
    assert time.perf_counter() - t0 < max(5.0, 2 * first)


def test_changed_parameters_mark_results_stale(app):
    at = app()
    at.switch_page(PAGES["footprint"]).run()
    small(at, n=30)
    at.button(key="btn_run_footprint").click().run()
    ok(at)
    assert not at.warning
    at.number_input(key="in_study_seed").set_value(2).run()
    ok(at)
    assert any("previous parameters" in w.value for w in at.warning)
    assert titles(at)[0].startswith("Footprint at x = 6.5 m:")  # the last study is still shown


def test_trajectories_page_with_struck_pieces_dashed(app):
    at = app()
    small(at, n=40)
    at.switch_page(PAGES["paths"]).run()
    at.slider(key="traj_n").set_value(12).run()
    ok(at)
    fig = figures(at)[1]  # XZ view
    lines = [tr for tr in fig["data"] if tr.get("legendgroup") in ("crossed", "struck")]
    assert len([tr for tr in lines if tr.get("mode") == "lines"]) == 12
    struck = [tr for tr in lines if tr["legendgroup"] == "struck" and tr.get("mode") == "lines"]
    assert all(tr["line"]["dash"] == "dash" for tr in struck)
    counts = {m.label: int(m.value) for m in at.metric}
    assert counts["Struck the wing"] == len(struck) and sum(counts.values()) == 12


def test_cl_alpha_curve_on_demand(app):
    at = app()
    at.number_input(key="cla_from").set_value(0.0)
    at.number_input(key="cla_to").set_value(8.0)
    at.number_input(key="cla_step").set_value(4.0)
    at.button(key="btn_cla").click().run()
    ok(at)
    t = titles(at)
    assert t[-1] == "Lift curve"
    fig = figures(at)[-1]
    names = [tr["name"] for tr in fig["data"]]
    assert any(n.startswith("panel method (dCL/dα = ") for n in names) and any(
        n.startswith("lifting line, AR 5") for n in names
    )


def test_sweep_of_two_angles_of_attack(app):
    at = app()
    small(at, n=30)
    at.switch_page(PAGES["sweep"]).run()
    at.text_input(key="sweep_values_aoa_deg").set_value("0, 5").run()
    at.button(key="btn_run_sweep").click().run()
    ok(at)
    t = titles(at)
    assert t[0] == "Footprints at x = 6.5 m, 2 studies"
    fp = figures(at)[0]
    assert [tr["name"].split(":")[0] for tr in fp["data"] if tr.get("mode") == "markers"] == [
        "AOA 0°",
        "AOA 5°",
    ]
    assert t[1].startswith("P(Y), KDE") and t[2].startswith("P(Z), KDE")
    table = at.dataframe[0].value
    assert list(table["case"]) == ["AOA 0°", "AOA 5°"] and list(table["pieces"]) == [30, 30]
    at.text_input(key="sweep_values_aoa_deg").set_value("0, five").run()
    ok(at)
    assert any("'five' is not a number" in m for m in errors(at))


def test_upload_a_dat_airfoil(app):
    at = app()
    at.radio(key="in_airfoil_source").set_value("Uploaded .dat").run()
    ok(at)
    assert any("Upload a .dat file" in m for m in sidebar_errors(at))
    data = (ROOT / "tests" / "data" / "airfoils" / "naca2412_lednicer.dat").read_bytes()
    at.sidebar.get("file_uploader")[0].upload("naca2412_lednicer.dat", data, "text/plain")
    at.run()
    ok(at)
    spec = at.session_state["spec"]
    assert (
        spec is not None and spec.wing.airfoil == "NACA 2412" and spec.wing.coordinates is not None
    )
    assert len(figures(at)) == 2 and titles(at)[0].startswith("Panel mesh")
    assert any("Using **NACA 2412**" in c.value for c in at.sidebar.caption)


@pytest.mark.parametrize(
    "content, message",
    [
        (b"not an airfoil\n1 2 3\n", "line 2"),
        (b"\xff\xfe\x00garbage", "not UTF-8 text"),
        (b"x" * 200_001, "the limit is 200,000 bytes"),
    ],
)
def test_bad_dat_upload_is_a_message(app, content, message):
    at = app()
    at.radio(key="in_airfoil_source").set_value("Uploaded .dat").run()
    at.sidebar.get("file_uploader")[0].upload("bad.dat", content, "text/plain")
    at.run()
    ok(at)
    assert any(message in m for m in sidebar_errors(at)), sidebar_errors(at)
    assert at.session_state["spec"] is None


def test_airfoil_upload_helper_parses_safely():
    from pages import _session as session

    name, coords = session.airfoil_from_upload(
        "x.dat", (ROOT / "tests" / "data" / "airfoils" / "naca0012_open_te_selig.dat").read_bytes()
    )
    assert len(coords) >= 10 and not name.lower().endswith(".dat")
    with pytest.raises(ValueError, match="limit"):
        session.airfoil_from_upload("big.dat", b"0 0\n" * 60_000)


def test_load_a_saved_spec(app):
    at = app()
    spec = StudySpec(
        n_trajectories=123,
        flow={"aoa_deg": 7.5},
        wing={"sweep_deg": 15.0, "dihedral_deg": 3.0},
        seed=9,
    )
    uploaders = [u for u in at.sidebar.get("file_uploader")]
    uploaders[-1].upload("case.toml", dumps_toml(spec).encode(), "application/toml")
    at.run()
    ok(at)
    assert at.session_state["spec"] == spec  # the dihedral (no widget) survives too
    assert at.number_input(key="in_flow_aoa_deg").value == 7.5
    assert at.number_input(key="in_study_n_trajectories").value == 123
    at.sidebar.get("file_uploader")[-1].upload(
        "bad.toml", b"[StudySpec]\nn_trajectories = -4\n", "application/toml"
    )
    at.run()
    ok(at)
    assert any(
        "bad.toml: StudySpec.n_trajectories = -4: must be >= 1" in m for m in sidebar_errors(at)
    )
    assert at.session_state["spec"] == spec  # the bad file changed nothing
    at.button(key="btn_reset").click().run()
    assert at.session_state["spec"] == StudySpec()


def test_query_parameter_sets_the_number_of_trajectories(app):
    at = app({"n": "77"})
    ok(at)
    assert at.session_state["spec"].n_trajectories == 77
    bad = app({"n": "lots"})
    ok(bad)
    assert bad.session_state["spec"].n_trajectories == StudySpec().n_trajectories
    assert any("Ignored the URL parameter n = 'lots'" in w.value for w in bad.sidebar.warning)


def test_ice_piece_shape_picker(app):
    # the Ice piece section picks the shape; each shape shows its own numbers, a bad one
    # is a message next to its widget, and the spec (and its TOML) carries the shape
    at = app()
    assert at.selectbox(key="in_plate_shape").value == "plate"
    at.selectbox(key="in_plate_shape").set_value("chunk").run()
    ok(at)
    spec = at.session_state["spec"]
    assert isinstance(spec.plate, ic.ChunkSpec) and spec.plate == ic.ChunkSpec()
    at.number_input(key="in_piece_chunk_diameter").set_value(0.05).run()
    assert at.session_state["spec"].plate.diameter == 0.05
    at.selectbox(key="in_plate_shape").set_value("rod").run()
    at.number_input(key="in_piece_rod_diameter").set_value(0.5).run()
    assert at.session_state["spec"] is None
    assert any(
        m.startswith("RodSpec.diameter = 0.5: must be <= length") for m in sidebar_errors(at)
    )
    at.number_input(key="in_piece_rod_diameter").set_value(0.01).run()
    at.selectbox(key="in_plate_shape").set_value("disc").run()
    at.number_input(key="in_piece_disc_mass").set_value(0.02).run()
    spec = at.session_state["spec"]
    assert isinstance(spec.plate, ic.DiscSpec) and spec.plate.mass == 0.02
    assert 'shape = "disc"' in ic.specs.dumps_toml(spec)
    at.selectbox(key="in_plate_shape").set_value("plate").run()
    assert at.session_state["spec"] == ic.StudySpec()  # back to the thesis's plate exactly
