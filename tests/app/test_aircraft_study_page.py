"""An ice study past a small uploaded aircraft on the Aircraft page under AppTest: it runs
through the flow the page solved, shows the ingestion table with 95 % intervals, the
outcomes per component and the 3D hit map, and is then on the Footprint and Statistics
pages.  The aircraft is the unit tests' small one (~580 panels) and the study 4 pieces."""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd
from test_aircraft_page import PAGE, figures, ok, uploader

from icecore.specs import dumps_toml

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "unit"))
from test_aircraft_study import small_aircraft  # noqa: E402


def test_aircraft_study_runs_and_reaches_the_footprint_and_statistics_pages(app):
    at = app()
    at.switch_page(PAGE).run()
    at.radio(key="ac_source").set_value("Spec file (TOML)").run()
    uploader(at, "ac_spec_upload").upload(
        "small.toml", dumps_toml(small_aircraft()).encode(), "application/toml"
    )
    at.run()
    ok(at)
    at.button(key="btn_ac_solve").click().run()
    ok(at)
    # the study form: the lifting surfaces to shed from, a station or a line
    assert at.selectbox(key="ac_st_surface").options == ["wing"]
    at.radio(key="ac_st_how").set_value("Shed line").run()
    at.selectbox(key="ac_st_dist").set_value("normal")
    at.number_input(key="ac_st_y0").set_value(2.5)
    at.number_input(key="ac_st_y1").set_value(3.5)
    at.number_input(key="ac_st_n").set_value(4)
    at.selectbox(key="ac_st_model").set_value("exact")  # no fast-field table to build
    at.number_input(key="ac_st_tend").set_value(0.2).run()
    ok(at)
    assert at.number_input(key="ac_st_plane").value == 3.0  # the fan face, 0.5 m in
    at.button(key="btn_ac_study").click().run()
    ok(at)
    tables = [t.value for t in at.dataframe]
    ing = next(t for t in tables if "engine" in t.columns)  # ingestion per engine
    assert list(ing["engine"]) == ["nacelle"] and (ing["n"] == 4).all()
    assert ((ing["low"] <= ing["p"]) & (ing["p"] <= ing["high"])).all()
    out = next(t for t in tables if "outcome" in t.columns and "low" in t.columns)
    assert {"crossed", "struck", "ingested"} <= set(out["outcome"])
    assert int(out[out["component"] == "all"]["k"].sum()) == 4
    titles = [f["layout"]["title"]["text"] for f in figures(at)]
    assert any("ingested of 4 pieces" in t for t in titles), titles  # the hit map
    at.radio(key="ac_hit_colour").set_value("count").run()
    ok(at)

    # the same study on the Footprint and Statistics pages (from the cache)
    at.switch_page("pages/3_footprint.py").run()
    ok(at)
    at.radio(key="study_pick_footprint").set_value("Aircraft (Aircraft page)").run()
    ok(at)
    assert any("aircraft 'small test aircraft'" in c.value for c in at.caption)
    assert [m.label for m in at.metric][2:4] == ["Struck", "Ingested / time-out"]
    table = at.dataframe[-1].value
    assert len(table) == 4 and (table["source"] == "wing").all()
    assert table["shed_station"].between(2.5, 3.5).all()
    at.switch_page("pages/4_statistics.py").run()
    ok(at)
    at.radio(key="study_pick_statistics").set_value("Aircraft (Aircraft page)").run()
    ok(at)
    assert any("aircraft 'small test aircraft'" in c.value for c in at.caption)


def test_caches_and_cost_key_on_the_whole_aircraft():
    """The flow cache keys an aircraft study on the aircraft (not the default wing it
    carries), and the cost projection counts the aircraft's panels."""
    import icecore as ic
    from icecore.specs import AircraftSpec
    from icecore.ui.serve import CostModel, aircraft_panels
    from pages import _cache as cache

    jet, body = AircraftSpec.aft_engine_jet(), AircraftSpec.thesis_wing_body()
    assert abs(aircraft_panels(jet) / 9432 - 1) < 0.05  # the united meshes' counts
    # the estimate does not know how much of a wing the body swallows: 12 strips a side
    # of the wing-body's 5 m wing, of which the body holds one, 11 % high
    assert abs(aircraft_panels(body) / 7454 - 1) < 0.2
    a = ic.StudySpec(aircraft=small_aircraft(), velocity_model="exact")
    b = ic.StudySpec(
        aircraft=jet, velocity_model="exact", plane_x=12.3, shed=ic.ShedSpec(span_y=2.0)
    )
    assert cache.flow_key_of(a)[0] == dumps_toml(a.aircraft) != cache.flow_key_of(b)[0]
    assert cache.flow_key_of(ic.StudySpec())[0] == dumps_toml(ic.WingSpec())
    cost = CostModel()
    assert cost.flow_s(a) < cost.flow_s(b) < cost.flow_s(ic.StudySpec(wing=ic.WingSpec(n_span=200)))


