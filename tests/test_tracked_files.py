"""Nothing built is tracked: no egg-info, wheels, sdists, build folders, bytecode, notebook
checkpoints, docs builds or results folders in ``git ls-files``."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Paths (relative, "/"-separated) that are build or run output, never source.
BUILD_OUTPUT = [
    r"(^|/)[^/]+\.egg-info(/|$)",
    r"(^|/)__pycache__/",
    r"\.py[cod]$",
    r"\.(whl|nbi|nbc)$",
    r"(^|/)\.ipynb_checkpoints/",
    r"(^|/)\.pytest_cache/",
    r"(^|/)\.hypothesis/",
    r"^(dist|build)/",
    r"^docs/_build/",
    r"^docs/(tutorials|api)/",
    r"^docs/_static/plotly\.min\.js$",
    r"^examples/sweep-results/",
    r"^(results|artifacts)/",
]


def _tracked() -> list[str]:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    out = subprocess.run(
        ["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True
    ).stdout.decode()
    return [p for p in out.split("\0") if p]


def test_no_build_output_is_tracked():
    pattern = re.compile("|".join(BUILD_OUTPUT))
    tracked = _tracked()
    assert "pyproject.toml" in tracked
    bad = [p for p in tracked if pattern.search(p)]
    assert not bad, f"build output tracked (git rm -r --cached it): {bad}"


@pytest.mark.parametrize(
    "path",
    [
        "icecore.egg-info/PKG-INFO",
        "dist/icecore-0.1.0-py3-none-any.whl",
        "docs/_build/html/index.html",
        "examples/sweep-results/aoa5_sweep0/meta.json",
        "icecore/__pycache__/specs.cpython-311.pyc",
    ],
)
def test_build_output_is_ignored(path):
    """The same outputs are in .gitignore, so a run or a build leaves git status clean."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    r = subprocess.run(["git", "check-ignore", "-q", "--no-index", path], cwd=ROOT)
    assert r.returncode == 0, f"{path} is not ignored by .gitignore"
