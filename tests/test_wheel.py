"""The package works outside the source tree: ``python -m build`` gives a wheel and an
sdist that ``twine check`` accepts; the wheel holds every data file tracked under
``icecore/`` and the licence; installed into a fresh virtual environment, it runs from a
folder outside the clone (``icecore --version`` and a small ``icecore run``).

The venv sees the system site-packages (``--system-site-packages``) so that NumPy, Numba,
pandas... are not downloaded again; icecore itself comes from the wheel
(``--no-deps --ignore-installed``), and the test checks that is the copy imported.

It builds and compiles the kernels afresh (a minute or two), so it runs under CI=true (or
``ICECORE_TEST_WHEEL=1``) and is skipped otherwise.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CI = os.environ.get("CI", "").lower() in {"1", "true", "yes"}
WANTED = CI or os.environ.get("ICECORE_TEST_WHEEL") == "1"

pytestmark = pytest.mark.skipif(not WANTED, reason="set CI=true or ICECORE_TEST_WHEEL=1")

VERSION = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
SMALL_SPEC = """\
n_trajectories = 12
seed = 5
dt = 0.0005
velocity_model = "exact"

[wing]
n_chord = 18
n_span = 5
chord_spacing = "cosine"
span_spacing = "uniform"
"""


def _run(cmd, **kw) -> subprocess.CompletedProcess:
    out = subprocess.run(cmd, capture_output=True, text=True, **kw)
    assert out.returncode == 0, f"{cmd} failed ({out.returncode}):\n{out.stdout}\n{out.stderr}"
    return out


def _need(module: str) -> None:
    import importlib.util

    if importlib.util.find_spec(module) is None:
        if CI:
            pytest.fail(f"{module} is not installed (the test extra installs it)")
        pytest.skip(f"{module} is not installed")


@pytest.fixture(scope="module")
def dist(tmp_path_factory) -> Path:
    _need("build")
    out = tmp_path_factory.mktemp("dist")
    _run([sys.executable, "-m", "build", "--outdir", str(out), str(ROOT)], timeout=900)
    return out


def _data_files() -> list[str]:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    files = _run(["git", "ls-files", "icecore"], cwd=ROOT).stdout.split()
    return [f for f in files if not f.endswith(".py")]


def test_build_gives_a_wheel_and_an_sdist_that_twine_accepts(dist):
    _need("twine")
    wheels = sorted(dist.glob("*.whl"))
    sdists = sorted(dist.glob("*.tar.gz"))
    assert [w.name for w in wheels] == [f"icecore-{VERSION}-py3-none-any.whl"]
    assert [s.name for s in sdists] == [f"icecore-{VERSION}.tar.gz"]
    _run([sys.executable, "-m", "twine", "check", "--strict", *map(str, wheels + sdists)])


def test_wheel_holds_the_package_data_and_the_licence(dist):
    wheel = next(dist.glob("*.whl"))
    names = set(zipfile.ZipFile(wheel).namelist())
    missing = [f for f in _data_files() if f not in names]
    assert not missing, f"tracked data files missing from the wheel: {missing}"
    assert "icecore/sensitivity/default_factors.toml" in names
    assert any(
        n.endswith(".dist-info/licenses/LICENSE") or n.endswith(".dist-info/LICENSE") for n in names
    )
    assert not [n for n in names if n.startswith(("tests/", "pages/", "docs/", "examples/"))]
    assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")]


def test_sdist_holds_the_sources(dist):
    import tarfile

    sdist = next(dist.glob("*.tar.gz"))
    names = {n.split("/", 1)[1] for n in tarfile.open(sdist).getnames() if "/" in n}
    for f in [
        "pyproject.toml",
        "README.md",
        "LICENSE",
        "CHANGELOG.md",
        "CITATION.cff",
        *_data_files(),
    ]:
        assert f in names, f"{f} missing from the sdist"


def test_wheel_installs_and_runs_outside_the_clone(dist, tmp_path):
    wheel = next(dist.glob("*.whl"))
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], timeout=300)
    bindir = venv / ("Scripts" if os.name == "nt" else "bin")
    py = bindir / "python"
    _run(
        [
            str(py),
            "-m",
            "pip",
            "install",
            "-q",
            "--no-deps",
            "--no-index",
            "--ignore-installed",
            str(wheel),
        ],
        timeout=300,
    )
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {
        k: v for k, v in os.environ.items() if k not in {"PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME"}
    }
    env.update(
        PATH=f"{bindir}{os.pathsep}{env.get('PATH', '')}",
        NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"),
        PYTHONNOUSERSITE="1",
    )
    kw = dict(cwd=work, env=env)

    where = _run(
        [str(py), "-c", "import icecore, sys; print(icecore.__file__); print(icecore.__version__)"],
        **kw,
    ).stdout.split()
    assert Path(where[0]).resolve().is_relative_to(venv.resolve()), (
        f"imported {where[0]}, not the wheel's copy"
    )
    assert where[1] == VERSION

    assert _run([str(bindir / "icecore"), "--version"], **kw).stdout.strip() == f"icecore {VERSION}"

    # package data: the sensitivity factor set and the calibration targets load from the wheel
    _run(
        [
            str(py),
            "-c",
            "import icecore; "
            "from icecore.sensitivity import default_factors, default_factors_path; "
            "from icecore.sensitivity.calibrate import load_targets, thesis_targets_path; "
            "assert default_factors_path().is_relative_to(icecore.__path__[0]); "
            "assert len(default_factors()) > 5; "
            "assert load_targets(thesis_targets_path()).names",
        ],
        **kw,
    )

    (work / "small.toml").write_text(SMALL_SPEC)
    run = _run(
        [str(bindir / "icecore"), "run", "small.toml", "--out", "results"], timeout=900, **kw
    )
    assert "12 pieces" in run.stdout, run.stdout
    meta = json.loads((work / "results" / "meta.json").read_text())
    assert meta["icecore_version"] == VERSION
    for name in ("footprints.parquet", "footprints.csv", "footprints.html"):
        assert (work / "results" / name).is_file(), name
