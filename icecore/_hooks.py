"""Display hooks: how objects of the low layers show themselves, supplied from above.

A spec, a flow solution and a study result live in low layers (specs, flow, montecarlo);
the code that draws them, the notebook reprs and the :class:`~icecore.ui.display.StudyPlots`
figure builders, lives in :mod:`icecore.ui.display`, which needs the runner, the plots and the
statistics. Layers import downward only (tests/unit/test_layering.py), so the low classes
never import :mod:`icecore.ui.display`; they look their renderers up here by name instead, and
:mod:`icecore.ui.display` registers them when it is imported. ``icecore/__init__`` imports it,
and Python runs that before any ``icecore.*`` submodule, so the hooks are in place whenever
any icecore object exists. Without them (a hook not registered) each object falls back to
a plain representation.

This module imports nothing from icecore: it is in the bottom layer.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

_HOOKS: dict[str, Callable[..., Any]] = {}

#: The names the low layers ask for.
NAMES = (
    "spec_text",
    "spec_html",
    "flow_repr",
    "flow_text",
    "flow_html",
    "result_repr",
    "result_text",
    "result_html",
    "study_plots",
)


def register(**hooks: Callable[..., Any]) -> None:
    """Install renderers by name (one of :data:`NAMES`)."""
    unknown = set(hooks) - set(NAMES)
    if unknown:
        raise KeyError(f"unknown display hooks {sorted(unknown)}; known: {NAMES}")
    _HOOKS.update(hooks)


def get(name: str) -> Callable[..., Any] | None:
    """The renderer registered as ``name``, or None."""
    return _HOOKS.get(name)


def render(name: str, obj: Any, fallback: Callable[[Any], Any]) -> Any:
    """``hook(obj)`` if the hook ``name`` is registered, else ``fallback(obj)``."""
    fn = _HOOKS.get(name)
    return fn(obj) if fn is not None else fallback(obj)
