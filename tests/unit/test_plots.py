"""icecore.plots: every builder returns a figure with the expected traces, on a real tiny
study (20 pieces) and its flow."""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go
import pytest

import icecore as ic
from icecore import plots
from icecore.montecarlo.sampling import sample
from icecore.specs import StudySpec, WingSpec

FAST = {"velocity_model": "exact"} if "velocity_model" in StudySpec.model_fields else {}


@pytest.fixture(scope="module")
def study():
    spec = StudySpec(
        wing=WingSpec.thesis_mesh(),
        n_trajectories=20,
        dt=5e-4,
        inlet=ic.InletSpec(y=3.0, z=0.5, radius=0.6),
        **FAST,
    )
    return ic.run_study(spec)


@pytest.fixture(scope="module")
def sol(study):
    return study.flow


@pytest.fixture(scope="module")
def batch(study, sol):
    spec = study.spec
    c = sample(spec, 0, 12)
    extra = {"velocity_model": spec.velocity_model} if FAST else {}
    return ic.simulate_batch(
        sol,
        spec.plate,
        c.position,
        c.velocity,
        c.euler_deg,
        c.omega,
        dt=spec.dt,
        t_end=spec.t_end,
        plane_x=spec.plane_x,
        sizes=c.sizes,
        masses=c.masses,
        paths=True,
        record_every=2,
        **extra,
    )


def types(fig):
    return [t.type for t in fig.data]


def names(fig):
    return [t.name or "" for t in fig.data]


def test_wing_figure_colours_every_panel_by_cp(sol):
    fig = plots.wing_figure(sol)
    assert isinstance(fig, go.Figure)
    mesh = fig.data[0]
    assert mesh.type == "mesh3d" and mesh.intensitymode == "cell"
    assert len(mesh.i) == 2 * sol.mesh.n_panels  # two triangles per panel
    np.testing.assert_allclose(np.asarray(mesh.intensity)[::2], sol.cp)
    assert fig.layout.scene.aspectmode == "manual"
    ratio = fig.layout.scene.aspectratio
    ranges = [np.ptp(fig.layout.scene[a].range) for a in ("xaxis", "yaxis", "zaxis")]
    np.testing.assert_allclose(
        [ratio.x, ratio.y, ratio.z], np.asarray(ranges) / max(ranges)
    )  # one scale on all axes
    plain = plots.wing_figure(sol, color=None, edges=False, shed_point=(-0.01, 3.0, 0.0))
    assert types(plain) == ["mesh3d", "scatter3d"] and plain.data[0].intensity is None


def test_section_cp_figure_has_one_closed_loop_per_station_and_reversed_axis(sol):
    fig = plots.section_cp_figure(sol, [0.5, 2.5, 4.5, 4.6])  # 4.6 is the 4.5 strip again
    assert types(fig) == ["scatter"] * 3
    assert names(fig) == ["y = 0.5 m", "y = 2.5 m", "y = 4.5 m"]
    for tr in fig.data:
        assert tr.x[0] == tr.x[-1] and tr.y[0] == tr.y[-1]
    assert fig.layout.yaxis.autorange == "reversed" and "Cp" in fig.layout.yaxis.title.text
    assert "x/c" in fig.layout.xaxis.title.text


def test_cl_alpha_figure_with_reference():
    fig = plots.cl_alpha_figure(
        [0, 4, 8], [0.0, 0.3, 0.6], reference={"lifting line": ([0, 8], [0.0, 0.62])}
    )
    assert types(fig) == ["scatter", "scatter"]
    assert "4.297 /rad" in fig.data[1].name  # slope of 0.6 over 8 deg
    assert fig.data[0].line.dash == "dot"
    with pytest.raises(ValueError, match="differ in length"):
        plots.cl_alpha_figure([0, 1], [0.0])


