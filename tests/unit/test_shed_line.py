"""Shed lines along a lifting surface's leading edge (issue 17, item 2), the source of each
piece (``source``, ``shed_station``) and the bad-input checks of item 8 that go with them.

Spec and sampling checks run on ``aft_engine_jet()`` without solving its flow; the runs use
the small test aircraft of ``test_aircraft_study.py`` (~580 panels) and a few pieces.
"""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats
from test_aircraft_study import small_aircraft

import icecore as ic
from icecore.geometry.aircraft import aircraft_mesh
from icecore.geometry.components import surface_leading_edge
from icecore.montecarlo.runner import (
    COLUMNS,
    LEGACY_COLUMNS,
    SOURCE_COLUMNS,
    check_engines,
    flow_for,
    load_study,
)
from icecore.montecarlo.sampling import LINE_CHECK_POINTS, line_stations, release_points, sample
from icecore.specs import NacelleSpec, SpecError, dumps_toml, loads_toml
from icecore.store import write_parquet

JET = ic.AircraftSpec.aft_engine_jet()
AC = small_aircraft()
Line = ic.ShedLineSpec


def jet_study(surface, line, **kw):
    return ic.StudySpec(
        aircraft=JET,
        shed=ic.ShedSpec(surface=surface, line=line),
        **{"plane_x": 30.0, "n_trajectories": 40, **kw},
    )


def small_study(**kw):
    # the exact field: no fast-field table to build for each release line
    return ic.StudySpec(**{"aircraft": AC, "n_trajectories": 8, "velocity_model": "exact", **kw})


@pytest.fixture(scope="module")
def sol():
    return flow_for(small_study())


# --------------------------------------------------------------------------- the line spec
@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"start": 1.0, "end": 0.5}, r"ShedLineSpec.end = 0.5: must be > start \(1.0\)"),
        ({"start": -1.0, "end": 2.0}, r"ShedLineSpec.start = -1.0: must be >= 0"),
        (
            {"start": 0.0, "end": 2.0, "distribution": "beta"},
            r"ShedLineSpec.distribution = 'beta': must be one of 'uniform', 'normal'",
        ),
        (
            {"start": 1.0, "end": 2.0, "distribution": "normal", "mode": 0.5},
            r"ShedLineSpec.mode = 0.5: must lie on the line: 1.0 <= mode <= 2.0",
        ),
        ({"start": 1.0, "end": 2.0, "mode": 1.5}, r"ShedLineSpec.mode = 1.5: is not used"),
        (
            {"start": 1.0, "end": 2.0, "distribution": "triangular", "sd": 0.2},
            r"ShedLineSpec.sd = 0.2: is the normal distribution's only",
        ),
        (
            {"start": 1.0, "end": 2.0, "distribution": "normal", "sd": 0.0},
            r"ShedLineSpec.sd = 0.0: must be > 0",
        ),
    ],
)
def test_bad_line_names_the_field(kw, match):
    with pytest.raises(SpecError, match=match):
        Line(**kw)


def test_line_round_trips_and_the_default_study_is_unchanged():
    s = ic.StudySpec(
        shed=ic.ShedSpec(line=Line(start=0.5, end=4.5, distribution="triangular", mode=1.0))
    )
    assert loads_toml(dumps_toml(s)) == s and "[StudySpec.shed.line]" in dumps_toml(s)
    assert "[StudySpec.shed.line]" not in dumps_toml(ic.StudySpec())
    assert s.release_y_range == (0.5, 4.5)
    from icecore.ui.display import case_line

    assert "shed along y = 0.5 – 4.5 m (triangular)" in case_line(s)


