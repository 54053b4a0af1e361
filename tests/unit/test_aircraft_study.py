"""Studies on a whole aircraft (issue 17): shed from a surface, one outcome per piece with
its component, strikes on every body, ingestion through an inlet face, risk tables.

The aircraft is small (~580 panels) and the studies tens of pieces: the exact field on a
few hundred panels flies a few pieces a second on a busy 2-core machine.
"""

import math

import numpy as np
import pandas as pd
import pytest
from statsmodels.stats.proportion import proportion_confint

import icecore as ic
from icecore.geometry.components import (
    fuselage_mesh,
    fuselage_surface_point,
    surface_leading_edge,
    surface_mesh,
)
from icecore.montecarlo.runner import (
    COLUMNS,
    IMPACT_COLUMNS,
    LEGACY_COLUMNS,
    flow_for,
    footprint_frame,
    load_study,
)
from icecore.montecarlo.sampling import InitialConditions, sample, shed_point
from icecore.particle.kernels.events import surface_distance
from icecore.particle.trajectory import intake_panels, panel_boxes, simulate_batch
from icecore.specs import (
    AircraftSpec,
    FuselageSpec,
    NacelleSpec,
    SpecError,
    SurfaceSpec,
    dumps_toml,
    loads_toml,
    surface_point,
)
from icecore.stats.risk import risk_tables
from icecore.store import write_parquet


def small_aircraft() -> AircraftSpec:
    """A wing (24 x 5 panels) on a slim fuselage, with a nacelle 2.5 m behind the shed
    station y = 3 m: some pieces strike the wing, some are ingested, some cross."""
    return AircraftSpec.small_wing_body(name="small test aircraft")


AC = small_aircraft()


def study(**kw) -> ic.StudySpec:
    # the exact field: these tests are about outcomes, not the tables (a few pieces do
    # not repay a fast-field set-up; tests/unit/test_aircraft_fast_field.py checks it)
    return ic.StudySpec(**{"aircraft": AC, "n_trajectories": 24, "velocity_model": "exact", **kw})


@pytest.fixture(scope="module")
def sol():
    return flow_for(study())


@pytest.fixture(scope="module")
def res(sol):
    return ic.run_study(study(), progress=False, flow=sol)


# --------------------------------------------------------------------------- specs
def test_aircraft_study_spec_defaults_and_round_trip():
    s = study()
    assert s.shed_surface == (AC.surfaces[0], False)
    assert ic.StudySpec(aircraft=AC).velocity_model == "fast"
    assert loads_toml(dumps_toml(s)) == s
    assert "[StudySpec.aircraft]" in dumps_toml(s)
    # the wing-alone default is untouched: no aircraft and no surface in its TOML
    assert "aircraft" not in dumps_toml(ic.StudySpec()) and "surface" not in dumps_toml(
        ic.StudySpec()
    )


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (
            {"shed": ic.ShedSpec(surface="tail")},
            r"StudySpec.shed.surface = 'tail': must name a lifting surface .*\['wing', 'fuselage'\]",
        ),
        (
            {"shed": ic.ShedSpec(span_y=5.5)},
            r"StudySpec.shed.span_y = 5.5: must be within the surface 'wing'",
        ),
        (
            {"wing": ic.WingSpec(span=4.0)},
            r"StudySpec.wing .*give the wing or an aircraft, not both",
        ),
        ({"plane_x": -1.0}, r"StudySpec.plane_x = -1.0: must be downstream of the shed point"),
        ({"sampling": ic.SamplingSpec(span_jitter=2.5)}, r"StudySpec.sampling.span_jitter = 2.5"),
    ],
)
def test_bad_aircraft_study_names_the_field(kw, match):
    with pytest.raises(SpecError, match=match):
        study(**kw)


def test_wing_alone_study_has_no_surface_to_name():
    with pytest.raises(
        SpecError, match=r"StudySpec.shed.surface = 'wing': places pieces on an aircraft"
    ):
        ic.StudySpec(shed=ic.ShedSpec(surface="wing"))