@pytest.mark.parametrize("view", ["3d", "xz", "yz"])
def test_trajectories_figure_styles_outcomes(sol, batch, view):
    fig = plots.trajectories_figure(sol, batch, view=view, max_paths=10, plane_x=6.5)
    outcomes = list(batch.outcome_names[:10])
    lines = [
        t
        for t in fig.data
        if getattr(t, "mode", None) == "lines" and t.legendgroup in plots.OUTCOME_COLORS
    ]
    assert len(lines) == 10
    for tr, name in zip(lines, outcomes):
        assert tr.legendgroup == name and tr.line.color == plots.OUTCOME_COLORS[name]
        assert tr.line.dash == plots.OUTCOME_DASH[name]
    assert sum(1 for t in lines if t.showlegend) == len(
        set(outcomes)
    )  # one legend entry per outcome
    if view == "3d":
        assert "mesh3d" in types(fig)
    else:
        assert any(
            t.line.color == plots.WING_COLOR for t in fig.data if t.type == "scatter"
        )  # the wing
        assert fig.layout.yaxis.scaleanchor == "x"


def test_trajectories_figure_needs_paths(sol, study):
    spec = study.spec
    c = sample(spec, 0, 2)
    b = ic.simulate_batch(
        sol,
        spec.plate,
        c.position,
        c.velocity,
        c.euler_deg,
        c.omega,
        dt=spec.dt,
        t_end=0.01,
        plane_x=6.5,
        **FAST,
    )
    with pytest.raises(ValueError, match="paths=True"):
        plots.trajectories_figure(sol, b)
    with pytest.raises(ValueError, match="view"):
        plots.trajectories_figure(sol, b, view="side")


def test_footprint_figure_single_with_wing_and_inlet(study):
    fig = plots.footprint_figure(study)
    crossed = study.crossed
    wing = [t for t in fig.data if t.line.color == plots.WING_COLOR]
    assert len(wing) == 1 and min(wing[0].x) == 0.0 and max(wing[0].x) == study.spec.wing.span
    pts = [t for t in fig.data if t.mode == "markers"]
    assert len(pts) == 1 and len(pts[0].x) == len(crossed)
    np.testing.assert_allclose(pts[0].x, crossed["y"])  # every coordinate, both axes
    np.testing.assert_allclose(pts[0].y, crossed["z"])
    inlet = [t for t in fig.data if t.fill == "toself"]
    assert (
        len(inlet) == 1 and "P = " in inlet[0].name
    )  # the ingestion probability with its interval
    assert fig.layout.yaxis.scaleanchor == "x"
    assert "(m)" in fig.layout.xaxis.title.text and "(m)" in fig.layout.yaxis.title.text
    assert f"{len(crossed)} of {len(study.footprints)}" in fig.layout.title.text
    bare = plots.footprint_figure(study, wing=False, inlet=False)
    assert types(bare) == ["scatter"]


def test_footprint_figure_overlay(study):
    fig = plots.footprint_figure(
        {"AOA 5°": study, "again": study}, wing=study.spec.wing, inlet=False
    )
    pts = [t for t in fig.data if t.mode == "markers"]
    assert [t.name.split(":")[0] for t in pts] == ["AOA 5°", "again"]
    assert pts[0].marker.color != pts[1].marker.color


@pytest.mark.parametrize("kind, trace", [("heatmap", "heatmap"), ("surface", "surface")])
def test_density_figure(study, kind, trace):
    y, z = study.plane_coordinates()  # NaN for pieces that did not cross
    fig = plots.density_figure(
        y, z, kind=kind, wing=study.spec.wing if kind == "heatmap" else None, grid_shape=(30, 20)
    )
    assert fig.data[0].type == trace
    d = np.asarray(fig.data[0].z)
    assert d.shape == (20, 30) and np.all(d >= 0)
    with pytest.raises(ValueError, match="kind"):
        plots.density_figure(y, z, kind="contour")


