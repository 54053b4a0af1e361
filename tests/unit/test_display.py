"""Notebook displays: rich reprs of specs, flows and results, StudyResult.plot (the app's
figures), and the tqdm progress bars of the runners."""

from __future__ import annotations

import numpy as np
import pytest

import icecore as ic
from icecore import plots
from icecore.progress import ProgressBar, interactive, progress_callback
from icecore.specs import SpecError
from icecore.ui import display

pretty = pytest.importorskip("IPython.lib.pretty").pretty

WING = ic.WingSpec(n_chord=12, n_span=3)  # small and explicit: independent of the default mesh


@pytest.fixture(scope="module")
def result():
    spec = ic.StudySpec(
        wing=WING, n_trajectories=60, inlet=ic.InletSpec(y=3.0, z=0.5, radius=0.6), t_end=0.5
    )
    return ic.run_study(spec, progress=False)


def test_spec_displays_the_case_and_marks_changes():
    spec = ic.StudySpec(wing=WING, n_trajectories=321)
    h = spec._repr_html_()
    assert display.case_line(spec) in h.replace("&#x27;", "'")
    assert "N = 321, seed 1" in h and "<b>n_trajectories = 321</b>" in h
    assert "<table" in h and "inlet" in h
    text = pretty(spec)
    assert text.splitlines()[0] == f"StudySpec: {display.case_line(spec)}"
    assert "n_trajectories = 321" in text
    assert repr(spec).startswith("StudySpec(wing=WingSpec(")  # pydantic's repr is kept
    # every spec gets a table, not just the study
    assert "sweep_deg" in ic.WingSpec(sweep_deg=12.0)._repr_html_()
    assert pretty(ic.FlowSpec(aoa_deg=7.0)).startswith("FlowSpec: 113 m/s, AOA 7°")


def test_html_is_escaped():
    pts = [(float(x), float(0.06 * np.sin(np.pi * x))) for x in np.linspace(1, 0, 6)] + [
        (float(x), float(-0.06 * np.sin(np.pi * x))) for x in np.linspace(0, 1, 6)[1:]
    ]
    wing = ic.WingSpec(airfoil='<img src=x onerror="alert(1)">', coordinates=pts)
    h = ic.StudySpec(wing=wing)._repr_html_()
    assert "<img" not in h and "&lt;img src=x onerror=&quot;alert(1)&quot;&gt;" in h


def test_flow_solution_display():
    sol = ic.solve_flow(WING, ic.FlowSpec())
    r = repr(sol)
    assert (
        r.startswith("FlowSolution(NACA0012 wing")
        and f"CL = {sol.cl:.4g}" in r
        and "array(" not in r
        and len(r) < 400
    )
    h = sol._repr_html_()
    for text in (
        f"{sol.mesh.n_panels:,} body",
        f"{sol.cl:.4g}",
        f"{sol.cdi:.4g}",
        f"{sol.cl_kutta_joukowski:.4g}",
    ):
        assert text in h
    assert pretty(sol).startswith("FlowSolution: NACA0012 wing")
    sphere = ic.solve_flow(ic.bodies.sphere(radius=1.0, n_theta=8, n_phi=16), ic.FlowSpec())
    assert "closed body of" in repr(sphere) and "closed body of" in sphere._repr_html_()


def test_result_display(result):
    counts = result.outcome_counts()
    crossed = result.crossed
    h = result._repr_html_()
    assert display.case_line(result.spec) in h and "(complete)" in h
    for name, n in counts.items():
        assert f">{name}<" in h and f">{n:,}<" in h
    assert f"{crossed['y'].mean():.4g}" in h and f"{crossed['z'].std():.4g}" in h
    from icecore.stats import ingestion_probability

    ing = ingestion_probability(*result.plane_coordinates(), 3.0, 0.5, 0.6)
    assert f"P = {100 * ing.p:.1f} %" in h and f"{ing.k} of {ing.n} pieces" in h
    assert "<details><summary>spec</summary>" in h and "StudySpec" in h
    r = repr(result)
    assert (
        r.startswith("StudyResult(")
        and f"{counts['crossed']} crossed" in r
        and "DataFrame" not in r
    )
    assert "outcomes: crossed" in pretty(result)
    none = ic.StudySpec(wing=WING, n_trajectories=5, t_end=0.2)
    assert "no inlet in the spec" in ic.run_study(none, progress=False)._repr_html_()


def test_cancelled_result_says_so():
    spec = ic.StudySpec(wing=WING, n_trajectories=100, t_end=0.2)
    res = ic.run_study(spec, progress=False, chunk_size=10, cancel=lambda: True)
    assert "cancelled: 0 of 100 pieces flew" in res._repr_html_() and "cancelled" in repr(res)