@pytest.mark.parametrize(
    ("line", "dist"),
    [
        (Line(start=0.5, end=4.5), stats.uniform(0.5, 4.0)),
        (
            Line(start=0.5, end=4.5, distribution="normal", mode=1.5, sd=0.8),
            stats.truncnorm((0.5 - 1.5) / 0.8, (4.5 - 1.5) / 0.8, 1.5, 0.8),
        ),
        (
            Line(start=0.5, end=4.5, distribution="triangular", mode=4.0),
            stats.triang(3.5 / 4.0, 0.5, 4.0),
        ),
    ],
)
def test_stations_follow_the_distribution(line, dist):
    s = ic.StudySpec(shed=ic.ShedSpec(line=line), n_trajectories=2000)
    ys = sample(s, 0, 2000).station
    assert ys.min() >= line.start and ys.max() <= line.end
    assert stats.kstest(ys, dist.cdf).pvalue > 1e-3
    # the quantile of piece i's own draw (the span-jitter slot): nothing else reshuffled
    u = (ys - 0.5) / 4.0 if line.distribution == "uniform" else dist.cdf(ys)
    jit = ic.StudySpec(sampling=ic.SamplingSpec(span_jitter=1.0), n_trajectories=2000)
    np.testing.assert_allclose(u, (sample(jit, 0, 2000).station - 2.0) / 2.0, atol=1e-9)
    np.testing.assert_array_equal(
        sample(s, 0, 2000).velocity, sample(ic.StudySpec(), 0, 2000).velocity
    )


def test_normal_defaults_to_the_middle_and_a_quarter_of_the_length():
    line = Line(start=1.0, end=3.0, distribution="normal")
    assert (line.peak, line.scale) == (2.0, 0.5)
    u = np.array([0.0, 0.5, 0.999999])
    np.testing.assert_allclose(line_stations(line, u)[1], 2.0)
    assert line_stations(line, u)[0] == 1.0 and line_stations(line, u)[2] <= 3.0


def test_stations_are_bitwise_the_same_in_any_chunking():
    s = jet_study("wing_l", Line(start=1.5, end=6.5, distribution="normal", sd=1.0))
    whole = sample(s, 0, 40)
    parts = [sample(s, k, min(40, k + 7)) for k in range(0, 40, 7)]
    np.testing.assert_array_equal(whole.station, np.concatenate([p.station for p in parts]))
    np.testing.assert_array_equal(whole.position, np.concatenate([p.position for p in parts]))


# --------------------------------------------------------------------------- every surface
@pytest.mark.parametrize(
    ("surface", "image", "flip"),
    [
        ("wing", False, False),
        ("wing_l", False, True),  # the port half of a wing.mirror surface
        ("htail", False, False),
        ("htail_l", False, True),
        ("fin", False, False),  # its span runs up, along z
        ("pylon_r", False, False),
        ("pylon_l", True, False),  # the image of a SurfaceSpec.mirror surface
    ],
)
def test_pieces_start_on_the_leading_edge_of_any_surface(surface, image, flip):
    surf = JET.component(surface)
    line = Line(start=0.1, end=0.9 * surf.wing.span, distribution="triangular")
    s = jet_study(surface, line)
    ic_ = sample(s, 0, 40)
    assert ic_.source == surface
    assert (ic_.station >= line.start).all() and (ic_.station <= line.end).all()
    for y, p in zip(ic_.station, ic_.position):
        le = surface_leading_edge(surf, -y if flip else y, image)
        np.testing.assert_allclose(p, le - [s.shed.offset, 0.0, 0.0], atol=1e-12)
    if surface == "fin":  # the fin's span runs along z from its root at z = 0.3 m
        np.testing.assert_allclose(ic_.position[:, 2], 0.3 + ic_.station, atol=1e-3)
        np.testing.assert_allclose(ic_.position[:, 1], 0.0, atol=1e-12)
    if surface.endswith("_l"):
        assert (ic_.position[:, 1] < 0).all()