def test_pdf_figure_kdes_and_fits(study):
    y, z = study.plane_coordinates()
    fy = plots.pdf_figure({"N = 10": y[:10], "N = 20": y}, axis="y")
    assert (
        len(fy.data) == 3 and "normal fit" in fy.data[-1].name and fy.data[-1].line.dash == "dash"
    )
    fz = plots.pdf_figure({"all": z}, axis="z")
    assert "binormal fit" in fz.data[-1].name
    nofit = plots.pdf_figure(y, axis="y", fit=False)
    assert len(nofit.data) == 1
    tiny = plots.pdf_figure({"one": [1.0], "ok": y}, axis="y")
    assert any("too few" in a.text for a in tiny.layout.annotations)


def test_ecdf_figure_shows_ks_result(study):
    y, z = study.plane_coordinates()
    s = study.stats(ns=(10, 20))
    fig = plots.ecdf_figure(y, s["normal_y"], s["ks_y"], "Y (m)")
    assert types(fig) == ["scatter"] * 3 and fig.data[0].line.shape == "hv"
    assert f"D = {s['ks_y'].statistic:.4f}" in fig.layout.title.text
    fz = plots.ecdf_figure(z, s["binormal_z"], s["ks_z"], "Z (m)")
    assert "function 1" in fz.layout.title.text
    assert fz.layout.xaxis.title.text == "Z (m)"


@pytest.mark.parametrize("quantity", ["mean", "var"])
def test_convergence_figure_one_band_and_line_per_component(study, quantity):
    from icecore.stats import component_convergence, convergence_table

    y, z = study.plane_coordinates()
    ty = convergence_table(y, ns=(5, 10, 15, 20))
    fig = plots.convergence_figure(ty, quantity, coordinate="Y")
    assert [t.fill for t in fig.data] == ["toself", None]
    tz = component_convergence(z, ns=(5, 10, 20))
    fz = plots.convergence_figure(tz, quantity)
    groups = {t.legendgroup for t in fz.data}
    assert groups <= {"function 1", "function 2"} and len(fz.data) == 2 * len(groups)
    with pytest.raises(ValueError, match="lacks columns"):
        plots.convergence_figure(ty.drop(columns=["hw_mean", "hw_var"]), quantity)


def test_save_figure_shares_plotly_js(tmp_path, study):
    fig = plots.footprint_figure(study)
    a = plots.save_figure(fig, tmp_path / "figs" / "a.html")
    b = plots.save_figure(fig, tmp_path / "figs" / "b.html", png=True)
    assert a == [tmp_path / "figs" / "a.html"] and b[0] == tmp_path / "figs" / "b.html"
    assert (tmp_path / "figs" / "plotly.min.js").stat().st_size > 1_000_000  # written once, shared
    html = (tmp_path / "figs" / "a.html").read_text()
    assert 'src="plotly.min.js"' in html and len(html) < 500_000
    if len(b) == 1:  # no working kaleido: skipped, and said why (test_png_export checks a real one)
        assert b.png_skipped
    else:
        assert b[1].suffix == ".png" and b.png_skipped is None
    cdn = plots.save_figure(fig, tmp_path / "cdn.html", plotlyjs="cdn")
    assert not (tmp_path / "plotly.min.js").exists() and cdn.png_skipped is None


def _browser() -> str | None:
    """A Chromium/Chrome on PATH (kaleido renders with it), or None."""
    import shutil

    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable", "chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


def test_png_export_writes_a_real_png(tmp_path, study):
    import importlib.util
    import os

    missing = []
    if importlib.util.find_spec("kaleido") is None:
        missing.append("kaleido is not installed")
    if _browser() is None:
        missing.append("no chromium/chrome on PATH")
    if missing:
        reason = "PNG export not testable: " + "; ".join(missing)
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(reason + " (CI=true: the CI image must provide them)")
        pytest.skip(reason)
    fig = plots.footprint_figure(study)
    out = plots.save_figure(fig, tmp_path / "f.html", png=True, plotlyjs="cdn")
    assert out.png_skipped is None, out.png_skipped
    png = tmp_path / "f.png"
    assert out[-1] == png
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"  # PNG signature
    # IHDR: width and height as asked (1100 px x the figure height, scale 2)
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert width == 2200 and height == 2 * int(fig.layout.height or 600)
    assert 20_000 < len(data) < 10_000_000  # a rendered plot, not an empty canvas


