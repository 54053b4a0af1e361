"""icecore's version, single-sourced: ``[project] version`` in pyproject.toml, read back from
the installed distribution's metadata (:mod:`importlib.metadata`).

This module sits in the bottom layer (it imports nothing from icecore), so the store, the
runner and the CLI can all write the same string that ``icecore.__version__`` and
``icecore --version`` show."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__: str = version("icecore")
except PackageNotFoundError:  # a source tree on sys.path that was never installed
    __version__ = "0+unknown"

__all__ = ["__version__"]
