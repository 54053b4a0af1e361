"""The risk along a shed line (issue "Risk along the whole leading edge", item 2):
:func:`icecore.stats.risk.station_risk`, ``StudyResult.risk(by="station")``, the figure
and the CLI's ``risk_by_station.csv``.

The tables are checked on hand-made footprint tables (a hand count per bin); one CLI run
flies four pieces on the small test aircraft (exact field)."""

import numpy as np
import pandas as pd
import pytest

import icecore as ic
from icecore import plots
from icecore.montecarlo.result import COLUMNS, StudyResult
from icecore.stats.risk import STATION_COLUMNS, proportion_interval, station_bins, station_risk

LINE = ic.ShedLineSpec(start=1.0, end=4.0)


def table(rows):
    """A footprint table of (station, outcome, component, energy) rows."""
    f = pd.DataFrame(rows, columns=["shed_station", "outcome", "component", "impact_energy"])
    f["source"] = "wing"
    return f


# 12 pieces along [1, 4] m; in 3 equal bins [1, 2) [2, 3) [3, 4]
PIECES = table(
    [
        (1.0, "struck", "wing", 0.5),
        (1.2, "struck", "wing", 3.0),
        (1.5, "crossed", "", 0.0),
        (1.9, "struck", "fuselage", 2.5),
        (2.0, "ingested", "nacelle", 30.0),
        (2.4, "crossed", "", 0.0),
        (2.9, "crossed", "", 0.0),
        (3.0, "struck", "wing", 0.1),
        (3.3, "ingested", "nacelle", 25.0),
        (3.6, "ingested", "nacelle", 0.5),
        (3.9, "crossed", "", 0.0),
        (4.0, "timeout", "", 0.0),
    ]
)


def cell(t, lo, quantity, component):
    r = t[(t["station_lo"] == lo) & (t["quantity"] == quantity) & (t["component"] == component)]
    assert len(r) == 1
    return r.iloc[0]


def test_hand_count_per_bin():
    t = station_risk(
        PIECES, 3, ["wing", "fuselage", "nacelle"], ["nacelle"], energy_threshold=2.0, span=(1, 4)
    )
    assert list(t.columns) == STATION_COLUMNS
    assert not t.isna().any().any()
    bins = t.drop_duplicates("station_lo")
    np.testing.assert_allclose(bins["station_lo"], [1.0, 2.0, 3.0])
    np.testing.assert_allclose(bins["station_mid"], [1.5, 2.5, 3.5])
    assert list(bins["n"]) == [4, 3, 5] and bins["n"].sum() == len(PIECES)
    # hand counts: (bin, quantity, component) -> k
    hand = {
        (1.0, "struck", "all"): 3,
        (1.0, "struck", "wing"): 2,
        (1.0, "struck", "fuselage"): 1,
        (1.0, "struck", "nacelle"): 0,
        (1.0, "ingested", "nacelle"): 0,
        (1.0, "energy>2 J", "all"): 2,
        (2.0, "ingested", "nacelle"): 1,
        (2.0, "struck", "all"): 0,
        (2.0, "energy>2 J", "all"): 1,
        (3.0, "struck", "wing"): 1,
        (3.0, "ingested", "all"): 2,
        (3.0, "ingested", "nacelle"): 2,
        (3.0, "energy>2 J", "all"): 1,
    }
    n = {1.0: 4, 2.0: 3, 3.0: 5}
    for (lo, q, c), k in hand.items():
        r = cell(t, lo, q, c)
        assert r["k"] == k and r["n"] == n[lo]
        assert r["p"] == pytest.approx(k / n[lo])
        assert (r["low"], r["high"]) == pytest.approx(proportion_interval(k, n[lo]))
        assert r["low"] <= r["p"] <= r["high"]
    assert (t["low"] <= t["p"]).all() and (t["p"] <= t["high"]).all()
    # the quantities of each bin: ingested (all, per engine), struck (all, per component), energy
    assert list(t[t["station_lo"] == 1.0]["quantity"]) == ["ingested"] * 2 + ["struck"] * 4 + [
        "energy>2 J"
    ]