def test_surface_leading_edge_follows_the_placement():
    """The helper places the wing's leading edge as the surface mesh is placed, and the
    spec's own plane check uses the same placement."""
    s = SurfaceSpec(
        name="tail",
        wing=ic.WingSpec(span=2.0, sweep_deg=30.0, dihedral_deg=5.0, n_chord=24, n_span=4),
        position=(10.0, 0.5, 1.0),
        incidence_deg=-3.0,
        roll_deg=60.0,
        mirror=True,
    )
    m = surface_mesh(s)
    # the root section's most upstream vertex is the root leading edge
    root = m.vertices[np.abs(m.vertices[:, 0] - m.vertices[:, 0].min()) < 1e-9][0]
    np.testing.assert_allclose(surface_leading_edge(s, 0.0), root, atol=1e-12)
    local = (1.5 * math.tan(math.radians(30.0)), 1.5, 1.5 * math.tan(math.radians(5.0)))
    np.testing.assert_allclose(surface_leading_edge(s, 1.5), surface_point(s, local), atol=1e-12)
    np.testing.assert_allclose(
        surface_leading_edge(s, 1.5, image=True), np.array(surface_point(s, local)) * [1, -1, 1]
    )
    ac = AircraftSpec(components=[FuselageSpec(), s])
    right = ic.StudySpec(aircraft=ac, shed=ic.ShedSpec(surface="tail_r", span_y=1.5), plane_x=20.0)
    left = right.replace(shed=ic.ShedSpec(surface="tail_l", span_y=1.5))
    p, q = shed_point(right), shed_point(left)
    np.testing.assert_allclose(p, surface_leading_edge(s, 1.5) - [0.01, 0, 0])
    np.testing.assert_allclose(q, p * [1, -1, 1])


def test_pieces_start_at_the_named_surface():
    s = study(sampling=ic.SamplingSpec(span_jitter=0.2))
    init = sample(s, 0, 8)
    for p in init.position:
        le = surface_leading_edge(AC.surfaces[0], p[1])
        np.testing.assert_allclose(p, le - [0.01, 0.0, 0.0], atol=1e-12)


# --------------------------------------------------------------------------- outcomes
def test_every_piece_has_one_outcome_and_its_component(res, sol):
    f = res.footprints
    assert list(f.columns) == COLUMNS and len(f) == 24
    assert not f.isna().any().any()
    counts = res.outcome_counts()
    assert counts["struck"] > 0 and counts["crossed"] > 0 and sum(counts.values()) == 24
    mesh = sol.mesh
    intake = intake_panels(mesh)
    hit = f["outcome"].isin(["struck", "ingested"]).to_numpy()
    assert (f.loc[~hit, "component"] == "").all() and (f.loc[~hit, "panel"] == -1).all()
    assert (f.loc[~hit, IMPACT_COLUMNS[2:]] == 0.0).all().all()
    for r in f[hit].itertuples():
        assert r.component == mesh.component_names[mesh.component[r.panel]]
        # the strike point is within the contact shell of the component it names
        own = mesh.panels_of(r.component)
        body = np.ascontiguousarray(mesh.corners[own])
        d = surface_distance(r.x, r.y, r.z, body, panel_boxes(body))
        assert d <= res.spec.contact_distance * (1 + 1e-6)
        speed = math.sqrt(r.u**2 + r.v**2 + r.w**2)
        assert r.impact_speed == pytest.approx(speed, rel=1e-12)
        assert r.impact_energy == pytest.approx(0.5 * r.mass * speed**2, rel=1e-12)
        n = mesh.normals[r.panel]
        assert r.impact_normal_speed == pytest.approx(-(r.u * n[0] + r.v * n[1] + r.w * n[2]))
        assert (r.outcome == "ingested") == intake[r.panel]


def _fly(sol, position, velocity, n=1):
    """Pieces released by hand (heavy, so they keep their line), as a footprint frame."""
    spec = study()
    pos = np.tile(np.asarray(position, float), (n, 1))
    vel = np.tile(np.asarray(velocity, float), (n, 1))
    eul = np.zeros((n, 3))
    plate = ic.PlateSpec(mass=2.0)
    sizes = np.tile([plate.length, plate.width, plate.thickness], (n, 1))
    masses = np.full(n, plate.mass_kg)
    batch = simulate_batch(
        sol,
        plate,
        pos,
        vel,
        eul,
        dt=2e-4,
        t_end=0.2,
        plane_x=spec.plane_x,
        sizes=sizes,
        masses=masses,
        velocity_model="exact",
    )
    init = InitialConditions(np.arange(n), pos, vel, eul, np.zeros((n, 3)), sizes, masses)
    return footprint_frame(init, batch, sol.mesh)


