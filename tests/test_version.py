"""One version: pyproject's ``[project] version``, read back through importlib.metadata, is
``icecore.__version__``, what ``icecore --version`` prints, what every saved result's
metadata records, and what the app's sidebar shows."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from importlib.metadata import version
from pathlib import Path

import pytest

import icecore as ic
from icecore.specs import StudySpec, WingSpec

ROOT = Path(__file__).resolve().parents[1]


def test_version_is_single_sourced():
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert ic.__version__ == version("icecore") == declared
    assert "__version__" in ic.__all__
    changelog = (ROOT / "CHANGELOG.md").read_text()
    assert f"## {declared}" in changelog, "CHANGELOG.md has no entry for this version"
    cff = (ROOT / "CITATION.cff").read_text()
    assert f"\nversion: {declared}\n" in cff, "CITATION.cff cites another version"


def test_cli_version():
    out = subprocess.run(
        [sys.executable, "-m", "icecore.ui.cli", "--version"], capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == f"icecore {ic.__version__}"


def test_saved_study_records_the_version(tmp_path):
    spec = StudySpec(n_trajectories=6, dt=5e-4, seed=3, wing=WingSpec.thesis_mesh())
    res = ic.run_study(spec, results_dir=tmp_path / "run", progress=False)
    res.save(tmp_path / "saved")
    meta = json.loads((tmp_path / "saved" / "meta.json").read_text())
    assert meta["icecore_version"] == ic.__version__
    run = json.loads((tmp_path / "run" / "run.json").read_text())
    assert run["icecore_version"] == ic.__version__
    ic.load_study(tmp_path / "saved")  # still loads


def test_sidebar_shows_the_version():
    pytest.importorskip("streamlit")
    from streamlit.testing.v1 import AppTest

    ic.warmup()
    at = AppTest.from_file(str(ROOT / "streamlit_app.py"), default_timeout=120).run()
    assert not at.exception, [e.value for e in at.exception]
    assert any(f"icecore {ic.__version__}" in c.value for c in at.sidebar.caption)