def test_equal_bins_count_every_piece_and_default_span():
    t = station_risk(PIECES, 7)
    bins = t.drop_duplicates("station_lo")
    assert len(bins) == 7 and bins["n"].sum() == len(PIECES)
    assert bins["station_lo"].iloc[0] == 1.0 and bins["station_hi"].iloc[-1] == 4.0
    # no threshold: no energy rows
    assert set(t["quantity"]) == {"ingested", "struck"}


def test_an_empty_bin_is_zero_in_zero_to_one():
    t = station_risk(PIECES, [0.0, 1.0, 2.5, 4.0], ["wing"], ["nacelle"])
    empty = t[t["station_lo"] == 0.0]
    assert (empty["n"] == 0).all() and (empty["p"] == 0.0).all()
    assert (empty["low"] == 0.0).all() and (empty["high"] == 1.0).all()
    assert t.drop_duplicates("station_lo")["n"].sum() == len(PIECES)
    assert not t.isna().any().any()


def test_pieces_outside_the_edges_are_in_no_bin():
    t = station_risk(PIECES, [1.5, 3.0])
    # 1.5, 1.9, 2.0, 2.4, 2.9 and 3.0 (the last bin is closed); not 1.0, 1.2 nor 3.3 on
    assert list(t["n"].unique()) == [6]


@pytest.mark.parametrize(
    ("bins", "match"),
    [
        (0, r"bins = 0: the number of station bins must be >= 1"),
        (-2, r"bins = -2: the number of station bins must be >= 1"),
        (True, r"bins = True: give a number of bins"),
        ("ten", r"bins = 'ten': give a number of bins"),
        ([1.0], r"the edges must be a flat sequence of at least two"),
        ([[1.0, 2.0]], r"the edges must be a flat sequence of at least two"),
        ([1.0, 3.0, 2.0], r"the edges must be strictly increasing"),
        ([1.0, 1.0, 2.0], r"the edges must be strictly increasing"),
        ([1.0, float("nan")], r"every edge must be finite"),
    ],
)
def test_bad_bins_are_named(bins, match):
    with pytest.raises(ValueError, match=match):
        station_risk(PIECES, bins)


def test_bad_inputs():
    with pytest.raises(ValueError, match=r"a number of bins needs the line's"):
        station_bins(4)
    with pytest.raises(ValueError, match=r"lack the columns \['shed_station'\]"):
        station_risk(PIECES.drop(columns="shed_station"), 3)
    with pytest.raises(ValueError, match="at least one piece"):
        station_risk(PIECES.iloc[:0], 3)
    with pytest.raises(ValueError, match="energy_threshold = -1"):
        station_risk(PIECES, 3, energy_threshold=-1.0)


def study_result(small_wing_body, shed):
    """A StudyResult holding PIECES as its footprints (no flight)."""
    spec = ic.StudySpec(aircraft=small_wing_body, n_trajectories=len(PIECES), shed=shed)
    f = PIECES.reindex(columns=COLUMNS)
    for c in COLUMNS:
        if f[c].isna().all():
            f[c] = 0
    return StudyResult(spec, f)


def test_study_result_risk_by_station(small_wing_body):
    res = study_result(small_wing_body, ic.ShedSpec(line=LINE))
    t = res.risk(by="station", bins=3, energy_threshold=2.0)
    ref = station_risk(
        PIECES, 3, ["wing", "fuselage", "nacelle"], ["nacelle"], energy_threshold=2.0, span=(1, 4)
    )
    pd.testing.assert_frame_equal(t, ref)
    assert set(t["component"]) >= {"wing", "fuselage", "nacelle", "all"}
    # the line's own [start, end], not the stations' range
    t6 = res.risk(by="station", bins=6)
    assert t6["station_lo"].min() == 1.0 and t6["station_hi"].max() == 4.0
    # risk() with no `by` is the tables as before
    assert hasattr(res.risk(), "outcomes")


