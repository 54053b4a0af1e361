"""CI cannot go green without its browser test: with no browser on PATH the real-browser
test skips on a workstation but fails under ``CI=true`` (which ``.ci/run`` exports)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
#: Tests in test_browser.py (the default study, the hostile uploads): each must skip or fail.
BROWSER_TESTS = (ROOT / "tests" / "app" / "test_browser.py").read_text().count("\ndef test_")


@pytest.mark.parametrize("ci", ["true", ""])
def test_missing_browser_fails_only_under_ci(tmp_path, ci):
    env = {k: v for k, v in os.environ.items() if k != "CI"}
    env["PATH"] = str(tmp_path)  # an empty folder: no chromium, no chromium-browser
    if ci:
        env["CI"] = ci
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-rfs",
            "-p",
            "no:cacheprovider",
            "tests/app/test_browser.py",
        ],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    out = p.stdout + p.stderr
    n = BROWSER_TESTS
    assert "no browser on PATH" in out, out[-3000:]
    if ci:
        assert (
            p.returncode != 0
            and f"{n} error{'s' if n > 1 else ''}" in out
            and "CI=true: the browser test must run" in out
        ), out[-3000:]
    else:
        assert p.returncode == 0 and f"{n} skipped" in out, out[-3000:]
