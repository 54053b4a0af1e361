"""`icecore reproduce` end to end on tiny studies: the report has every section and table."""

from icecore import AircraftSpec, FuselageSpec, SurfaceSpec, WingSpec, plots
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


def _tiny_wing_body() -> AircraftSpec:
    """A coarse wing through a coarse fuselage and a small nacelle at the inlet disc (a few
    hundred panels: the test's body solve takes seconds, not the thesis wing-body's 25 s)."""
    return AircraftSpec(
        components=[
            SurfaceSpec(name="wing", wing=WingSpec(mirror=True, n_chord=16, n_span=3)),
            FuselageSpec(
                position=(-4.0, 0.0, 0.0),
                length=14.0,
                width=1.6,
                height=1.6,
                nose_length=2.0,
                tail_length=5.0,
                n_axial=12,
                n_around=8,
            ),
        ]
    )


def test_reproduce_smoke(tmp_path, monkeypatch):
    starts: list[_FakeExporter] = []
    monkeypatch.setattr(plots.export, "_start_png_exporter", lambda: _FakeExporter(starts))
    seen: dict[str, tuple[int, int]] = {}
    report = reproduce(
        tmp_path,
        png=True,
        n_convergence=60,
        n_series=20,
        dt=1e-3,
        velocity_model="exact",
        n_body=20,
        body=_tiny_wing_body(),
        progress=lambda label, d, n: seen.__setitem__(label, (d, n)),
    )
    # every PNG of the report from one exporter (one browser start), and the figures are
    # counted in the progress display after the studies
    n_figs = 5 * FIGURES_PER_SET  # two convergence cases, the AOA and sweep series, the body
    assert len(starts) == 1 and starts[0].figures == n_figs
    assert seen["figures"] == (n_figs, n_figs) and list(seen)[-1] == "figures"
    assert len(list(tmp_path.glob("*.png"))) == n_figs
    text = report.read_text()
    for heading in (
        "convergence in N",
        "Effect of angle of attack",
        "Effect of sweep",
        "Labelled variant",
        "Effect of the body",
        "Why the numbers differ",
    ):
        assert heading in text
    # the thesis's published means sit beside icecore's in the comparison table
    assert f"{THESIS[0.0]['z_mean2'][500]:.4g}" not in text  # N = 500 > 60 is not compared
    assert "| P(Y) mean, m | 50 | 2.851 |" in text
    assert (tmp_path / "sweep0_footprints.html").exists() and (tmp_path / "plotly.min.js").exists()
    # the body's comparison: outcomes with intervals, moments with standard errors, fits, KS
    assert "| crossed | " in text and "P(Y) normal fit" in text and "two-sample KS of z" in text
    assert (tmp_path / "body_pz.html").exists()