def test_bad_by_and_no_line_are_named(small_wing_body):
    res = study_result(small_wing_body, ic.ShedSpec(line=LINE))
    with pytest.raises(ValueError, match=r"by = 'span': the risk is mapped by 'station'"):
        res.risk(by="span")
    with pytest.raises(ValueError, match=r"bins = 0"):
        res.risk(by="station", bins=0)
    one = study_result(small_wing_body, ic.ShedSpec(span_y=3.0))
    with pytest.raises(ValueError, match=r"risk\(by='station'\) needs a study shed along a line"):
        one.risk(by="station")
    old = StudyResult(res.spec, res.footprints.drop(columns="shed_station"))
    with pytest.raises(ValueError, match=r"no 'shed_station' column"):
        old.risk(by="station")


def test_figure_has_a_band_and_a_line_per_pair():
    t = station_risk(PIECES, 3, ["wing", "fuselage", "nacelle"], ["nacelle"], energy_threshold=2.0)
    fig = plots.risk_map_figure(t)
    names = [tr.name for tr in fig.data if tr.showlegend is not False]
    # one engine: its own row only; struck: all and each component that was struck
    assert names == [
        "ingested: nacelle",
        "struck",
        "struck: wing",
        "struck: fuselage",
        "energy>2 J",
    ]
    bands = [tr for tr in fig.data if tr.fill == "toself"]
    assert len(bands) == len(names)
    assert "zero in every bin: struck nacelle" in fig.layout.title.text
    assert fig.layout.xaxis.title.text.endswith(", m")
    assert "probability" in fig.layout.yaxis.title.text
    assert fig.layout.legend.orientation == "h" and fig.layout.legend.y < 0
    line = next(tr for tr in fig.data if tr.name == "ingested: nacelle")
    np.testing.assert_allclose(line.x, [1.5, 2.5, 3.5])
    np.testing.assert_allclose(line.y, [0.0, 1 / 3, 2 / 5])
    one = plots.risk_map_figure(t, quantities=[("struck", "nacelle")])
    assert [tr.name for tr in one.data if tr.showlegend is not False] == ["struck: nacelle"]
    with pytest.raises(ValueError, match=r"not in the table"):
        plots.risk_map_figure(t, quantities=[("struck", "htail")])
    assert "risk_map_figure" in plots.__all__


def test_cli_writes_risk_by_station(tmp_path, small_wing_body):
    from icecore.specs import save_toml
    from icecore.ui.cli import main

    spec = ic.StudySpec(
        aircraft=small_wing_body,
        n_trajectories=4,
        velocity_model="exact",
        shed=ic.ShedSpec(line=ic.ShedLineSpec(start=1.5, end=4.5)),
    )
    save_toml(spec, tmp_path / "line.toml")
    out = tmp_path / "out"
    assert main(["run", str(tmp_path / "line.toml"), "--out", str(out), "-n", "4"]) == 0
    t = pd.read_csv(out / "risk_by_station.csv")
    assert list(t.columns) == STATION_COLUMNS and not t.isna().any().any()
    assert t.drop_duplicates("station_lo")["n"].sum() == 4 and t["station_lo"].nunique() == 10
    assert (out / "risk_by_station.html").exists() and (out / "footprints.html").exists()


def test_figure_of_one_engine_of_two_draws_that_engine_alone():
    pieces = PIECES.replace({"component": {"nacelle": "nacelle_r"}})
    t = station_risk(pieces, 3, ["wing"], ["nacelle_r", "nacelle_l"])
    fig = plots.risk_map_figure(t)
    names = [tr.name for tr in fig.data if tr.showlegend is not False]
    assert [n for n in names if n.startswith("ingested")] == ["ingested: nacelle_r"]
    assert "ingested nacelle_l" in fig.layout.title.text
