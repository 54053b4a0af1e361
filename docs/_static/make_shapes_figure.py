"""Regenerate ``docs/_static/shapes_footprints.png``: the default case's footprints with
each ice shape, side by side, from the same release points (1,000 pieces a shape, seed 1,
the converged default mesh; the shapes of ``examples/06_ice_shapes.ipynb``).

    python docs/_static/make_shapes_figure.py

Needs the ``app`` extra (kaleido) and a Chromium for the PNG export; prints the table of
outcomes the physics page quotes.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from plotly.subplots import make_subplots

import icecore as ic
from icecore import plots

OUT = Path(__file__).resolve().parent / "shapes_footprints.png"
PIECES = {
    "plate 212 × 106 × 2 mm, 7.6 g": ic.PlateSpec(),
    "sphere d 30 mm, 12.7 g": ic.ChunkSpec(diameter=0.03),
    "rod 60 × d 10 mm, 4.2 g": ic.RodSpec(length=0.06, diameter=0.01),
    "disc d 100 × 3 mm, 21.2 g": ic.DiscSpec(diameter=0.1, thickness=0.003),
}


def main() -> None:
    ic.warmup()
    base = ic.StudySpec(n_trajectories=1000, seed=1, inlet=ic.InletSpec(y=3.0, z=0.5, radius=0.5))
    fig = make_subplots(rows=1, cols=4, subplot_titles=list(PIECES), shared_yaxes=True)
    for k, (label, piece) in enumerate(PIECES.items(), 1):
        res = ic.run_study(base.replace(plate=piece), progress=False)
        f = res.footprints
        c = f[f["outcome"] == "crossed"]
        ing = res.stats(ns=(1000,))["ingestion"]
        print(
            f"| {label} | {len(c)} | {(f['outcome'] == 'struck').sum()} | "
            f"{ing.p:.3f} ({ing.low:.3f}–{ing.high:.3f}) |"
        )
        one = plots.footprint_figure(res)
        for trace in one.data:
            trace.showlegend = False
            fig.add_trace(trace, row=1, col=k)
        fig.update_xaxes(title_text="y, m", row=1, col=k)
    fig.update_yaxes(title_text="z, m", row=1, col=1)
    fig.update_layout(width=1400, height=480, margin=dict(l=60, r=20, t=60, b=50))
    with tempfile.TemporaryDirectory() as tmp:
        saved = plots.save_figure(fig, Path(tmp) / "shapes.html", png=True)
        pngs = [Path(f) for f in saved if str(f).endswith(".png")]
        if not pngs:
            raise SystemExit(f"no PNG written: {saved.png_skipped}")
        OUT.write_bytes(pngs[0].read_bytes())
    print(f"wrote {OUT} ({OUT.stat().st_size // 1024} kB)")


if __name__ == "__main__":
    main()