def test_after_solve_the_default_study_along_the_whole_edge_runs_with_its_risk_map(app):
    """Nothing changed in the form after **Solve**: the study along the whole leading edge
    is projected without a panel solve, is under the cap, runs, and shows the risk map
    against station and the leading edge coloured by risk in 3D."""
    import icecore as ic
    from icecore.specs import StudySpec, loads_toml
    from pages import _aircraft_study as ac_study

    ac = small_aircraft()
    at = app()
    at.switch_page(PAGE).run()
    at.radio(key="ac_source").set_value("Spec file (TOML)").run()
    uploader(at, "ac_spec_upload").upload("small.toml", dumps_toml(ac).encode(), "application/toml")
    at.run()
    at.button(key="btn_ac_solve").click().run()
    ok(at)
    assert at.radio(key="ac_st_how").value == "Shed line"
    assert at.number_input(key="ac_st_n").value == ac_study.DEFAULT_N
    lo, hi = ac_study.whole_edge(ac, "wing")
    assert 0.0 < lo < 1.0 and hi == ac.component("wing").wing.span  # root outside the body
    line = next(c.value for c in at.caption if c.value.startswith("Releases 1,000 pieces"))
    assert "with its new fast-field table" in line and "new flow" not in line, line
    at.button(key="btn_ac_study").click().run()
    ok(at)
    assert not [w.value for w in at.warning if "Not started" in w.value]
    spec = loads_toml(at.session_state[ac_study.LAST], StudySpec)
    assert spec == ac_study.page_default(ac, StudySpec())
    # the page's study is the library's: the same footprints, to the bit (its flow is
    # solved as run_study solves it, so both fly one fast field)
    from pages import _cache as cache

    page = cache.cached_study(spec).footprints
    lib = ic.run_study(spec).footprints
    cols = ["outcome", "component", "y", "z", "t", "impact_energy", "shed_station"]
    pd.testing.assert_frame_equal(page[cols], lib[cols], check_exact=True)
    titles = [f["layout"]["title"]["text"] for f in figures(at)]
    assert any(t.startswith("Risk along the leading edge of wing") for t in titles), titles
    assert any(t.startswith("Shed line coloured by P(ingested)") for t in titles), titles
    # another quantity on the 3D edge, and other bins
    pairs = at.selectbox(key="ac_edge_pair").options
    struck = next(p for p in pairs if p.startswith("struck: wing"))
    at.selectbox(key="ac_edge_pair").set_value(struck).run()
    ok(at)
    at.number_input(key="ac_risk_bins").set_value(5).run()
    ok(at)
    titles = [f["layout"]["title"]["text"] for f in figures(at)]
    assert any("P(struck: wing): 5 bins, 1,000 pieces" in t for t in titles), titles


def test_the_jets_default_study_after_solve_is_projected_under_the_default_cap():
    """On a fresh server (the priors), the Aircraft page's default preset: its Solve is
    under the default run cap, and so is its default study after Solve, which has no
    panel solve in it."""
    from icecore.specs import AircraftSpec, StudySpec
    from icecore.ui.serve import DEFAULT_RUN_BUDGET_S, CostModel, aircraft_panels
    from pages import _aircraft_study as ac_study

    jet = AircraftSpec.aft_engine_jet()
    spec = ac_study.page_default(jet, StudySpec())
    # Solve itself is under the cap too (its own projection, from the panels)
    solve = CostModel().panel_solve_s(aircraft_panels(jet), spec.flow)
    assert solve < DEFAULT_RUN_BUDGET_S
    proj = CostModel().study(spec, new_flow=False, new_field=True)
    assert proj.flow_s == 0.0 and proj.field_s > 0 and proj.fill_s > 0
    assert not proj.over(DEFAULT_RUN_BUDGET_S), proj.describe()
    # the solve itself is what Solve projected, not part of this
    assert CostModel().study(spec).total_s > proj.total_s