def test_piece_aimed_into_the_inlet_is_ingested(sol):
    # on the nacelle's axis, 1 m ahead of the highlight, at the free-stream speed
    f = _fly(sol, (1.5, 3.0, 0.2), (113.0, 0.0, 0.0))
    r = f.iloc[0]
    assert r.outcome == "ingested" and r.component == "nacelle"
    assert sol.mesh.info["vn_per_speed"][r.panel] < 0
    # at the fan face, 0.5 m behind the highlight
    assert r.x == pytest.approx(3.0, abs=0.01)


def test_piece_hitting_the_inner_lip_is_ingested(sol):
    """A piece through the highlight that grazes the converging inner lip before the fan
    face (highlight radius 0.5 m, fan 0.43 m) has gone into the engine."""
    f = _fly(sol, (1.5, 3.0, 0.2 + 0.47), (113.0, 0.0, 0.0))
    r = f.iloc[0]
    assert r.outcome == "ingested" and r.component == "nacelle"
    assert sol.mesh.info["vn_per_speed"][r.panel] == 0.0 and 2.5 < r.x < 2.99
    # just outside the highlight it strikes the lip's outer side, or passes
    g = _fly(sol, (1.5, 3.0, 0.2 + 0.56), (113.0, 0.0, 0.0)).iloc[0]
    assert g.outcome in ("struck", "crossed") and not intake_panels(sol.mesh)[g.panel]


def test_intake_panels_are_the_fan_face_and_the_inner_lip(sol):
    mesh = sol.mesh
    k = intake_panels(mesh)
    vn = mesh.info["vn_per_speed"]
    assert np.all(k[vn < 0]) and not np.any(k[vn > 0])
    lip = k & (vn == 0)
    assert set(mesh.component[k]) == {mesh.component_names.index("nacelle")}
    c = mesh.centroids[lip]
    r = np.hypot(c[:, 1] - 3.0, c[:, 2] - 0.2)
    # between the highlight (x = 2.5) and the fan face (x = 3.0), inside the highlight
    assert lip.sum() >= 24 and np.all((c[:, 0] > 2.5) & (c[:, 0] < 3.0) & (r < 0.5))


def test_piece_on_a_collision_course_with_the_fuselage_is_struck(sol):
    f = _fly(sol, (-3.6, 0.0, 0.0), (100.0, 0.0, 0.0))
    r = f.iloc[0]
    assert r.outcome == "struck" and r.component == "fuselage"
    speed = math.sqrt(r.u**2 + r.v**2 + r.w**2)
    assert 80.0 < speed < 130.0 and r.x == pytest.approx(-3.0, abs=0.01)
    assert r.impact_energy == pytest.approx(0.5 * 2.0 * speed**2, rel=1e-12)
    # head on at the nose: most of the speed is along the normal, into the surface (the
    # 12 nose panels meet at the pole, so the panel hit is tilted ~28 deg off the axis)
    n = sol.mesh.normals[r.panel]
    assert r.impact_normal_speed == pytest.approx(-100.0 * n[0], rel=1e-3)
    assert 0.8 * speed < r.impact_normal_speed <= speed


# --------------------------------------------------------------------------- reproducible
def test_bitwise_identical_for_threads_and_chunks(res, sol):
    s = study(n_trajectories=12)
    a = ic.run_study(s, progress=False, threads=1, chunk_size=5, flow=sol).footprints
    b = ic.run_study(s, progress=False, threads=2, chunk_size=12, flow=sol).footprints
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    pd.testing.assert_frame_equal(a, res.footprints.iloc[:12], check_exact=True)


def test_save_load_and_resume(res, sol, tmp_path):
    res.save(tmp_path / "study")
    back = load_study(tmp_path / "study")
    assert back.spec == res.spec
    pd.testing.assert_frame_equal(back.footprints, res.footprints, check_exact=True)
    # a resumed run reads its chunks back (and needs the same aircraft)
    s = study(n_trajectories=8)
    first = ic.run_study(s, progress=False, chunk_size=4, results_dir=tmp_path / "run", flow=sol)
    again = ic.run_study(s, progress=False, results_dir=tmp_path / "run", resume=True, flow=sol)
    pd.testing.assert_frame_equal(first.footprints, again.footprints, check_exact=True)
    other = s.replace(shed=ic.ShedSpec(span_y=2.5))
    with pytest.raises(SpecError, match="different spec"):
        ic.run_study(other, progress=False, results_dir=tmp_path / "run", resume=True, flow=sol)


