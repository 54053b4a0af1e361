"""`icecore reproduce` end to end on tiny studies: the report has every section and table."""

from icecore import plots
from icecore.reproduce import FIGURES_PER_SET, THESIS, reproduce


class _FakeExporter:
    """Stands in for kaleido's browser (no browser needed): counts starts and figures."""

    skipped = None

    def __init__(self, starts: list):
        starts.append(self)
        self.figures = 0

    def to_png(self, fig, width, height, scale):
        self.figures += 1
        return b"\x89PNG\r\n\x1a\n"

    def close(self):
        pass


def test_reproduce_smoke(tmp_path, monkeypatch):
    starts: list[_FakeExporter] = []
    monkeypatch.setattr(plots, "_start_png_exporter", lambda: _FakeExporter(starts))
    seen: dict[str, tuple[int, int]] = {}
    report = reproduce(
        tmp_path,
        png=True,
        n_convergence=60,
        n_series=20,
        dt=1e-3,
        velocity_model="exact",
        progress=lambda label, d, n: seen.__setitem__(label, (d, n)),
    )
    # every PNG of the report from one exporter (one browser start), and the figures are
    # counted in the progress display after the studies
    n_figs = 4 * FIGURES_PER_SET  # two convergence cases, the AOA and the sweep series
    assert len(starts) == 1 and starts[0].figures == n_figs
    assert seen["figures"] == (n_figs, n_figs) and list(seen)[-1] == "figures"
    assert len(list(tmp_path.glob("*.png"))) == n_figs
    text = report.read_text()
    for heading in (
        "convergence in N",
        "Effect of angle of attack",
        "Effect of sweep",
        "Labelled variant",
        "Why the numbers differ",
    ):
        assert heading in text
    # the thesis's published means sit beside icecore's in the comparison table
    assert f"{THESIS[0.0]['z_mean2'][500]:.4g}" not in text  # N = 500 > 60 is not compared
    assert "| P(Y) mean, m | 50 | 2.851 |" in text
    assert (tmp_path / "sweep0_footprints.html").exists() and (tmp_path / "plotly.min.js").exists()