@pytest.mark.parametrize(
    ("shed", "kw", "match"),
    [
        (  # a shed line off the surface
            {"surface": "fin", "line": Line(start=0.3, end=3.0)},
            {},
            r"StudySpec.shed.line.end = 3.0: must keep the shed line on the surface 'fin': "
            r"0 <= start < end <= span \(2.345\)",
        ),
        (
            {"surface": "htail_l", "line": Line(start=0.3, end=2.5)},
            {},
            r"shed.line.end = 2.5: must keep the shed line on the surface 'htail_l'",
        ),
        (  # a plane upstream of every shed point (the fin's tip is aft of the fans)
            {"surface": "fin", "line": Line(start=0.3, end=2.3)},
            {"plane_x": 12.3},
            r"StudySpec.plane_x = 12.3: must be downstream of the shed point and every point "
            r"of the shed line \(x > 15.55",
        ),
        (
            {"surface": "wing", "line": Line(start=1.0, end=6.0)},
            {"sampling": ic.SamplingSpec(span_jitter=0.1)},
            r"StudySpec.sampling.span_jitter = 0.1: must be 0 with shed.line",
        ),
        (
            {"point": (1.0, 2.0, 0.0), "line": Line(start=1.0, end=2.0)},
            {},
            r"StudySpec.shed.line = '\(set\)': must be unset when shedding from a point",
        ),
        (
            {"surface": "fuselage", "station_x": 1.0, "line": Line(start=1.0, end=2.0)},
            {},
            r"StudySpec.shed.station_x = 1.0: must be unset with a shed line",
        ),
        (
            {"surface": "fuselage", "line": Line(start=10.0, end=17.5)},
            {},
            r"StudySpec.shed.line = '10.0..17.5': must keep the shed line on the fuselage "
            r"'fuselage': 0 < start < end < length \(17.0\)",
        ),
        (
            {"surface": "fuselage", "line": Line(start=0.0, end=2.0)},
            {},
            r"StudySpec.shed.line = '0.0..2.0': must keep the shed line on the fuselage",
        ),
        (
            {"surface": "fuselage", "line": Line(start=1.0, end=2.0)},
            {"sampling": ic.SamplingSpec(span_jitter=0.1)},
            r"StudySpec.sampling.span_jitter = 0.1: must be 0 with a shed line",
        ),
        (
            {"surface": "tail", "line": Line(start=1.0, end=2.0)},
            {},
            r"must name a lifting surface .*'wing', 'wing_l', 'fin', 'htail', 'htail_l', "
            r"'pylon_r', 'pylon_l', 'fuselage'",
        ),
    ],
)
def test_bad_line_on_an_aircraft_names_the_field(shed, kw, match):
    with pytest.raises(SpecError, match=match):
        ic.StudySpec(aircraft=JET, shed=ic.ShedSpec(**shed), **{"plane_x": 30.0, **kw})


def test_a_line_along_a_fuselage():
    """The nose's top from 1 to 3 m behind the tip: each piece's station is its own draw's
    quantile, and its release point is the one a single-station study at that station and
    angle gives (on the surface, the offset out along the normal)."""
    line = Line(start=1.0, end=3.0, distribution="triangular", mode=1.5)
    for angle in (0.0, 90.0, 180.0):
        spec = ic.StudySpec(
            aircraft=JET,
            shed=ic.ShedSpec(surface="fuselage", line=line, angle_deg=angle),
            n_trajectories=2000,
        )
        # 2,000 as for the surface lines: seed 1's first 400 draws of this slot are a
        # 1-in-2,000 fluke (KS p = 5e-4 against uniform; 58 other seeds are not)
        ic_ = sample(spec, 0, 2000)
        assert ic_.source == "fuselage"
        x = ic_.station
        assert (x >= 1.0).all() and (x <= 3.0).all()
        assert stats.kstest(x, stats.triang(0.25, loc=1.0, scale=2.0).cdf).pvalue > 1e-3
        for k in (0, 17, 1999):
            one = ic.StudySpec(
                aircraft=JET,
                shed=ic.ShedSpec(surface="fuselage", station_x=float(x[k]), angle_deg=angle),
            )
            np.testing.assert_array_equal(ic_.position[k], sample(one, 0, 1).position[0])
        # the checked release points run along the line, end to end
        pts = release_points(spec)
        assert len(pts) == LINE_CHECK_POINTS and pts[0, 0] < pts[-1, 0]
    # the nose lies upstream of the default plane, so the plane stays where it is
    assert spec.plane_x == 6.5


