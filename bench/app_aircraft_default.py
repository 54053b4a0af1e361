"""The Aircraft page's own default in a real browser: a fresh server, Debian's chromium
(``tests/app/browser.py``), the default preset (``aft_engine_jet()``), a real click on
**Solve**, then on **Run study** with the form as it opens (the study along the wing's
whole leading edge).  Prints the click-to-idle times, the projection the page showed
before the click, whether the run started (under the cap) and the figures it drew, with
the machine probe (``_probe.py``) before and after; saves a screenshot as
``artifacts/aircraft_default.png``::

    python bench/app_aircraft_default.py
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from _probe import probed

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "app"))
import browser as B  # noqa: E402

CAPTIONS = (
    "[...document.querySelectorAll('[data-testid=\"stCaptionContainer\"]')].map(c => c.innerText)"
)
WARNINGS = "[...document.querySelectorAll('[data-testid=\"stAlert\"]')].map(a => a.innerText)"
TITLES = "[...document.querySelectorAll('.js-plotly-plot .gtitle')].map(t => t.textContent)"


def main() -> None:
    out = ROOT / "artifacts"
    out.mkdir(exist_ok=True)
    with (
        B.AppServer(log=out / "streamlit_aircraft_default.log") as server,
        B.Browser(1400, 3000) as browser,
    ):
        browser.navigate(f"{server.url}/")
        browser.wait_for("!!" + B.NAV_LINK.format(path="airplane"), timeout=600)
        browser.wait_for(f"!({B.RUNNING})", timeout=600, what="the first page")
        browser.click(B.NAV_LINK.format(path="airplane"))
        browser.wait_for("!!" + B.BUTTON.format(label="Solve"), timeout=600, what="Solve")
        browser.wait_for(f"!({B.RUNNING})", timeout=600, what="the mesh")
        t0 = time.perf_counter()
        browser.click(B.BUTTON.format(label="Solve"))
        browser.wait_for("!!" + B.BUTTON.format(label="Run study"), timeout=900, what="the form")
        browser.wait_for(f"!({B.RUNNING})", timeout=900, what="the solve")
        solve_s = time.perf_counter() - t0
        projected = [c for c in browser.evaluate(CAPTIONS) if c.startswith("Releases")]
        t0 = time.perf_counter()
        browser.click(B.BUTTON.format(label="Run study"))
        # the end: the coloured leading edge drawn, or the refusal (the status widget
        # can be missing for a moment while the run's flight is polled)
        browser.wait_for(
            B.PLOT_TITLED.format(prefix="Shed line coloured by")
            + " || document.body.innerText.includes('Not started')",
            timeout=900,
            interval=0.1,
            what="the study's figures or its refusal",
        )
        browser.wait_for(f"!({B.RUNNING})", timeout=900, interval=0.1, what="the page")
        study_s = time.perf_counter() - t0
        time.sleep(2.0)  # let plotly draw the 3D figures before the screenshot
        refused = [w for w in browser.evaluate(WARNINGS) if "Not started" in w]
        titles = browser.evaluate(TITLES)
        errors = browser.evaluate(B.EXCEPTIONS)
        browser.screenshot(out / "aircraft_default.png")
    print(f"Solve, click to idle: {solve_s:.1f} s")
    print(f"before Run study: {projected}")
    print(f"Run study, click to idle: {study_s:.1f} s; refused: {refused or 'no'}")
    print(f"figures: {titles}")
    print(f"exceptions on the page: {errors}; load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    with probed():
        main()