def test_table_without_impact_columns_still_loads(tmp_path):
    """A study saved before the impact columns existed loads with no impacts recorded."""
    s = ic.StudySpec(n_trajectories=3)
    f = pd.DataFrame({c: np.zeros(3) for c in LEGACY_COLUMNS})
    f["piece"] = np.arange(3)
    f["outcome"] = "crossed"
    res = ic.StudyResult(s, f)
    res.save(tmp_path / "old")
    write_parquet(f, tmp_path / "old" / "footprints.parquet")
    back = load_study(tmp_path / "old").footprints
    assert list(back.columns) == COLUMNS
    assert (back["component"] == "").all() and (back["panel"] == -1).all()
    assert (back["impact_energy"] == 0.0).all()


# --------------------------------------------------------------------------- risk
def _table():
    rng = np.random.default_rng(3)
    n = 200
    outcome = rng.choice(
        ["crossed", "struck", "ingested", "timeout"], size=n, p=[0.6, 0.25, 0.1, 0.05]
    )
    comp = np.where(
        outcome == "struck",
        rng.choice(["wing", "fuselage"], size=n),
        np.where(outcome == "ingested", "nacelle_r", ""),
    )
    energy = np.where(np.isin(outcome, ["struck", "ingested"]), rng.gamma(2.0, 3.0, n), 0.0)
    y = rng.normal(3.0, 0.4, n)
    z = rng.normal(0.5, 0.4, n)
    return pd.DataFrame(
        {"outcome": outcome, "component": comp, "impact_energy": energy, "y": y, "z": z}
    )


def test_risk_intervals_are_wilsons():
    f = _table()
    risk = risk_tables(
        f,
        components=["wing", "fuselage", "fin"],
        engines=["nacelle_r", "nacelle_l"],
        energy_threshold=5.0,
        inlet=(3.0, 0.5, 0.5),
    )
    o = risk.outcomes.set_index(["outcome", "component"])
    for (name, comp), r in o.iterrows():
        mask = f["outcome"] == name
        if comp != "all":
            mask &= f["component"] == comp
        k = int(mask.sum())
        lo, hi = proportion_confint(k, 200, alpha=0.05, method="wilson")
        assert (r.k, r.n) == (k, 200) and r.p == k / 200
        assert (r.low, r.high) == pytest.approx((lo, hi), abs=1e-15)
    # a component nothing struck is listed, with its interval from zero successes
    assert o.loc[("struck", "fin"), "k"] == 0 and o.loc[("ingested", "nacelle_l"), "k"] == 0
    assert o.loc[("struck", "fin"), "high"] == pytest.approx(
        proportion_confint(0, 200, alpha=0.05, method="wilson")[1]
    )
    e = risk.energy.set_index(["outcome", "component"]).loc[("struck", "all")]
    s = f.loc[f["outcome"] == "struck", "impact_energy"].to_numpy()
    assert e.impacts == s.size and e.median_J == np.median(s) and e.max_J == s.max()
    assert e.p95_J == pytest.approx(np.percentile(s, 95))
    above = int((s > 5.0).sum())
    assert e.above == above and e.frac_above == above / s.size
    assert (e.frac_low, e.frac_high) == pytest.approx(
        proportion_confint(above, s.size, alpha=0.05, method="wilson"), abs=1e-15
    )
    assert e.p_above == above / 200
    none = risk.energy.set_index(["outcome", "component"]).loc[("struck", "fin")]
    assert (none.impacts, none.median_J, none.frac_low, none.frac_high) == (0, 0.0, 0.0, 1.0)
    assert not risk.energy.isna().any().any() and not risk.outcomes.isna().any().any()
    ing = risk.ingestion.set_index("model")
    disc = ic.stats.ingestion_probability(
        np.where(f["outcome"] == "crossed", f["y"], np.nan),
        np.where(f["outcome"] == "crossed", f["z"], np.nan),
        3.0,
        0.5,
        0.5,
    )
    assert ing.loc["plane disc", "k"] == disc.k and ing.loc["plane disc", "low"] == disc.low
    faces = risk.ingestion[risk.ingestion["model"] == "inlet face"]
    assert list(faces["engine"]) == ["nacelle_r", "nacelle_l"]


def test_risk_of_a_study(res):
    risk = res.risk(energy_threshold=1.0)
    o = risk.outcomes.set_index(["outcome", "component"])
    assert set(o.loc["struck"].index) >= {"all", "wing", "fuselage", "nacelle"}
    assert o.loc[("struck", "all"), "k"] == res.outcome_counts()["struck"]
    assert list(risk.ingestion["engine"]) == ["nacelle"]
    assert risk.ingestion["k"].iloc[0] == res.outcome_counts()["ingested"]
    with pytest.raises(ValueError, match="energy_threshold = -1"):
        res.risk(energy_threshold=-1.0)