def test_wing_alone_line_stays_on_the_wing():
    with pytest.raises(
        SpecError, match=r"shed.line.end = 5.5: must keep the shed line on the wing"
    ):
        ic.StudySpec(shed=ic.ShedSpec(line=Line(start=1.0, end=5.5)))
    swept = ic.WingSpec(sweep_deg=30.0)
    with pytest.raises(SpecError, match=r"plane_x = 2.0: .*every point of the shed line"):
        ic.StudySpec(wing=swept, shed=ic.ShedSpec(line=Line(start=0.5, end=4.5)), plane_x=2.0)


# --------------------------------------------------------------------------- runs
def test_a_line_study_keeps_each_pieces_source(sol, tmp_path):
    line = Line(start=1.5, end=4.5, distribution="normal", mode=3.0, sd=0.7)
    s = small_study(shed=ic.ShedSpec(line=line))
    res = ic.run_study(s, progress=False, flow=sol, threads=1, chunk_size=3)
    f = res.footprints
    assert list(f.columns) == COLUMNS and (f["source"] == "wing").all()
    ic_ = sample(s, 0, 8)
    np.testing.assert_array_equal(f["shed_station"], ic_.station)
    np.testing.assert_array_equal(f[["x0", "y0", "z0"]].to_numpy(), ic_.position)
    assert f["shed_station"].nunique() == 8
    # bitwise the same on two threads and one chunk, saved and loaded, resumed
    other = ic.run_study(s, progress=False, flow=sol, threads=2, chunk_size=8)
    pd.testing.assert_frame_equal(other.footprints, f, check_exact=True)
    pd.testing.assert_frame_equal(load_study(res.save(tmp_path / "s")).footprints, f)
    run = tmp_path / "run"
    ic.run_study(s, progress=False, flow=sol, chunk_size=3, results_dir=run)
    (run / "footprints.parquet").unlink()
    back = ic.run_study(s, progress=False, flow=sol, chunk_size=3, results_dir=run, resume=True)
    pd.testing.assert_frame_equal(back.footprints, f, check_exact=True)


def test_wing_alone_and_point_sources():
    f = sample(ic.StudySpec(), 0, 3)
    assert f.source == "wing" and (f.station == 3.0).all()
    p = sample(small_study(shed=ic.ShedSpec(point=(-4.0, 0.5, 0.8))), 0, 3)
    assert p.source == "point" and (p.station == 0.0).all()
    n = sample(small_study(shed=ic.ShedSpec(surface="fuselage", station_x=1.0)), 0, 3)
    assert n.source == "fuselage" and (n.station == 1.0).all()


def test_a_fuselage_line_study_keeps_each_pieces_station(sol):
    """Pieces shed along the small aircraft's nose: every outcome has its source and its
    own station, bitwise alike in any chunking."""
    line = Line(start=0.3, end=1.2)
    s = small_study(shed=ic.ShedSpec(surface="fuselage", line=line, angle_deg=45.0))
    res = ic.run_study(s, progress=False, flow=sol, threads=1, chunk_size=3)
    f = res.footprints
    assert (f["source"] == "fuselage").all() and f["shed_station"].between(0.3, 1.2).all()
    np.testing.assert_array_equal(f["shed_station"], sample(s, 0, 8).station)
    assert set(f["outcome"]) <= {"crossed", "struck", "ingested"}
    other = ic.run_study(s, progress=False, flow=sol, threads=2, chunk_size=8)
    pd.testing.assert_frame_equal(other.footprints, f, check_exact=True)


def test_older_tables_get_their_source_from_the_spec(tmp_path):
    """A study saved before the source columns existed reads back with them: the pieces'
    own draws, what the run used."""
    line = Line(start=1.0, end=4.0)
    s = ic.StudySpec(shed=ic.ShedSpec(line=line), n_trajectories=3)
    f = pd.DataFrame({c: np.zeros(3) for c in LEGACY_COLUMNS})
    f["piece"] = np.arange(3)
    f["outcome"] = "crossed"
    ic.StudyResult(s, f).save(tmp_path / "old")
    write_parquet(f, tmp_path / "old" / "footprints.parquet")
    back = load_study(tmp_path / "old").footprints
    assert list(back.columns) == COLUMNS and set(SOURCE_COLUMNS) <= set(back.columns)
    assert (back["source"] == "wing").all()
    np.testing.assert_array_equal(back["shed_station"], sample(s, 0, 3).station)


