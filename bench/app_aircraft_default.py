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
from pathlib import Path

from _probe import probed

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "app"))
import browser as B  # noqa: E402


def main() -> None:
    out = ROOT / "artifacts"
    out.mkdir(exist_ok=True)
    with (
        B.AppServer(log=out / "streamlit_aircraft_default.log") as server,
        B.Browser(1400, 3000) as browser,
    ):
        r = B.run_aircraft_default(server, browser, shot=out / "aircraft_default.png")
    print(f"Solve, click to idle: {r['solve_s']:.1f} s")
    print(f"before Run study: {r['projected']}")
    print(f"Run study, click to idle: {r['study_s']:.1f} s; refused: {r['refused'] or 'no'}")
    print(f"figures: {r['titles']}")
    print(f"exceptions on the page: {r['exceptions']}; load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    with probed():
        main()