def _same(a, b):
    assert a.to_plotly_json() == b.to_plotly_json()


def test_plot_helpers_return_the_apps_figures(result):
    """The figures the app's Footprint and Statistics pages build, call for call."""
    spec = result.spec
    y, z = result.plane_coordinates()
    n = len(result.footprints)
    _same(result.plot.footprint(), plots.footprint_figure(result, wing=spec.wing, inlet=spec.inlet))
    _same(result.plot.density(), plots.density_figure(y, z, "heatmap", wing=spec.wing))
    _same(result.plot.density("surface"), plots.density_figure(y, z, "surface"))
    ns = display.pdf_sizes(n)
    assert ns == [50, 60]
    _same(result.plot.pdf("z"), plots.pdf_figure({f"N = {m:,}": z[:m] for m in ns}, axis="z"))
    s = result.stats(ns=display.convergence_sizes(n))
    _same(
        result.plot.convergence("y", "var"),
        plots.convergence_figure(s["convergence_y"], "var", coordinate="Y"),
    )
    _same(
        result.plot.convergence("z"),
        plots.convergence_figure(s["convergence_z"], "mean", coordinate="Z"),
    )
    _same(result.plot.ecdf("y"), plots.ecdf_figure(y, s["normal_y"], s["ks_y"], "Y, spanwise (m)"))
    _same(
        result.plot.ecdf("z"), plots.ecdf_figure(z, s["binormal_z"], s["ks_z"], "Z, vertical (m)")
    )
    with pytest.raises(ValueError, match="axis"):
        result.plot.pdf("x")


def test_trajectories_fly_the_studys_first_pieces(result):
    batch = result.plot.paths(8)
    first = result.footprints.iloc[:8]
    assert list(batch.outcome_names) == list(first["outcome"].astype(str))
    hit = (first["outcome"] == "crossed").to_numpy()
    np.testing.assert_allclose(batch.y[hit], first["y"].to_numpy()[hit], rtol=0, atol=1e-9)
    fig = result.plot.trajectories(8, "yz", batch=batch)
    assert "8 trajectories" in fig.layout.title.text and len(fig.data) >= 9


def test_convergence_sizes_match_the_app():
    assert display.convergence_sizes(1) == (1,)
    ns = display.convergence_sizes(5000)
    assert {50, 200, 500, 1000, 5000} <= set(ns) and ns[0] == 20 and ns == tuple(sorted(set(ns)))
    assert display.pdf_sizes(5000) == [500, 1000, 5000] and display.pdf_sizes(30) == [30]


# ----------------------------------------------------------------------------- progress
def test_progress_argument():
    assert not interactive()  # pytest is not an interactive session: no bar by default
    assert progress_callback(None) is None and progress_callback(False) is None
    cb = lambda done, total: None  # noqa: E731
    assert progress_callback(cb) is cb
    assert isinstance(progress_callback(True), ProgressBar)
    with pytest.raises(SpecError, match="progress"):
        progress_callback("yes")


def test_progress_bar_draws_set_up_and_pieces(capsys):
    spec = ic.StudySpec(wing=ic.WingSpec(n_chord=10, n_span=2), n_trajectories=40, t_end=0.3)
    ic.run_study(spec, progress=True, chunk_size=10)
    err = capsys.readouterr().err
    assert "Study set-up" in err and "2/2" in err and "40/40" in err


def test_progress_default_in_an_interactive_session(monkeypatch, capsys):
    import icecore.progress as pr

    monkeypatch.setattr(pr, "interactive", lambda: True)
    spec = ic.StudySpec(wing=WING, n_trajectories=20, t_end=0.3)
    ic.run_study(spec)
    assert "20/20" in capsys.readouterr().err
    calls = []
    ic.run_study(
        spec, progress=lambda d, n: calls.append((d, n)), chunk_size=8
    )  # a callback is still just called
    assert calls == [(0, 20), (8, 20), (16, 20), (20, 20)]
    assert "20/20" not in capsys.readouterr().err


def test_progress_bar_stages_without_a_run(capsys):
    bar = ProgressBar("Sweep")
    bar.stage("connecting", 0, 3)
    bar.stage("warming", 1, 3)
    bar(0, 10)
    bar(10, 10)
    bar(10, 10)  # late calls are harmless
    bar.close()
    err = capsys.readouterr().err
    assert "Sweep set-up" in err and "3/3" in err and "10/10" in err