def test_cli_runs_an_aircraft_study(tmp_path, capsys, sol):
    from icecore.specs import save_toml
    from icecore.ui.cli import main

    save_toml(study(n_trajectories=4), tmp_path / "aircraft.toml")
    out = tmp_path / "out"
    assert main(["run", str(tmp_path / "aircraft.toml"), "--out", str(out), "--no-figures"]) == 0
    text = capsys.readouterr().out
    assert "aircraft 'small test aircraft'" in text and "P(struck)" in text
    assert (out / "risk_outcomes.csv").exists() and (out / "risk_ingestion.csv").exists()
    pd.testing.assert_frame_equal(
        load_study(out).footprints,
        ic.run_study(study(n_trajectories=4), progress=False, flow=sol).footprints,
    )


def test_release_point_inside_a_body_is_refused(sol):
    # the wing's root is inside the fuselage (1 m across)
    s = study(shed=ic.ShedSpec(span_y=0.2))
    with pytest.raises(
        SpecError, match=r"StudySpec.shed: the release point .* inside .*'fuselage'"
    ):
        ic.run_study(s, progress=False, flow=sol)
    # the jittered range is tested at both ends
    s = study(shed=ic.ShedSpec(span_y=0.8), sampling=ic.SamplingSpec(span_jitter=0.5))
    with pytest.raises(SpecError, match=r"release point \(-0.01, 0.3,"):
        ic.run_study(s, progress=False, flow=sol)


