"""Real-browser runs: the app served on 127.0.0.1, Debian's chromium headless, a real
click on "Run study" (the default study with N = 100 through the URL's ``?n=``), the
footprint checked and a screenshot saved as ``artifacts/footprint_page.png``; hostile
uploads; and (slow) the Aircraft page's own default: Solve on its preset, then its
default study along the whole leading edge, which must start under the default cap."""

from __future__ import annotations

import importlib.util
import json
import os
import re
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import browser as B  # noqa: E402  (tests/app/browser.py: the DevTools driver)

ARTIFACTS = B.ROOT / "artifacts"

IN_CI = os.environ.get("CI", "").lower() == "true"


@pytest.fixture(scope="session", autouse=True)
def browser_available():
    """Skip where the browser cannot run; under ``CI=true`` (set by ``.ci/run``) fail
    instead, so CI cannot go green without its one real-browser test.

    Session scope: pytest sets up wider-scoped fixtures first, so as a function fixture
    this ran only after the session's ``kernels`` warm-up (tens of seconds) that a test
    without a browser never uses; each test still skips or errors on its own."""
    missing = []
    if B.CHROMIUM is None:
        missing.append(
            f"no browser on PATH (looked for {', '.join(B.CHROMIUM_NAMES)}; apt-get install chromium)"
        )
    if importlib.util.find_spec("websockets") is None:
        missing.append("the websockets package is absent (the DevTools protocol runs over it)")
    if missing:
        (pytest.fail if IN_CI else pytest.skip)(
            "; ".join(missing) + (" - CI=true: the browser test must run" if IN_CI else "")
        )


def test_default_study_in_a_real_browser(kernels):
    ARTIFACTS.mkdir(exist_ok=True)
    shot = ARTIFACTS / "footprint_page.png"
    if shot.exists():
        shot.unlink()
    with (
        B.AppServer(log=ARTIFACTS / "streamlit_browser_test.log") as server,
        B.Browser(1400, 2200) as browser,
    ):
        result = B.run_footprint(server, browser, n=100, shot=shot, timeout=240)
    (ARTIFACTS / "browser_test.json").write_text(json.dumps(result, indent=1))
    assert result["exceptions"] == 0 and not result["dialogs"], result
    title = result["titles"][0]
    assert re.match(r"Footprint at x = 6\.5 m: \d+ of 100 pieces crossed", title), title
    assert any(t.startswith("Density P(Y, Z) of ") for t in result["titles"][1:])
    assert "Pieces  100" in result["metrics"]
    assert shot.stat().st_size > 50_000  # a real picture, not a blank page


def test_hostile_uploads_are_messages_in_a_real_browser(kernels, tmp_path):
    """Each hostile file, uploaded for real into the sidebar's spec uploader and airfoil
    uploader, gives its own clear message next to the uploader, and never a traceback."""
    files = B.hostile_files(tmp_path)
    with (
        B.AppServer(log=ARTIFACTS / "streamlit_upload_test.log") as server,
        B.Browser(1400, 1600) as browser,
    ):
        rows = B.try_uploads(server, browser, files)
        shot = browser.screenshot(ARTIFACTS / "hostile_uploads.png")
    (ARTIFACTS / "hostile_uploads.json").write_text(json.dumps(rows, indent=1))
    assert [r["file"] for r in rows] == [p.name for p, _ in files["spec"] + files["airfoil"]]
    for r in rows:
        assert r["shown"], r
        assert r["exceptions"] == 0 and not r["traceback"], r
    assert shot.stat().st_size > 10_000


@pytest.mark.slow
def test_aircraft_page_runs_its_default_after_solve_in_a_real_browser(kernels):
    """The default preset (``aft_engine_jet()``, 9,432 panels) on a fresh server: Solve,
    then Run study as the form opens; neither is refused by the run cap, and the risk
    map, the coloured leading edge and the hit map are drawn.  A minute or two here."""
    ARTIFACTS.mkdir(exist_ok=True)
    with (
        B.AppServer(log=ARTIFACTS / "streamlit_aircraft_test.log") as server,
        B.Browser(1400, 3000) as browser,
    ):
        r = B.run_aircraft_default(server, browser, shot=ARTIFACTS / "aircraft_default.png")
    (ARTIFACTS / "aircraft_default.json").write_text(json.dumps(r, indent=1))
    assert r["exceptions"] == 0 and not r["refused"], r
    assert r["projected"] and "new flow" not in r["projected"][0], r
    titles = r["titles"]
    assert any(t.startswith("Risk along the leading edge of wing") for t in titles), titles
    assert any(
        t.startswith("Shed line coloured by P(ingested): 10 bins, 1,000 pieces") for t in titles
    ), titles
    assert any(t.endswith("of 1000 pieces") for t in titles), titles  # the hit map
