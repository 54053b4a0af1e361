"""Layers import downward only, and the modules' import graph has no cycle.

Every module of ``icecore`` (and the app's ``pages``) is parsed with :mod:`ast`; every
import counts: at module level, inside a function or method, under ``if TYPE_CHECKING``,
and ``importlib.import_module("...")`` with a literal name. ``from a.b import c`` is an
import of the module ``a.b.c`` when that is a module, else of ``a.b``. The implicit import
of a parent package (Python runs ``icecore/__init__`` before any submodule) is not counted:
it is how packages work, and ``icecore/__init__`` is the facade at the top.

The kernels (the modules of the ``*/kernels/`` packages) additionally import nothing but
NumPy, Numba, math and each other (the same rule as the import-linter contract in
pyproject.toml, checked here without the tool).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
ROOT = REPO / "icecore"
ALLOWED = {"math", "numpy", "numba", "__future__", "icecore._jit"}
#: kernel modules may import each other: any module of these packages
KERNEL_PACKAGES = ("icecore.flow.kernels", "icecore.particle.kernels")
KERNEL_FILES = sorted(ROOT.glob("*/kernels/*.py"))

#: The layer of each package or module, lowest first; a module is classified by its longest
#: dotted prefix here (so a new module under icecore/geometry/ is in the geometry layer).
#: ``"icecore"`` itself means the package's ``__init__`` only (the public facade).
#: A module may import its own layer or any lower one, never a higher one.
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    (
        "specs and store (the bottom: inputs, results on disk, and helpers that import "
        "nothing above them)",
        (
            "icecore.specs",  # the package and every module of it
            "icecore.store",
            "icecore._version",
            "icecore._hooks",
            "icecore._jit",
            "icecore.cache",
            "icecore.progress",
            "icecore.references",
        ),
    ),
    ("geometry", ("icecore.geometry",)),
    ("flow", ("icecore.flow",)),
    ("particle", ("icecore.particle", "icecore.warmup")),
    # The statistics are pure functions of arrays (they import no other icecore layer);
    # they sit below the Monte-Carlo layer because StudyResult.stats() (API contract) calls
    # them.  Plots and display, which need the runner's results, stay above it.
    ("stats", ("icecore.stats",)),
    ("montecarlo", ("icecore.montecarlo",)),
    # icecore.ui groups the layer that draws and serves: its display sits here, its cli and
    # serve at the top (the package's own __init__ imports nothing)
    ("plots and display", ("icecore.plots", "icecore.ui", "icecore.ui.display")),
    (
        "sensitivity, validation, reproduce",
        ("icecore.sensitivity", "icecore.validation", "icecore.reproduce"),
    ),
    (
        "cli, app and facade",
        ("icecore.ui.cli", "icecore.ui.serve", "icecore", "pages", "streamlit_app"),
    ),
]
RANK = {name: rank for rank, (_, names) in enumerate(LAYERS) for name in names}


def _modules() -> dict[str, Path]:
    mods: dict[str, Path] = {}
    files = [*ROOT.rglob("*.py"), *(REPO / "pages").glob("*.py"), REPO / "streamlit_app.py"]
    for path in files:
        if not path.is_file():
            continue
        parts = list(path.relative_to(REPO).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = path
    return mods


MODULES = _modules()


def layer_of(module: str) -> int | None:
    """The rank of ``module`` in :data:`LAYERS` (longest prefix), None if unclassified."""
    parts = module.split(".")
    for k in range(len(parts), 0, -1):
        prefix = ".".join(parts[:k])
        if prefix == "icecore" and module != "icecore":
            break  # "icecore" is the facade itself, not a catch-all
        if prefix in RANK:
            return RANK[prefix]
    return None


def imports_of(module: str) -> dict[str, int]:
    """The first-party modules ``module`` imports (any scope), each with a line number."""
    path = MODULES[module]
    tree = ast.parse(path.read_text(), filename=str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found: dict[str, int] = {}

    def add(name: str, line: int) -> None:
        if name.split(".")[0] in {"icecore", "pages", "streamlit_app"} and name != module:
            found.setdefault(name, line)

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(alias.name, node.lineno)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                add(sub if sub in MODULES else target, node.lineno)
        elif (
            isinstance(node, ast.Call)
            and getattr(node.func, "id", getattr(node.func, "attr", None)) == "import_module"
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
        ):
            add(node.args[0].value, node.lineno)
    return found


def test_the_scan_sees_the_package():
    assert {"icecore", "icecore.specs", "icecore.ui.display", "icecore.ui.cli"} <= set(MODULES)
    # the specs are a package: its modules are the bottom layer too
    assert {"icecore.specs.base", "icecore.specs.study", "icecore.specs.io"} <= set(MODULES)
    assert layer_of("icecore.specs.study") == layer_of("icecore.specs") == 0
    assert "icecore.flow.solution" in MODULES and "icecore.montecarlo.runner" in MODULES
    # function-level imports are seen: the CLI imports the runner inside a function
    assert "icecore.montecarlo.runner" in imports_of("icecore.ui.cli")


def test_every_module_has_a_layer():
    missing = [m for m in sorted(MODULES) if layer_of(m) is None]
    assert not missing, f"modules in no layer: {missing}; add them to LAYERS in {__file__}"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_import_reaches_a_higher_layer(module):
    mine = layer_of(module)
    if mine is None:
        pytest.skip("unclassified (test_every_module_has_a_layer fails)")
    upward = [
        f"{MODULES[module].relative_to(REPO)}:{line} imports {target} "
        f"({LAYERS[layer_of(target)][0]} above {LAYERS[mine][0]})"
        for target, line in sorted(imports_of(module).items())
        if layer_of(target) is not None and layer_of(target) > mine
    ]
    assert not upward, "\n".join(upward)


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = 0
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            for child in children:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                    break
                if child in on_stack:
                    low[node] = min(low[node], index[child])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    comp = []
                    while True:
                        m = stack.pop()
                        on_stack.discard(m)
                        comp.append(m)
                        if m == node:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return out


def test_import_graph_has_no_cycle():
    graph = {m: {t for t in imports_of(m) if t in MODULES} for m in MODULES}
    cycles = _cycles(graph)
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_cycle_finder_finds_cycles():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": set()}
    assert _cycles(g) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_the_kernel_scan_sees_every_kernel_module():
    found = {".".join(p.relative_to(REPO).with_suffix("").parts) for p in KERNEL_FILES}
    assert {
        "icecore.flow.kernels.influence",
        "icecore.flow.kernels.velocity",
        "icecore.flow.kernels.tables",
        "icecore.flow.kernels.tabulate",
        "icecore.flow.kernels.tree",
        "icecore.particle.kernels.aero",
        "icecore.particle.kernels.events",
        "icecore.particle.kernels.integrator",
    } <= found


def _allowed(name: str) -> bool:
    return name in ALLOWED or any(
        name == pkg or name.startswith(pkg + ".") for pkg in KERNEL_PACKAGES
    )


@pytest.mark.parametrize(
    "path", KERNEL_FILES, ids=lambda p: ".".join(p.relative_to(ROOT).with_suffix("").parts)
)
def test_kernel_imports(path):
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            names.add(node.module)
    bad = sorted(n for n in names if not _allowed(n))
    assert not bad, f"{path} imports {bad}"
