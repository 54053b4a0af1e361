"""The package works outside the source tree: ``python -m build`` gives a wheel and an
sdist that ``twine check`` accepts; the wheel holds every data file tracked under
``icecore/`` and the licence; installed into a fresh virtual environment, it runs from a
folder outside the clone (``icecore --version`` and a small ``icecore run``).

The venv sees the system site-packages (``--system-site-packages``) so that NumPy, Numba,
pandas... are not downloaded again; icecore itself comes from the wheel
(``--no-deps --ignore-installed``), and the test checks that is the copy imported.

It builds and compiles the kernels afresh (two to three minutes on one core), so it runs
under CI=true (or ``ICECORE_TEST_WHEEL=1``) and is skipped otherwise; in a session that
collects this module the steps start in the background as soon as the tests are
collected (:class:`_Outside`, ``tests/conftest.py``).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import threading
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
WHERE = "import icecore, sys; print(icecore.__file__); print(icecore.__version__)"
DATA = (
    "import icecore; "
    "from icecore.sensitivity import default_factors, default_factors_path; "
    "from icecore.sensitivity.calibrate import load_targets, thesis_targets_path; "
    "assert default_factors_path().is_relative_to(icecore.__path__[0]); "
    "assert len(default_factors()) > 5; "
    "assert load_targets(thesis_targets_path()).names"
)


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


class _Outside:
    """The wheel built, installed into a fresh virtual environment and run from a folder
    outside the clone: one subprocess after another, in a thread of its own.

    The session starts it as soon as it has collected this module (``tests/conftest.py``),
    so that the wheel's kernels, compiled afresh for the installed copy (some two to three
    minutes on one core), compile beside the session's own first compilation instead of
    after the rest of the suite.  The tests wait for the steps they check.
    """

    STEPS = ("build", "venv", "install", "where", "version", "data", "run")

    def __init__(self, base: Path):
        self.base = base
        self.dist = base / "dist"
        self.venv = base / "venv"
        self.bindir = self.venv / ("Scripts" if os.name == "nt" else "bin")
        self.work = base / "elsewhere"
        self.results: dict[str, subprocess.CompletedProcess | BaseException] = {}
        self.done = {name: threading.Event() for name in self.STEPS}
        self.thread = threading.Thread(target=self._all, name="wheel-outside", daemon=True)

    def _commands(self):
        py = str(self.bindir / "python")
        env = {
            k: v
            for k, v in os.environ.items()
            if k not in {"PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME"}
        }
        env.update(
            PATH=f"{self.bindir}{os.pathsep}{env.get('PATH', '')}",
            NUMBA_CACHE_DIR=str(self.base / "numba-cache"),
            PYTHONNOUSERSITE="1",
        )
        out = dict(cwd=self.work, env=env)
        wheel = lambda: str(next(self.dist.glob("*.whl")))  # noqa: E731
        yield "build", [sys.executable, "-m", "build", "--outdir", str(self.dist), str(ROOT)], {}
        yield "venv", [sys.executable, "-m", "venv", "--system-site-packages", str(self.venv)], {}
        yield "install", lambda: [py, "-m", "pip", "install", "-q", "--no-deps", "--no-index",
                                  "--ignore-installed", wheel()], {}  # fmt: skip
        yield "where", [py, "-c", WHERE], out
        yield "version", [str(self.bindir / "icecore"), "--version"], out
        yield "data", [py, "-c", DATA], out
        yield "run", [str(self.bindir / "icecore"), "run", "small.toml", "--out", "results"], out

    def _all(self) -> None:
        failed = None
        try:
            self.work.mkdir(parents=True, exist_ok=True)
            (self.work / "small.toml").write_text(SMALL_SPEC)
            for name, cmd, kw in self._commands():
                if failed is None:
                    try:
                        cmd = cmd() if callable(cmd) else cmd
                        self.results[name] = subprocess.run(
                            cmd, capture_output=True, text=True, timeout=900, **kw
                        )
                        if self.results[name].returncode != 0:
                            failed = name
                    except BaseException as exc:  # kept for the test that waits for it
                        self.results[name], failed = exc, name
                else:
                    self.results[name] = RuntimeError(f"not run: the {failed} step failed")
                self.done[name].set()
        finally:
            for event in self.done.values():
                event.set()

    def result(self, name: str) -> subprocess.CompletedProcess:
        """The step's finished process (waiting for it), asserted successful."""
        assert self.done[name].wait(timeout=1800), f"the wheel's {name} step took over 30 min"
        out = self.results[name]
        if isinstance(out, BaseException):
            raise out
        assert out.returncode == 0, (
            f"{out.args} failed ({out.returncode}):\n{out.stdout}\n{out.stderr}"
        )
        return out


_OUTSIDE: _Outside | None = None


def start_outside(base: Path) -> _Outside:
    """Start (once per session) the wheel's build and runs outside the clone in ``base``."""
    global _OUTSIDE
    if _OUTSIDE is None:
        _OUTSIDE = _Outside(base)
        _OUTSIDE.thread.start()
    return _OUTSIDE


@pytest.fixture(scope="module")
def outside(tmp_path_factory) -> _Outside:
    _need("build")
    return _OUTSIDE or start_outside(tmp_path_factory.mktemp("wheel"))


@pytest.fixture(scope="module")
def dist(outside) -> Path:
    outside.result("build")
    return outside.dist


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


def test_wheel_installs_and_runs_outside_the_clone(outside):
    for step in ("venv", "install"):
        outside.result(step)
    where = outside.result("where").stdout.split()
    assert Path(where[0]).resolve().is_relative_to(outside.venv.resolve()), (
        f"imported {where[0]}, not the wheel's copy"
    )
    assert where[1] == VERSION
    assert outside.result("version").stdout.strip() == f"icecore {VERSION}"
    # package data: the sensitivity factor set and the calibration targets load from the wheel
    outside.result("data")
    run = outside.result("run")
    assert "12 pieces" in run.stdout, run.stdout
    results = outside.work / "results"
    meta = json.loads((results / "meta.json").read_text())
    assert meta["icecore_version"] == VERSION
    for name in ("footprints.parquet", "footprints.csv", "footprints.html"):
        assert (results / name).is_file(), name
