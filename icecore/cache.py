"""One least-recently-used cache bounded in bytes, and the byte counter it uses.

This module sits at the bottom of the layers (it imports nothing from icecore), so the flow,
Monte-Carlo, sensitivity and app layers all keep their caches in the same class.

Every cache of icecore, and the one environment variable that bounds it (megabytes):

==========================================  ==================================  =========
cache                                       variable                            default
==========================================  ==================================  =========
flow bases, one per geometry                ``ICECORE_BASIS_CACHE_MB``          500 MB
(:data:`icecore.flow.basis.BASIS_CACHE`;
the app's ``BASES`` is the same object)
flow solutions of ``run_study``             ``ICECORE_PROCESS_FLOW_CACHE_MB``   1000 MB
(``icecore.montecarlo.runner._FLOW_CACHE``)
the app's flow solutions (``FLOWS``)        ``ICECORE_FLOW_CACHE_MB``           1000 MB
the app's studies (``STUDIES``)             ``ICECORE_STUDY_CACHE_MB``          1000 MB
the app's statistics, samples, figures      ``ICECORE_RESULT_CACHE_MB``         250 MB
(``RESULTS``)
a sensitivity evaluation's last flows       none: two entries                   --
(``icecore.sensitivity.studies.FlowCache``)
==========================================  ==================================  =========

The app's caches also read ``[icecore] <name>_cache_mb`` from ``.streamlit/secrets.toml``
when the variable is not set (``pages/_cache.py``).
"""

from __future__ import annotations

import os
import sys
import threading
from collections import OrderedDict, deque
from collections.abc import Callable, Hashable
from typing import Any

import numpy as np

__all__ = ["ByteLRU", "deep_nbytes", "env_budget", "format_bytes"]


def deep_nbytes(
    obj: Any, _seen: set[int] | None = None, _depth: int = 0, *, arrays_only: bool = False
) -> int:
    """Bytes an object holds, each object counted once.

    By default, counted the way a byte-bounded cache needs them: NumPy arrays by
    ``nbytes``, pandas objects by ``memory_usage(deep=True)``, objects with an integer
    ``nbytes`` property (a :class:`~icecore.flow.solution.FlowSolution`) by it, containers,
    dataclasses and plain objects by walking their contents, anything else by
    ``sys.getsizeof``.

    ``arrays_only=True``: only the NumPy arrays reachable through containers and icecore
    objects (what ``FlowSolution.nbytes`` and ``FlowBasis.nbytes`` report)."""
    seen = set() if _seen is None else _seen
    if obj is None or id(obj) in seen:
        return 0
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        return int(obj.nbytes)
    if arrays_only:
        if isinstance(obj, dict):
            return sum(deep_nbytes(v, seen, arrays_only=True) for v in obj.values())
        if isinstance(obj, (list, tuple)):
            return sum(deep_nbytes(v, seen, arrays_only=True) for v in obj)
        contents = getattr(obj, "__dict__", None)
        if isinstance(contents, dict) and type(obj).__module__.startswith("icecore"):
            return deep_nbytes(contents, seen, arrays_only=True)
        return 0
    if isinstance(obj, (str, bytes, bytearray, int, float, complex, bool)):
        return int(sys.getsizeof(obj))
    mod = type(obj).__module__ or ""
    if mod.startswith("pandas"):
        usage = getattr(obj, "memory_usage", None)
        if usage is not None:
            try:
                u = usage(deep=True)
                return int(u.sum() if hasattr(u, "sum") else u)
            except TypeError:  # an Index's memory_usage has deep= too; anything else: size
                pass
    nb = getattr(type(obj), "nbytes", None)
    if isinstance(nb, property):
        try:
            return int(obj.nbytes)
        except Exception:  # noqa: BLE001 - a size is an estimate; walk the object instead
            pass
    if _depth > 12:
        return int(sys.getsizeof(obj))
    if isinstance(obj, dict):
        return int(sys.getsizeof(obj)) + sum(
            deep_nbytes(k, seen, _depth + 1) + deep_nbytes(v, seen, _depth + 1)
            for k, v in obj.items()
        )
    if isinstance(obj, (list, tuple, set, frozenset, deque)):
        return int(sys.getsizeof(obj)) + sum(deep_nbytes(v, seen, _depth + 1) for v in obj)
    contents = getattr(obj, "__dict__", None)
    total = int(sys.getsizeof(obj))
    if isinstance(contents, dict):
        total += sum(deep_nbytes(v, seen, _depth + 1) for v in contents.values())
    for slot in getattr(type(obj), "__slots__", ()) or ():
        total += deep_nbytes(getattr(obj, slot, None), seen, _depth + 1)
    return total


def format_bytes(n: float) -> str:
    n = float(n)
    for unit in ("B", "kB", "MB", "GB"):
        if abs(n) < 1000 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} GB"  # pragma: no cover


def env_budget(variable: str, default_mb: float) -> Callable[[], float]:
    """A budget read from the environment variable ``variable`` (megabytes) each time it
    is asked for (so a test or a server can change it), ``default_mb`` when it is unset or
    unreadable; in bytes."""

    def budget() -> float:
        try:
            return float(os.environ.get(variable, default_mb)) * 1e6
        except ValueError:
            return float(default_mb) * 1e6

    budget.variable = variable  # type: ignore[attr-defined]
    return budget