def test_dask_runner_flies_an_aircraft_study_bitwise_alike(sol):
    """The Dask runner gives the in-process footprints, impact columns included.

    The flow is solved here and shipped (``flow_on="client"``): a worker that solves it
    itself runs the dense LU on one BLAS thread, and on 584 panels that changes the
    doublets in the last bit (and the footprints at 1e-15 m) against a two-thread solve."""
    pytest.importorskip("distributed")
    from distributed import Client, LocalCluster

    from icecore.montecarlo import distributed as D

    s = study(n_trajectories=6)
    ref = ic.run_study(s, progress=False, flow=sol)
    with (
        LocalCluster(
            n_workers=1,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster,
        Client(cluster) as client,
    ):
        res = D.run_study(s, client, chunk_size=3, flow_on="client", progress=False)
    pd.testing.assert_frame_equal(res.footprints, ref.footprints, check_exact=True)


# --------------------------------------------------------------------------- shed from anywhere
def test_shed_from_the_fuselage_nose():
    """Shimoi (2010) shed from the upper, lower and side nose: a station behind the nose
    tip and an angle round the section, moved out along the normal."""
    fus = AC.components[1]
    mesh = fuselage_mesh(fus)
    body = np.ascontiguousarray(mesh.corners)
    pbox = panel_boxes(body)
    for angle in (0.0, 90.0, 180.0, -90.0):
        p, n = fuselage_surface_point(fus, 1.0, angle)
        assert np.linalg.norm(n) == pytest.approx(1.0)
        # on the smooth shape, so within the faceting of the 12-sided mesh of it
        assert surface_distance(*p, body, pbox) < 0.02
        s = study(shed=ic.ShedSpec(surface="fuselage", station_x=1.0, angle_deg=angle, offset=0.05))
        np.testing.assert_allclose(shed_point(s), p + 0.05 * n)
    top, n = fuselage_surface_point(fus, 1.0, 0.0)
    assert top[2] > 0.4 and n[2] > 0.9 and n[0] < 0  # on top, facing up and forward
    side, n = fuselage_surface_point(fus, 1.0, 90.0)
    assert side[1] > 0.4 and n[1] > 0.9


def test_a_nose_study_runs_and_keeps_its_shed_point(sol):
    s = study(n_trajectories=4, shed=ic.ShedSpec(surface="fuselage", station_x=1.0, angle_deg=90.0))
    f = ic.run_study(s, progress=False, flow=sol).footprints
    np.testing.assert_allclose(f[["x0", "y0", "z0"]].to_numpy(), np.tile(shed_point(s), (4, 1)))
    assert set(f["outcome"].astype(str)) <= {"crossed", "struck", "ingested", "timeout"}


def test_shed_from_a_point(sol):
    s = study(n_trajectories=3, shed=ic.ShedSpec(point=(-4.0, 0.5, 0.8)))
    np.testing.assert_allclose(sample(s, 0, 3).position, [[-4.0, 0.5, 0.8]] * 3)
    inside = study(shed=ic.ShedSpec(point=(0.0, 0.0, 0.0)))
    with pytest.raises(SpecError, match=r"release point \(0, 0, 0\) .* inside"):
        ic.run_study(inside, progress=False, flow=sol)


@pytest.mark.parametrize(
    ("shed", "match"),
    [
        (
            {"surface": "fuselage"},
            r"StudySpec.shed.station_x = None: must be set within the fuselage",
        ),
        ({"surface": "fuselage", "station_x": 9.5}, r"station_x = 9.5: must be set within"),
        (
            {"station_x": 1.0},
            r"shed.station_x = 1.0: places pieces on a fuselage; 'wing' is a lifting",
        ),
        ({"point": (0.0, 0.0, 2000.0)}, r"StudySpec.shed.point .* within \+-1000 m"),
    ],
)
def test_bad_shed_places_name_the_field(shed, match):
    with pytest.raises(SpecError, match=match):
        study(shed=ic.ShedSpec(**shed))
    with pytest.raises(SpecError, match=r"sampling.span_jitter"):
        study(
            shed=ic.ShedSpec(surface="fuselage", station_x=1.0),
            sampling=ic.SamplingSpec(span_jitter=0.1),
        )


def test_wing_alone_study_takes_no_point():
    with pytest.raises(SpecError, match=r"StudySpec.shed.point .* set StudySpec.aircraft"):
        ic.StudySpec(shed=ic.ShedSpec(point=(0.0, 3.0, 0.0)))


def test_hit_map(res):
    from icecore import plots

    fig = plots.impact_figure(res)
    kinds = [type(t).__name__ for t in fig.data]
    assert kinds[0] == "Mesh3d" and set(kinds[1:]) == {"Scatter3d"}
    struck = [t for t in fig.data if t.name and t.name.startswith("struck")][0]
    assert len(struck.x) == res.outcome_counts()["struck"]
    np.testing.assert_array_equal(
        struck.marker.color, res.footprints.query("outcome == 'struck'")["impact_energy"]
    )
    fig = plots.impact_figure(res, color="count")
    assert sum(fig.data[0].intensity) > 0
    with pytest.raises(ValueError, match="color must be"):
        plots.impact_figure(res, color="speed")


def test_cli_sweep_flag_is_refused_for_an_aircraft(tmp_path, capsys):
    from icecore.specs import save_toml
    from icecore.ui.cli import main

    save_toml(study(n_trajectories=2), tmp_path / "aircraft.toml")
    code = main(
        ["run", str(tmp_path / "aircraft.toml"), "--sweep", "10", "--out", str(tmp_path / "o")]
    )
    assert code != 0 and "--sweep sets the wing-alone study's wing" in capsys.readouterr().err


def test_sensitivity_runs_on_an_aircraft_study(sol):
    """A Morris screening of factors that keep the flow, on an aircraft base (its flow key
    names the aircraft, so every sample shares the one solved flow)."""
    from icecore.sensitivity import default_factors, run_sensitivity
    from icecore.sensitivity.studies import flow_key

    base = study(n_trajectories=4)
    assert flow_key(base) != flow_key(ic.StudySpec())
    assert AC.model_dump_json() in flow_key(base)
    factors = default_factors(base).subset(["k_dm", "shed_offset"])
    res = run_sensitivity(base, factors, "morris", 2, progress=False, report=False)
    assert set(res.indices["factor"]) == {"k_dm", "shed_offset"}


def test_an_idle_engine_still_ingests():
    """At mfr = 0 the fan face draws no air, but the union keeps it tagged
    (``mesh.info["face"]``): a piece that reaches it has gone into the engine."""
    comps = [c.replace(mfr=0.0) if isinstance(c, NacelleSpec) else c for c in AC.components]
    idle = ic.solve_flow(AC.replace(components=comps), ic.FlowSpec())
    assert "vn_per_speed" not in idle.mesh.info
    assert (idle.mesh.info["face"] == 1).sum() == 36  # the 3 x 12 fan-face panels
    assert intake_panels(idle.mesh).sum() == 84
    r = _fly(idle, (1.5, 3.0, 0.2), (113.0, 0.0, 0.0)).iloc[0]
    assert r.outcome == "ingested" and r.component == "nacelle"
