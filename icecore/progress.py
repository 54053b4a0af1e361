"""Progress bars for studies and sweeps: ``tqdm.auto`` (a widget in Jupyter with
``ipywidgets``, a text bar elsewhere).

The runners take ``progress`` as one of

* a callable ``progress(done, total)`` -- called as before (the app and the CLI drive
  their own bars with it);
* ``True`` -- draw a bar here;
* ``False`` -- no progress at all;
* ``None`` (the default) -- a bar in an interactive session (Jupyter, IPython, the Python
  prompt), nothing in scripts, tests and servers.

:func:`progress_callback` turns that argument into a callable (or None).  The bar it makes
also has a :meth:`ProgressBar.stage` that the runners call during their set-up (the flow
solve and the fast field's tabulation, which run before the first piece flies), shown as
a second, short bar of set-up steps; callers' own callables are never asked to do more
than ``(done, total)``.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable

__all__ = [
    "format_duration",
    "interactive",
    "ProgressBar",
    "progress_callback",
    "progress_stage",
    "progress_close",
]


def interactive() -> bool:
    """True in an interactive session: a Jupyter/IPython shell or the ``python`` prompt."""
    if hasattr(sys, "ps1") or sys.flags.interactive:
        return True
    ipython = sys.modules.get("IPython")
    if ipython is None:
        return False
    try:
        return ipython.get_ipython() is not None
    except Exception:  # pragma: no cover - a broken IPython install
        return False


def _tqdm():
    import warnings

    with warnings.catch_warnings():
        # tqdm.auto warns once when ipywidgets is missing and falls back to a text bar
        warnings.simplefilter("ignore")
        from tqdm.auto import tqdm
    return tqdm


class ProgressBar:
    """A ``progress(done, total)`` callback that draws a ``tqdm.auto`` bar.

    Bars are made on first use: a set-up bar on the first :meth:`stage` call (its steps,
    and the step under way as its text), the main bar of ``unit`` on the first
    ``(done, total)`` call, which also completes the set-up bar.  The main bar closes
    itself when ``done`` reaches ``total``; :meth:`close` closes whatever is open.
    """

    def __init__(self, desc: str = "Study", unit: str = "piece", **tqdm_kwargs):
        self.desc = desc
        self.unit = unit
        self.kwargs = tqdm_kwargs
        self.bar = None
        self.setup = None

    def stage(self, text: str, step: int = 0, steps: int = 1) -> None:
        """Set-up step ``step`` of ``steps`` (0-based) has started: ``text`` says what it is."""
        if self.bar is not None:
            return
        if self.setup is None:
            self.setup = _tqdm()(
                total=steps, desc=f"{self.desc} set-up", unit="step", leave=True, **self.kwargs
            )
        elif self.setup.total != steps:
            self.setup.total = steps
        self.setup.set_postfix_str(text, refresh=False)
        self.setup.update(max(0, step - self.setup.n))

    def __call__(self, done: int, total: int) -> None:
        if self.setup is not None:
            self.setup.set_postfix_str("done", refresh=False)
            self.setup.update(self.setup.total - self.setup.n)
            self.setup.close()
            self.setup = None
        if self.bar is None:
            self.bar = _tqdm()(
                total=total, desc=self.desc, unit=self.unit, leave=True, **self.kwargs
            )
        elif self.bar.total != total:
            self.bar.total = total
        self.bar.update(done - self.bar.n)
        if total and done >= total:
            self.close()

    def close(self) -> None:
        for name in ("setup", "bar"):
            bar = getattr(self, name)
            if bar is not None:
                bar.close()
        # keep the closed main bar so that late calls do not open a new one
        self.setup = None


def progress_callback(
    progress, desc: str = "Study", unit: str = "piece"
) -> Callable[[int, int], None] | None:
    """The callable a runner calls for its ``progress`` argument (see the module docstring):
    the caller's own callable, a new :class:`ProgressBar`, or None."""
    if progress is None:
        progress = interactive()
    if progress is True:
        return ProgressBar(desc, unit)
    if progress is False:
        return None
    if callable(progress):
        return progress
    from icecore.specs import SpecError

    raise SpecError(
        f"progress = {progress!r}: must be True, False, None or a callable(done, total)"
    )


def progress_stage(progress, text: str, step: int = 0, steps: int = 1) -> None:
    """Report a set-up step to a :class:`ProgressBar` (other callables are left alone)."""
    stage = getattr(progress, "stage", None) if isinstance(progress, ProgressBar) else None
    if stage is not None:
        stage(text, step, steps)


def progress_close(progress) -> None:
    """Close a :class:`ProgressBar` (a cancelled or failed run leaves none open)."""
    if isinstance(progress, ProgressBar):
        progress.close()


def format_duration(s: float) -> str:
    """Seconds as a short human duration (``"45 s"``, ``"12 min"``, ``"5.4 h"``,
    ``"3.1 days"``; ``"unbounded"`` when not finite): the one used by the app and the CLI."""
    if not math.isfinite(s):
        return "unbounded"
    if s < 90:
        return f"{s:.1f} s" if s < 10 else f"{s:.0f} s"
    if s < 5400:
        return f"{s / 60:.0f} min"
    if s < 2 * 86400:
        return f"{s / 3600:.1f} h"
    return f"{s / 86400:.1f} days"
