"""One real-browser run: the app served on 127.0.0.1, Debian's chromium headless, a real
click on "Run study" (the default study with N = 100 through the URL's ``?n=``), the
footprint checked and a screenshot saved as ``artifacts/footprint_page.png``."""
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

pytestmark = [
    pytest.mark.skipif(not os.path.exists(B.CHROMIUM), reason=f"{B.CHROMIUM} is absent (apt-get install chromium) - the real-browser test needs Debian's chromium"),
    pytest.mark.skipif(importlib.util.find_spec("websockets") is None, reason="the websockets package is absent (the DevTools protocol runs over it)"),
]


def test_default_study_in_a_real_browser(kernels):
    ARTIFACTS.mkdir(exist_ok=True)
    shot = ARTIFACTS / "footprint_page.png"
    if shot.exists():
        shot.unlink()
    with B.AppServer(log=ARTIFACTS / "streamlit_browser_test.log") as server, B.Browser(1400, 2200) as browser:
        result = B.run_footprint(server, browser, n=100, shot=shot, timeout=240)
    (ARTIFACTS / "browser_test.json").write_text(json.dumps(result, indent=1))
    assert result["exceptions"] == 0 and not result["dialogs"], result
    title = result["titles"][0]
    assert re.match(r"Footprint at x = 6\.5 m: \d+ of 100 pieces crossed", title), title
    assert any(t.startswith("Density P(Y, Z) of ") for t in result["titles"][1:])
    assert "Pieces  100" in result["metrics"]
    assert shot.stat().st_size > 50_000  # a real picture, not a blank page
