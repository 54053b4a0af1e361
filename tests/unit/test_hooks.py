"""The low layers' objects get their notebook reprs and ``StudyResult.plot`` from
icecore.ui.display through icecore._hooks (they never import it), and fall back to plain
representations when no renderer is registered."""

from __future__ import annotations

import pandas as pd
import pytest

import icecore as ic
from icecore import _hooks
from icecore.montecarlo.runner import StudyResult
from icecore.ui import display


def _result() -> StudyResult:
    return StudyResult(spec=ic.StudySpec(), footprints=pd.DataFrame({"outcome": []}))


def test_import_icecore_registers_every_hook():
    assert set(_hooks._HOOKS) == set(_hooks.NAMES)
    assert _hooks.get("spec_html") is display.spec_html
    assert _hooks.get("study_plots") is display.StudyPlots


def test_objects_use_the_registered_renderers():
    spec = ic.StudySpec()
    assert spec._repr_html_() == display.spec_html(spec)
    res = _result()
    assert isinstance(res.plot, display.StudyPlots)


def test_fallbacks_without_renderers(monkeypatch):
    monkeypatch.setattr(_hooks, "_HOOKS", {})
    spec = ic.StudySpec()
    assert spec._repr_html_() is None  # IPython then shows the plain repr

    class Printer:
        def text(self, s):
            self.out = s

    p = Printer()
    spec._repr_pretty_(p, False)
    assert p.out == repr(spec)
    res = _result()
    assert repr(res).startswith("<StudyResult: 0 pieces")
    assert res._repr_html_() is None
    with pytest.raises(RuntimeError, match="icecore.ui.display"):
        _ = res.plot


def test_unknown_hook_names_are_refused():
    with pytest.raises(KeyError, match="unknown display hooks"):
        _hooks.register(not_a_hook=print)
