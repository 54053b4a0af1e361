"""The documentation site builds from the repo with warnings as errors and no network
(``python -m sphinx -W --keep-going -b html docs <out>``, the README's command), its
notebooks executed at a small size, and its API pages cover the public names.

The build takes a few minutes (it runs the notebooks), so it runs under CI=true (or
``ICECORE_TEST_DOCS=1``) and is skipped otherwise.  In a session that has run
tests/examples first (the whole suite), every notebook has just been executed there at the
build's sizes and renderer, and the build renders those (``ICECORE_DOCS_EXECUTED``, see
docs/conf.py) instead of executing them a second time.
"""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CI = os.environ.get("CI", "").lower() in {"1", "true", "yes"}
WANTED = CI or os.environ.get("ICECORE_TEST_DOCS") == "1"
pytestmark = pytest.mark.skipif(not WANTED, reason="set CI=true or ICECORE_TEST_DOCS=1")

NEEDED = ["sphinx", "pydata_sphinx_theme", "numpydoc", "myst_nb", "sphinxarg"]


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    missing = [m for m in NEEDED if importlib.util.find_spec(m) is None]
    if missing:
        if CI:
            pytest.fail(f"docs requirements not installed: {missing} (pip install -e '.[docs]')")
        pytest.skip(f"docs requirements not installed: {missing}")
    out = tmp_path_factory.mktemp("docs") / "html"
    env = dict(os.environ)
    # nothing may come from the network: a proxy that refuses every connection
    env.update(http_proxy="http://127.0.0.1:9", https_proxy="http://127.0.0.1:9")
    env.update(HTTP_PROXY="http://127.0.0.1:9", HTTPS_PROXY="http://127.0.0.1:9")
    executed = tmp_path_factory.getbasetemp() / "executed-notebooks"
    if all((executed / p.name).is_file() for p in (ROOT / "examples").glob("*.ipynb")):
        env["ICECORE_DOCS_EXECUTED"] = str(executed)
    t0 = time.perf_counter()
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "sphinx",
            "-W",
            "--keep-going",
            "-E",
            "-b",
            "html",
            "docs",
            str(out),
        ],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=1500,
    )
    assert r.returncode == 0, f"sphinx failed:\n{r.stdout[-3000:]}\n{r.stderr[-6000:]}"
    print(f"docs built in {time.perf_counter() - t0:.0f} s")
    return out


def _text(path: Path) -> str:
    return re.sub(r"<[^>]+>", " ", path.read_text(encoding="utf-8"))


def test_site_has_the_pages(site):
    for page in [
        "index",
        "getting-started",
        "app",
        "method",
        "physics",
        "convergence",
        "validation",
        "sensitivity",
        "dask",
        "performance",
        "changelog",
        "citing",
        "cli",
        "api/index",
        "tutorials",
        "user-guide",
        "theory",
        "developer/index",
        "developer/measurements",
        "developer/history",
    ]:
        assert (site / f"{page}.html").is_file(), page
    assert "SLURMCluster" in _text(site / "dask.html")
    assert "Kolmogorov" in _text(site / "physics.html")
    assert "0.1.0" in _text(site / "changelog.html") or "##" not in _text(site / "changelog.html")


def test_site_is_a_manual(site):
    """The header leads to the tutorials, user guide, theory, API and changelog; the landing
    page shows the footprint, the install line and a study with its output; the theory has
    numbered equations; the CLI's options keep their two hyphens."""
    index = (site / "index.html").read_text(encoding="utf-8")
    nav = index[index.index("bd-navbar-elements") :]
    nav = nav[: nav.index("</ul>")]
    order = [nav.find(f'href="{page}.html"') for page in ["tutorials", "user-guide", "theory"]]
    order += [nav.find('href="api/index.html"'), nav.find('href="changelog.html"')]
    assert -1 not in order and order == sorted(order), order
    assert "_static/footprint.png" in index or "_images/footprint.png" in index
    landing = " ".join(_text(site / "index.html").split())
    assert "pip install" in landing and "ingestion:" in landing  # the script's output
    physics = (site / "physics.html").read_text(encoding="utf-8")
    assert physics.count('class="eqno"') >= 15
    cli = _text(site / "cli.html")
    assert "--out" in cli and "\u2013out" not in cli
    tutorials = (site / "tutorials.html").read_text(encoding="utf-8")
    started = (site / "getting-started.html").read_text(encoding="utf-8")
    for nb in sorted((ROOT / "examples").glob("*.ipynb")):  # every notebook, listed
        assert f"tutorials/{nb.stem}.html" in tutorials, nb.stem
        assert f"tutorials/{nb.stem}.html" in started, nb.stem
    assert "{doc}" not in _text(site / "getting-started.html")