def test_figure_html_is_standalone(study):
    html = plots.figure_html(plots.footprint_figure(study))
    assert "<html>" in html[:100] and len(html) > 1_000_000  # plotly.js inlined


class _FakeExporter:
    """Stands in for kaleido's browser: a PNG signature and the size asked for."""

    skipped = None

    def __init__(self, starts: list):
        starts.append(self)
        self.closed = False
        self.figures = 0

    def to_png(self, fig, width, height, scale):
        self.figures += 1
        return b"\x89PNG\r\n\x1a\n" + f"{width}x{height}@{scale}".encode()

    def close(self):
        self.closed = True


def test_png_exporter_starts_once_for_many_figures(tmp_path, monkeypatch):
    """A figure each starting its own browser cost seconds apiece (issue 19): inside one
    ``png_exporter`` block the exporter starts once, lazily, and is closed at the end."""
    starts: list[_FakeExporter] = []
    monkeypatch.setattr(plots.export, "_start_png_exporter", lambda: _FakeExporter(starts))
    fig = go.Figure(go.Scatter(x=[0, 1], y=[1, 0]))
    with plots.png_exporter():
        assert starts == []  # nothing started before a PNG is asked for
        with plots.png_exporter():  # nested: the outer one is shared
            outs = [plots.save_figure(fig, tmp_path / f"f{i}.html", png=True) for i in range(4)]
        outs.append(plots.save_figure(fig, tmp_path / "g.html", png=True))
    assert len(starts) == 1 and starts[0].figures == 5 and starts[0].closed
    assert all(
        o.png_skipped is None and o[-1].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for o in outs
    )
    # a lone figure outside a block: an exporter of its own, closed again
    plots.save_figure(fig, tmp_path / "h.html", png=True)
    assert len(starts) == 2 and starts[1].closed


def test_png_exporter_that_fails_to_start_skips_every_png_once(tmp_path, monkeypatch):
    class Broken(_FakeExporter):
        skipped = "kaleido failed: BrowserFailedError: no browser"

    starts: list = []
    monkeypatch.setattr(plots.export, "_start_png_exporter", lambda: Broken(starts))
    fig = go.Figure(go.Scatter(x=[0, 1], y=[1, 0]))
    with plots.png_exporter():
        outs = [plots.save_figure(fig, tmp_path / f"f{i}.html", png=True) for i in range(3)]
    assert len(starts) == 1  # not retried for every figure
    assert all(len(o) == 1 and o.png_skipped == Broken.skipped for o in outs)  # HTML only, said why


def test_sensitivity_report_figures_share_one_exporter(tmp_path, monkeypatch):
    """``write_report`` (``icecore sensitivity``) writes every figure's PNG with one exporter
    and reports each figure to ``progress``."""
    from icecore.sensitivity import Factor, FactorSet, sensitivity
    from icecore.sensitivity.report import report_figure_count, write_report

    starts: list[_FakeExporter] = []
    monkeypatch.setattr(plots.export, "_start_png_exporter", lambda: _FakeExporter(starts))
    factors = FactorSet((Factor("a", "dummy", 0.0, 1.0), Factor("b", "dummy", 0.0, 1.0)))
    res = sensitivity(lambda x: {"f": x[0] + 2 * x[1], "g": x[0] * x[1]}, factors, "morris", 4)
    calls = []
    report = write_report(res, tmp_path, png=True, progress=lambda d, n: calls.append((d, n)))
    n = report_figure_count(2)
    assert len(starts) == 1 and starts[0].figures == n == 3
    assert calls == [(k, n) for k in range(1, n + 1)]
    assert len(list((tmp_path / "figures").glob("*.png"))) == n
    assert "PNG skipped" not in report.read_text()
