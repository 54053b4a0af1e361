"""Regenerate ``docs/_static/footprint.png``, the README's picture: the footprint map of the
thesis's Table 3.2 case (converged default mesh, 2,000 pieces, seed 1).

    python docs/_static/make_readme_figure.py

Needs the ``app`` extra (kaleido) and a Chromium for the PNG export; takes about a minute.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import icecore as ic
from icecore import plots

OUT = Path(__file__).resolve().parent / "footprint.png"


def main() -> None:
    ic.warmup()
    res = ic.run_study(ic.StudySpec(n_trajectories=2000, seed=1), progress=False)
    fig = plots.footprint_figure(res)
    fig.update_layout(width=900, height=520, margin=dict(l=60, r=20, t=60, b=50))
    with tempfile.TemporaryDirectory() as tmp:
        saved = plots.save_figure(fig, Path(tmp) / "footprint.html", png=True)
        pngs = [Path(f) for f in saved if str(f).endswith(".png")]
        if not pngs:
            raise SystemExit(f"no PNG written: {saved.png_skipped}")
        OUT.write_bytes(pngs[0].read_bytes())
    print(f"wrote {OUT} ({OUT.stat().st_size // 1024} kB)")


if __name__ == "__main__":
    main()
