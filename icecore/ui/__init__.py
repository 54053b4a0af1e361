"""The layer that draws and serves, above everything it shows.

* :mod:`icecore.ui.display`: notebook reprs and ``StudyResult.plot`` (``StudyPlots``),
  registered in :mod:`icecore._hooks` when ``icecore`` is imported;
* :mod:`icecore.ui.serve`: the app as a shared server (cost projections, run gate, byte
  caches), used by ``pages/``;
* :mod:`icecore.ui.cli`: the ``icecore`` command line (``python -m icecore.ui.cli``).

The figures themselves are :mod:`icecore.plots` (public API: ``from icecore import plots``,
one module per figure family, PNG export in :mod:`icecore.plots.export`), and the progress
bars :mod:`icecore.progress`, which the Monte-Carlo runner reports to and so sits at the
bottom of the layers (``tests/unit/test_layering.py``).
"""