def test_user_pages_hold_no_development_diary(site):
    """Commits, stop and issue numbers and load averages belong in the developer notes
    and the changelog's history, not on the pages a user reads."""
    # a hash has letters and digits; 1.87599e-05 is a number
    commit = r"(?<![.\w])(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}(?![\w+-])"
    diary = re.compile(rf"stop [0-9]|[Ii]ssue [0-9]|load average|{commit}")
    developer = {"performance.html", "search.html", "genindex.html", "py-modindex.html"}
    pages = [*site.glob("*.html"), *site.glob("api/**/*.html"), *site.glob("tutorials/*.html")]
    assert len(pages) > 20
    for page in pages:
        if page.name in developer:
            continue
        html = page.read_text(encoding="utf-8")
        prose = re.sub(r"<(script|style)\b.*?</\1>", " ", html, flags=re.S)  # not figure data
        found = diary.findall(re.sub(r"<[^>]+>", " ", prose))
        assert not found, f"{page.relative_to(site)}: {found[:5]}"


def test_api_covers_the_public_names(site):
    import types

    import icecore as ic

    generated = {p.stem for p in (site / "api" / "generated").glob("*.html")}
    top = [
        n
        for n in ic.__all__
        if n != "__version__" and not isinstance(getattr(ic, n), types.ModuleType)
    ]
    missing = [n for n in top if f"icecore.{n}" not in generated]
    assert not missing, f"top-level names without an API page: {missing}"
    for name in ["run_study", "solve_flow", "StudySpec", "WingSpec", "FlowSpec", "PlateSpec"]:
        assert f"icecore.{name}" in generated
    for module, names in [
        ("icecore.stats", ["summarize", "fit_binormal", "ks_test", "ingestion_probability"]),
        ("icecore.sensitivity", ["run_sensitivity", "analyze", "default_factors"]),
        ("icecore.montecarlo.sweep", ["run_sweep", "run_envelope"]),
    ]:
        for name in names:
            assert f"{module}.{name}" in generated, f"{module}.{name}"
    # the numpy docstrings are rendered: run_study's parameters are on its page
    page = _text(site / "api" / "generated" / "icecore.run_study.html")
    assert "Parameters" in page and "results_dir" in page


def test_cli_reference_is_generated_from_the_parser(site):
    page = _text(site / "cli.html")
    for word in [
        "validate",
        "reproduce",
        "sweep",
        "sensitivity",
        "calibrate",
        "--resume",
        "--version",
    ]:
        assert word in page, word


def test_tutorials_are_rendered_with_outputs(site):
    for nb in ["01_thesis_case", "02_your_wing", "03_sweeps_at_scale", "04_what_matters"]:
        html = (site / "tutorials" / f"{nb}.html").read_text(encoding="utf-8")
        assert "cell_output" in html, f"{nb}: no outputs"
        assert "Plotly.newPlot" in html, f"{nb}: no Plotly figure"
        assert "_static/plotly.min.js" in html and 'import "https://cdn.plot.ly' not in html
    assert "icecore-repr" in (site / "tutorials" / "01_thesis_case.html").read_text()
    # plotly.js is served by the site itself, not a CDN
    assert (site / "_static" / "plotly.min.js").is_file()


def test_build_leaves_no_results_in_the_tree(site):
    """Notebook 03 writes its sweep under ICECORE_NB_OUT, a temporary folder (docs/conf.py)."""
    assert not (ROOT / "docs" / "tutorials" / "sweep-results").exists()
