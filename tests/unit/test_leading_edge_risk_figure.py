"""``plots.leading_edge_risk_figure``: the shed line on the aircraft in 3D, each station
bin coloured by its probability, on the hand-made footprints of ``test_station_risk``
(12 pieces along [1, 4] m of the small test aircraft's wing; no flight)."""

from types import SimpleNamespace

import numpy as np
import pytest
from test_station_risk import LINE, PIECES, study_result

import icecore as ic
from icecore import plots
from icecore.geometry.aircraft import aircraft_mesh


def traces(fig, kind):
    return [t for t in fig.data if t.type == kind]


def test_each_bin_is_drawn_along_its_stretch_of_the_edge_in_its_colour(small_wing_body):
    res = study_result(small_wing_body, ic.ShedSpec(line=LINE))
    fig = plots.leading_edge_risk_figure(res, "ingested", "nacelle", bins=3)
    line, mids = traces(fig, "scatter3d")
    # 3 bins: none of 4 ingested in [1, 2), 1 of 3 in [2, 3), 2 of 5 in [3, 4]
    colours = np.asarray(line.line.color, dtype=float).reshape(3, -1)
    assert np.allclose(colours, [[0.0], [1 / 3], [0.4]])
    assert line.line.cmin == 0.0 and line.line.cmax == pytest.approx(0.4)
    assert "P(ingested: nacelle)" in line.line.colorbar.title.text
    # the points of a bin lie on its stretch of the leading edge (an unswept wing at y = 0:
    # y is the station), moved the shed offset upstream of it
    y = np.asarray(line.y, dtype=float).reshape(3, -1)
    for (lo, hi), row in zip([(1, 2), (2, 3), (3, 4)], y, strict=True):
        assert row.min() == pytest.approx(lo) and row.max() == pytest.approx(hi)
    assert np.all(np.asarray(line.x, dtype=float) < 0.0)
    # the hover of each bin's middle: its stations, k / n and the interval
    custom = np.asarray(mids.customdata, dtype=float)
    assert custom[:, :4].tolist() == [[1, 2, 0, 4], [2, 3, 1, 3], [3, 4, 2, 5]]
    assert np.all(custom[:, 4] <= [0.0, 1 / 3, 0.4]) and np.all(custom[:, 5] >= [0.0, 1 / 3, 0.4])
    assert "3 bins, 12 pieces" in fig.layout.title.text
    assert not traces(fig, "mesh3d")  # no flow: the line alone


def test_the_aircraft_is_drawn_around_the_line_and_any_pair_can_be_coloured(small_wing_body):
    res = study_result(small_wing_body, ic.ShedSpec(line=LINE))
    flow = SimpleNamespace(mesh=aircraft_mesh(small_wing_body))
    table = res.risk(by="station", bins=3, energy_threshold=2.0)
    fig = plots.leading_edge_risk_figure(res, "energy>2 J", flow=flow, table=table)
    (surface,) = traces(fig, "mesh3d")
    assert len(surface.x) == len(flow.mesh.vertices)
    line = traces(fig, "scatter3d")[0]
    # above 2 J: 2 of 4 in [1, 2), 1 of 3 in [2, 3), 1 of 5 in [3, 4]
    p = np.asarray(line.line.color, dtype=float).reshape(3, -1)[:, 0]
    assert np.allclose(p, [2 / 4, 1 / 3, 1 / 5])
    assert fig.layout.scene.xaxis.title.text == "x (m)"


def test_bad_pairs_and_a_study_without_a_line_are_named(small_wing_body):
    res = study_result(small_wing_body, ic.ShedSpec(line=LINE))
    with pytest.raises(ValueError, match=r"\('ingested', 'engine_9'\) is not in the risk table"):
        plots.leading_edge_risk_figure(res, "ingested", "engine_9", bins=3)
    one = study_result(small_wing_body, ic.ShedSpec(span_y=3.0))
    with pytest.raises(ValueError, match="needs a study shed along a line"):
        plots.leading_edge_risk_figure(one)
    assert len(PIECES) == 12