def test_release_line_through_a_body_is_refused(sol):
    """The line is tested along its length: its root end lies inside the fuselage."""
    s = small_study(shed=ic.ShedSpec(line=Line(start=0.1, end=3.0)))
    assert len(release_points(s)) == LINE_CHECK_POINTS
    with pytest.raises(
        SpecError,
        match=r"StudySpec.shed: the release point \(-0.01, 0.1, .* on 'wing' at span station "
        r"0.1 m lies inside .*'fuselage'",
    ):
        ic.run_study(s, progress=False, flow=sol)


def test_dask_runner_keeps_the_source_bitwise(sol):
    pytest.importorskip("distributed")
    from distributed import Client, LocalCluster

    from icecore.montecarlo import distributed as D

    s = small_study(n_trajectories=4, shed=ic.ShedSpec(line=Line(start=2.0, end=4.0)))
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
        res = D.run_study(s, client, chunk_size=2, flow_on="client", progress=False)
    pd.testing.assert_frame_equal(res.footprints, ref.footprints, check_exact=True)
    assert (res.footprints["source"] == "wing").all()


# --------------------------------------------------------------------------- engines
def test_engine_without_an_inlet_face_is_refused():
    """A nacelle buried in the fuselage keeps its outer cowl but loses its fan face in the
    union: nothing could be ingested, so the study is refused, naming the nacelle."""
    comps = list(AC.components)
    comps[2] = NacelleSpec(
        position=(1.0, 0.0, 0.0),
        length=2.0,
        highlight_radius=0.35,
        max_radius=0.6,
        fan_radius=0.3,
        exit_radius=0.3,
        fan_depth=0.5,
        n_meridian=16,
        n_around=12,
    )
    buried = ic.AircraftSpec(name="buried engine", components=comps)
    s = ic.StudySpec(aircraft=buried, n_trajectories=2)
    with pytest.raises(
        SpecError,
        match=r"AircraftSpec.components\[2\] \(nacelle 'nacelle'\): the engine has no inlet face",
    ):
        check_engines(s, aircraft_mesh(buried))
    check_engines(small_study(), aircraft_mesh(AC))  # the small aircraft's engine is fine


def test_an_aircraft_study_sheds_along_the_whole_leading_edge_by_default():
    """The default aircraft study sheds along the wing's leading edge from where it leaves
    the fuselage to the tip.  On the jet the root is where the edge line (z = z0 + y tan
    dihedral, at the wing's x the cylinder's radius R) meets the circle y² + z² = R²."""
    from icecore.specs.study import AIRCRAFT_N_TRAJECTORIES, ROOT_CLEARANCE

    s = ic.StudySpec(aircraft=JET)
    wing = JET.components[1]
    assert wing.name == "wing" and s.n_trajectories == AIRCRAFT_N_TRAJECTORIES
    line = s.shed.line
    assert line is not None and line.distribution == "uniform" and line.end == wing.wing.span
    R, z0 = 0.5 * JET.components[0].width, wing.position[2]
    t = math.tan(math.radians(wing.wing.dihedral_deg))
    # y² + (z0 + t y)² = R²
    a, b, c = 1 + t * t, 2 * z0 * t, z0 * z0 - R * R
    root = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    assert line.start - ROOT_CLEARANCE * wing.wing.root_chord == pytest.approx(root, abs=5e-3)
    # what the user gives is kept; a span jitter means a station; a wing keeps 500
    assert ic.StudySpec(aircraft=JET, shed=ic.ShedSpec()).shed.line is None
    jit = ic.StudySpec(aircraft=JET, sampling=ic.SamplingSpec(span_jitter=0.1))
    assert jit.shed.line is None
    assert ic.StudySpec(aircraft=JET, n_trajectories=30).n_trajectories == 30
    assert ic.StudySpec().n_trajectories == 500 and ic.StudySpec().shed.line is None
    assert loads_toml(dumps_toml(s)) == s and s.replace(seed=2).shed == s.shed