class ByteLRU:
    """A thread-safe cache bounded by the bytes of its entries.

    ``budget_bytes`` (a number, or a function returning one, asked on every store) bounds
    the sum of the entries' sizes (``sizeof``, default :func:`deep_nbytes`, measured when an
    entry is stored and again by :meth:`refresh`: a flow solution grows when its fast-field
    table is built).  Storing evicts the least recently used entries (a hit counts as a use)
    until the total fits.  An entry larger than the whole budget is not stored
    (:meth:`put` returns False), unless ``keep_newest``: then the newest entry is always
    kept, alone if need be.  ``max_entries`` bounds the number of entries as well.
    :meth:`get_or_compute` computes a missing key once however many threads ask."""

    def __init__(
        self,
        name: str,
        budget_bytes: float | Callable[[], float] = float("inf"),
        sizeof: Callable[[Any], int] = deep_nbytes,
        *,
        keep_newest: bool = False,
        max_entries: int | None = None,
    ):
        self.name = name
        self.budget = budget_bytes
        self.sizeof = sizeof
        self.keep_newest = bool(keep_newest)
        self.max_entries = max_entries
        self._data: OrderedDict[Hashable, Any] = OrderedDict()
        self._sizes: dict[Hashable, int] = {}
        self._lock = threading.RLock()
        self._key_locks: dict[Hashable, threading.Lock] = {}
        self.evictions = 0
        self.refused = 0

    @property
    def budget_bytes(self) -> float:
        b = self.budget() if callable(self.budget) else self.budget
        return b if b == float("inf") else int(b)

    @budget_bytes.setter
    def budget_bytes(self, value: float | Callable[[], float]) -> None:
        self.budget = value

    def __len__(self) -> int:
        return len(self._data)

    def __contains__(self, key: Hashable) -> bool:
        return key in self._data

    @property
    def nbytes(self) -> int:
        with self._lock:
            return int(sum(self._sizes.values()))

    def keys(self) -> list:
        with self._lock:
            return list(self._data)

    def values(self) -> list:
        """The entries, least recently used first."""
        with self._lock:
            return list(self._data.values())

    def get(self, key: Hashable) -> Any:
        """The entry of ``key`` (now the most recently used); ``KeyError`` if absent."""
        with self._lock:
            value = self._data[key]
            self._data.move_to_end(key)
            return value

    def peek(self, key: Hashable, default: Any = None) -> Any:
        """The entry of ``key`` without counting a use (or ``default``)."""
        with self._lock:
            return self._data.get(key, default)

    def put(self, key: Hashable, value: Any) -> bool:
        """Store ``value`` unless it alone exceeds the budget (and not ``keep_newest``);
        evict the least recently used entries until the total fits.  True if it is stored."""
        size = int(self.sizeof(value))
        with self._lock:
            if size > self.budget_bytes and not self.keep_newest:
                self.refused += 1
                self._data.pop(key, None)
                self._sizes.pop(key, None)
                return False
            self._data[key] = value
            self._data.move_to_end(key)
            self._sizes[key] = size
            self._evict(keep=key)
            return key in self._data

    def refresh(self, key: Hashable) -> None:
        """Measure an entry again (it grew in place) and evict what no longer fits."""
        with self._lock:
            if key not in self._data:
                return
            self._sizes[key] = int(self.sizeof(self._data[key]))
            if self._sizes[key] > self.budget_bytes and not self.keep_newest:
                self._data.pop(key)
                self._sizes.pop(key)
                self.evictions += 1
            self._evict(keep=key)

    def _evict(self, keep: Hashable | None = None) -> None:
        budget = self.budget_bytes
        total = sum(self._sizes.values())
        for k in list(self._data):
            over_count = self.max_entries is not None and len(self._data) > self.max_entries
            if total <= budget and not over_count:
                break
            if k == keep:
                continue
            total -= self._sizes.pop(k)
            self._data.pop(k)
            self.evictions += 1

    def pop(self, key: Hashable) -> None:
        with self._lock:
            self._data.pop(key, None)
            self._sizes.pop(key, None)

    def clear(self) -> None:
        with self._lock:
            self._data.clear()
            self._sizes.clear()

    def get_or_compute(self, key: Hashable, compute: Callable[[], Any]) -> Any:
        """The entry of ``key``, computed by ``compute()`` and stored on a miss; threads
        asking for the same missing key at once wait for one computation (other keys do
        not wait for it).  A value too large to store is still returned."""
        try:
            return self.get(key)
        except KeyError:
            pass
        with self._lock:
            lock = self._key_locks.setdefault(key, threading.Lock())
        with lock:
            try:
                return self.get(key)
            except KeyError:
                pass
            value = compute()
            self.put(key, value)
        with self._lock:
            self._key_locks.pop(key, None)
        return value

    def summary(self) -> str:
        return (
            f"{self.name}: {len(self)} entries, {format_bytes(self.nbytes)} of "
            f"{format_bytes(self.budget_bytes)}"
        )
