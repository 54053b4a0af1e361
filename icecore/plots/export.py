"""Writing figures: HTML, and PNG through one kaleido exporter on its own event-loop thread."""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import plotly.graph_objects as go


class SavedFigures(list):
    """The paths :func:`save_figure` wrote (a list of Path), with ``png_skipped``: why no
    PNG was written (None when one was, or none was asked for)."""

    png_skipped: str | None = None


def figure_html(fig: go.Figure, offline: bool = True) -> str:
    """A figure as a standalone HTML page: plotly.js inlined (``offline``, ~3.5 MB) or
    loaded from the CDN.

    Parameters
    ----------
    fig : plotly.graph_objects.Figure
        The figure.
    offline : bool, default True
        Inline plotly.js (the page works without a network); ``False`` loads it from the
        CDN (a small page).

    Returns
    -------
    str
        A full HTML document.
    """
    return fig.to_html(include_plotlyjs=True if offline else "cdn", full_html=True)


#: Seconds to start the PNG exporter (kaleido's headless Chromium) once, and to render one
#: figure with it, measured on a busy 2-core machine: 4-8 s to start, 0.7 s
#: for a small scatter and 2.5-3 s for a sensitivity report's many-panel figures
#: (``docs/performance.md``); the CLI's time projections add them for the PNGs a command
#: writes.
PNG_START_S = 5.0
PNG_FIGURE_S = 2.5


class _PngExporter:
    """One kaleido exporter (one headless browser) on its own event-loop thread.

    kaleido >= 1 starts a browser for every ``fig.to_image`` (seconds each); this keeps one
    open for many figures.  Not kaleido's ``start_sync_server``: when its browser fails to
    start, the server's thread dies and the next export waits on its queue forever, where
    here the start is awaited (with a timeout) and its failure becomes ``skipped``.
    """

    def __init__(self, timeout_s: float = 90.0):
        import asyncio

        self.skipped: str | None = None
        self._timeout_s = timeout_s
        self._kaleido = None
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(
            target=self._loop.run_forever, name="icecore-png-exporter", daemon=True
        )
        self._thread.start()
        try:
            self._kaleido = self._call(self._open(), timeout_s)
        except Exception as exc:  # noqa: BLE001 - no browser, no kaleido, a crash: no PNGs, said why
            self.skipped = _png_failure(exc)
            self.close()

    @staticmethod
    async def _open():
        import kaleido

        # built inside the loop: kaleido's queues and the browser's pipes belong to it
        k = kaleido.Kaleido(n=1, timeout=90)
        await k.open()
        return k

    def _call(self, coro, timeout_s: float):
        import asyncio

        return asyncio.run_coroutine_threadsafe(coro, self._loop).result(timeout_s)

    def to_png(self, fig: go.Figure, width: int, height: int, scale: float) -> bytes:
        """The figure as PNG bytes; raises when the exporter is not running or fails."""
        if self._kaleido is None:
            raise RuntimeError(self.skipped or "the PNG exporter is closed")
        opts = {"format": "png", "width": width, "height": height, "scale": scale}
        return self._call(self._kaleido.calc_fig(fig.to_dict(), opts=opts), self._timeout_s)

    def close(self) -> None:
        """Close the browser and stop the loop thread (idempotent)."""
        k, self._kaleido = self._kaleido, None
        if k is not None:
            try:
                self._call(k.close(), 30.0)
            except Exception:  # noqa: BLE001, S110 - a browser that will not close is left to exit with us
                pass
        if self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(10.0)
        if not self._thread.is_alive() and not self._loop.is_closed():
            self._loop.close()


def _png_failure(exc: BaseException) -> str:
    return f"kaleido failed: {type(exc).__name__}: {exc}"[:300]


def _start_png_exporter() -> _PngExporter:
    """Start one exporter (the only place a browser is started; tests count the calls)."""
    return _PngExporter()


class _Exporters(threading.local):
    # per thread: two server sessions writing reports at once must not share (or close)
    # one another's exporter
    def __init__(self) -> None:
        self.stack: list[_PngExporter | None] = []


