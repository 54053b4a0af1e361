"""What a :class:`~icecore.flow.solution.FlowSolution` or a
:class:`~icecore.flow.basis.FlowBasis` computes once and keeps: one explicit object, the
``cache`` field of each, in place of attributes written into their ``__dict__`` by the
modules that fill them."""

from __future__ import annotations

import threading
import weakref
from dataclasses import dataclass, field
from typing import Any

__all__ = ["FlowCaches"]


#: The flow bases that solutions unpickled in this process came with, by their
#: :attr:`~icecore.flow.basis.FlowBasis.token` (held while a solution holds them).
_RECEIVED: weakref.WeakValueDictionary = weakref.WeakValueDictionary()


@dataclass(eq=False)
class FlowCaches:
    """The caches of one solution or basis (each filled by the module named).

    Attributes
    ----------
    basis : weakref.ref or None
        A solution combined from a :class:`~icecore.flow.basis.FlowBasis`: a weak reference
        to it (:meth:`FlowBasis.solution`), so that its fast field is combined from the
        basis's tabulated unit solutions (:mod:`icecore.flow.fastfield.combine`) and an
        evicted basis is neither kept alive nor counted in the solution's bytes.
    fast : dict
        :meth:`FlowSolution.fast_field` tables by :meth:`FlowSolution.fast_field_key`, and
        ``"exact"`` (:meth:`FlowSolution.exact_field`).
    topology, tables : dict
        :class:`~icecore.flow.field.FieldTopology` and :class:`~icecore.flow.field.FieldTables`
        per core ratio (:meth:`FlowSolution.field_topology`, ``field_tables``).
    nodes : _NodeStore or None
        The fast field's velocities at lattice nodes already evaluated
        (:func:`icecore.flow.fastfield.combine._raw`), on a basis or a solution tabulated
        on its own.
    raw : dict
        A basis: its unit solutions tabulated on a plan's grids, by plan key and unit key
        (:func:`icecore.flow.fastfield.combine._basis_parts`), under ``lock``.
    lock : threading.Lock
        Guards ``raw``.

    held : FlowBasis or None
        A solution unpickled in another process: the basis it came with, held strongly
        (no cache of that process holds it), which ``basis`` refers to; the solutions of
        one basis unpickled there share one copy of it (by its ``token``).

    Pickled (a solution sent to a Dask worker) without ``fast`` (tables that fill as
    pieces read them, under a lock) and with the basis ``basis`` refers to, if alive: the
    worker tabulates its own fast field, combined from the same basis as in the process
    it came from, so to the bit the same (tabulated on its own it differs by rounding,
    and by which cells are flagged).  The lock is made anew on unpickling.
    """

    basis: weakref.ref | None = None
    fast: dict = field(default_factory=dict)
    topology: dict = field(default_factory=dict)
    tables: dict = field(default_factory=dict)
    nodes: Any = None
    raw: dict = field(default_factory=dict)
    lock: Any = field(default_factory=threading.Lock)
    held: Any = None

    def __getstate__(self) -> dict:
        state = {
            k: v for k, v in self.__dict__.items() if k not in ("basis", "fast", "lock", "held")
        }
        state["held"] = self.basis() if self.basis is not None else None
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        if self.held is not None and getattr(self.held, "token", None) is not None:
            # every solution of one basis received here shares one copy of it, so its node
            # store and unit tables serve them all, as in the process they came from
            self.held = _RECEIVED.setdefault(self.held.token, self.held)
        self.basis = weakref.ref(self.held) if self.held is not None else None
        self.fast = {}
        self.lock = threading.Lock()
