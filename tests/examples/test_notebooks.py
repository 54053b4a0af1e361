"""The example notebooks run top to bottom at CI size, and are committed clean.

Each notebook reads its sizes from the environment (``ICECORE_NB_N`` pieces,
``ICECORE_NB_MESH`` panels, ``ICECORE_NB_WORKERS``, ``ICECORE_NB_OUT``; and
``ICECORE_NB_PROGRESS=0``: no progress bars): a user who runs all cells gets the full-size
defaults and the bars, these tests (and the documentation build) a small case, which the
notebooks say they were run at.

To clean the notebooks after editing them in Jupyter::

    python tests/examples/test_notebooks.py --clean
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
NOTEBOOKS = sorted(EXAMPLES.glob("*.ipynb"))
#: CI sizes: few pieces, and the thesis's 18 x 5 mesh whatever WingSpec's default is; and
#: the documentation build's figure renderer (docs/conf.py), so that the docs test renders
#: these executed notebooks instead of running them again (``executed_notebooks``).
CI_ENV = {
    "ICECORE_NB_N": "150",
    "ICECORE_NB_MESH": "18x5",
    "ICECORE_NB_WORKERS": "2",
    "ICECORE_NB_PROGRESS": "0",
    "PLOTLY_RENDERER": "plotly_mimetype+notebook_connected",
}
PLOTLY = "application/vnd.plotly.v1+json"


def executed_notebooks(tmp_path_factory) -> Path:
    """Where this test session keeps the notebooks these tests executed (tests/test_docs.py
    builds the site from them when all are there)."""
    return tmp_path_factory.getbasetemp() / "executed-notebooks"


def _outputs(nb):
    return [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]


def test_the_examples_are_there():
    assert [p.name for p in NOTEBOOKS] == [
        "01_thesis_case.ipynb",
        "02_your_wing.ipynb",
        "03_sweeps_at_scale.ipynb",
        "04_what_matters.ipynb",
        "05_whole_aircraft.ipynb",
        "06_ice_shapes.ipynb",
        "07_risk_along_the_edge.ipynb",
    ]
    assert (EXAMPLES / "naca4415.dat").is_file()


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_is_clean(path):
    """No outputs, execution counts or widget state in git: diffs stay readable."""
    nbformat = pytest.importorskip("nbformat")
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "code":
            assert cell.outputs == [], (
                f"{path.name} cell {i} has outputs: run `python {Path(__file__).relative_to(EXAMPLES.parent)} --clean`"
            )
            assert cell.execution_count is None, f"{path.name} cell {i} has an execution count"
        assert not {"execution", "collapsed", "scrolled"} & set(cell.metadata), (
            f"{path.name} cell {i} has run metadata"
        )
    assert "widgets" not in nb.metadata, f"{path.name} holds widget state"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs(path, tmp_path, tmp_path_factory, monkeypatch):
    """Every cell runs without an error at CI size (the kernel inherits the environment)
    and the notebook shows its rich displays and Plotly figures; the executed notebook is
    kept for the documentation build."""
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    for key, value in CI_ENV.items():
        monkeypatch.setenv(key, value)
    monkeypatch.setenv("ICECORE_NB_OUT", str(tmp_path / "sweep-results"))
    nb = nbformat.read(path, as_version=4)
    t0 = time.perf_counter()
    nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(EXAMPLES)}}
    ).execute()
    seconds = time.perf_counter() - t0
    outputs = _outputs(nb)
    assert not [o for o in outputs if o.get("output_type") == "error"]
    figures = [o for o in outputs if PLOTLY in o.get("data", {})]
    assert len(figures) >= 2, f"{path.name}: {len(figures)} Plotly figures"
    html = [o["data"]["text/html"] for o in outputs if "text/html" in o.get("data", {})]
    if path.stem != "03_sweeps_at_scale":
        assert any('class="icecore-repr"' in h for h in html), (
            f"{path.name}: no icecore rich display"
        )
    print(f"{path.name}: {seconds:.1f} s, {len(figures)} figures")
    keep = executed_notebooks(tmp_path_factory)
    keep.mkdir(exist_ok=True)
    nbformat.write(nb, keep / path.name)


def clean(paths=NOTEBOOKS) -> None:
    """Strip outputs, execution counts and run metadata from the notebooks, in place."""
    import nbformat

    for path in paths:
        nb = nbformat.read(path, as_version=4)
        for cell in nb.cells:
            if cell.cell_type == "code":
                cell.outputs = []
                cell.execution_count = None
            for key in ("execution", "collapsed", "scrolled"):
                cell.metadata.pop(key, None)
        nb.metadata.pop("widgets", None)
        nbformat.write(nb, path)
        print(f"cleaned {path}")


if __name__ == "__main__":
    if sys.argv[1:] == ["--clean"]:
        clean()
    else:
        sys.exit(f"usage: python {sys.argv[0]} --clean")