_EXPORTERS = _Exporters()


@contextmanager
def png_exporter() -> Iterator[None]:
    """Keep one PNG exporter running for every ``save_figure(..., png=True)`` inside.

    A command that writes several PNGs wraps them in one block, so the browser starts once
    (about :data:`PNG_START_S`) instead of once per figure.  Nested blocks share the outer
    exporter.  It starts on the first PNG asked for (a block that writes none starts
    nothing); when kaleido or a browser is missing it is not retried for every figure:
    each PNG is skipped with the same reason.

    Yields
    ------
    None
        Nothing: a ``with`` block; the outermost block closes the exporter on exit.
    """
    if _EXPORTERS.stack:
        yield
        return
    _EXPORTERS.stack.append(None)  # started by the first PNG asked for
    try:
        yield
    finally:
        ex = _EXPORTERS.stack.pop()
        if ex is not None:
            ex.close()


def _figure_png(fig: go.Figure) -> tuple[bytes | None, str | None]:
    """(PNG bytes, None), or (None, why not): never raises."""
    import importlib.util

    if importlib.util.find_spec("kaleido") is None:
        return None, "kaleido is not installed"
    width, height, scale = 1100, int(fig.layout.height or 600), 2
    if _EXPORTERS.stack:
        if _EXPORTERS.stack[-1] is None:
            _EXPORTERS.stack[-1] = _start_png_exporter()
        ex = _EXPORTERS.stack[-1]
        if ex.skipped:
            return None, ex.skipped
        try:
            return ex.to_png(fig, width, height, scale), None
        except Exception as exc:  # noqa: BLE001 - any exporter failure means "no PNG", not a failed save
            return None, _png_failure(exc)
    # a lone figure: an exporter of its own, closed again
    ex = _start_png_exporter()
    try:
        if ex.skipped:
            return None, ex.skipped
        try:
            return ex.to_png(fig, width, height, scale), None
        except Exception as exc:  # noqa: BLE001 - any exporter failure means "no PNG", not a failed save
            return None, _png_failure(exc)
    finally:
        ex.close()


def save_figure(
    fig: go.Figure, path_html: Path, png: bool = False, *, plotlyjs: str | bool = "directory"
) -> SavedFigures:
    """Write a figure as HTML, and as PNG when a static exporter works.

    Parameters
    ----------
    fig : plotly.graph_objects.Figure
    path_html : Path
        The HTML file; its folder is created.  The PNG goes beside it (same stem).
    png : bool
        Also write a PNG (1100 px x the figure's height, scale 2) with kaleido.  Skipped
        (not an error) when kaleido or its browser is missing or fails; the reason is in
        the result's ``png_skipped``.  Inside a :func:`png_exporter` block every PNG uses
        that block's one exporter; outside, each call starts (and closes) its own.
    plotlyjs : "directory", True or "cdn"
        "directory" (default): the page loads ``plotly.min.js`` from its own folder,
        written there once and shared by every figure saved into that folder (offline,
        3.5 MB per folder).  True: inlined in each file.  "cdn": loaded from the web.

    Returns
    -------
    SavedFigures
        The paths written (HTML first), a ``list`` of Path with ``png_skipped``.
    """
    from icecore.store import atomic_write_bytes

    path = Path(path_html)
    path.parent.mkdir(parents=True, exist_ok=True)
    out = SavedFigures()
    html = fig.to_html(include_plotlyjs=plotlyjs, full_html=True)
    atomic_write_bytes(path, html.encode("utf-8"))
    out.append(path)
    if plotlyjs == "directory":
        bundle = path.parent / "plotly.min.js"
        if not bundle.exists():
            from plotly.offline import get_plotlyjs

            atomic_write_bytes(bundle, get_plotlyjs().encode("utf-8"))
    if png:
        target = path.with_suffix(".png")
        data, out.png_skipped = _figure_png(fig)
        if data is not None:
            atomic_write_bytes(target, data)
            out.append(target)
    return out
