"""The node store: tabulated values kept per lattice point (:class:`_NodeStore`), so that
plans whose levels overlap evaluate only the points the earlier ones lacked, and the
lattices those points lie on (:func:`_lattice`)."""

from __future__ import annotations

import numpy as np


def _lattice(lo: np.ndarray, hi: np.ndarray, h: float, anchor: np.ndarray) -> tuple:
    """The level of spacing h covering [lo, hi] with one spare node on each side (the
    tricubic stencil), its nodes on the lattice ``anchor + h (i, j, k)``: (origin, node
    counts, index of its first node).  Two plans' levels of one spacing share their nodes
    wherever they overlap (:class:`_NodeStore`)."""
    i0 = np.floor((lo - anchor) / h).astype(np.int64) - 1
    i1 = np.ceil((hi - anchor) / h).astype(np.int64) + 1
    return anchor + h * i0, i1 - i0 + 1, i0


def _lattice_points(anchor: np.ndarray, h: float, idx: np.ndarray, centre: bool) -> np.ndarray:
    """(m, 3) m: the lattice points ``idx`` (m, 3) of spacing ``h``, nodes or cell centres.
    Every point the store evaluates is computed here, so that a point reached through two
    spacings (a 0.05 m node is also a 0.025 m one, :class:`_TierSums`) has the same bits."""
    return anchor + h * (idx + (0.5 if centre else 0.0))


def _frame_points(o: np.ndarray, b: np.ndarray, idx: np.ndarray, centre: bool) -> np.ndarray:
    """(m, 3) m: the points ``idx`` (m, 3) of the sheared lattice ``o + b @ (i, j, k)``
    (a release grid's), nodes or cell centres, summed column by column so that a point's
    bits do not depend on which others are computed with it (a lazily filled cell's
    stencil equals a whole table's)."""
    t = idx + (0.5 if centre else 0.0)
    return o + t[:, :1] * b[:, 0] + t[:, 1:2] * b[:, 1] + t[:, 2:3] * b[:, 2]


def _index_box(i0: np.ndarray, n: np.ndarray) -> np.ndarray:
    """(prod n, 3) int64 lattice indices of the box of n nodes from i0, C order (i, j, k)."""
    axes = [i0[d] + np.arange(n[d], dtype=np.int64) for d in range(3)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


class _NodeStore:
    """Tabulated values at lattice points, evaluated on demand and kept, so that plans whose
    levels overlap (another span station, other release points) evaluate only the points
    the earlier ones did not: a study's release stations need no tables of their own.

    Point (i, j, k) of spacing h lies at ``anchor + h (i, j, k)`` (a node) or at
    ``anchor + h (i + 1/2, j + 1/2, k + 1/2)`` (a cell centre), whatever box a plan cuts,
    and its value does not depend on which points were evaluated with it, so a table
    assembled from the store equals one tabulated afresh, bitwise.  The values are kept
    per field and box of a plan's level (:meth:`box`); a box takes what the field's other
    boxes of the same lattice already hold before anything is evaluated.  ``evaluated``
    counts the points evaluated so far (tree sums: not those :class:`_TierSums` served)."""

    def __init__(self, anchor: np.ndarray):
        self.anchor = anchor
        self.families: dict = {}
        self.evaluated = 0

    def box(self, tags: list, h: float, centre: bool, i0: np.ndarray, n: np.ndarray) -> _Boxes:
        """The boxes of ``n`` (3,) lattice points from index ``i0`` (3,) of the fields
        ``tags`` at spacing ``h`` (nodes, or cell centres with ``centre``), filled
        together."""
        i0, n = np.asarray(i0, np.int64), np.asarray(n, np.int64)
        boxes = []
        for tag in tags:
            family = self.families.setdefault((tag, float(h), bool(centre)), [])
            found = [b for b in family if np.array_equal(b.i0, i0) and np.array_equal(b.n, n)]
            if not found:
                found = [_Box(family, i0, n)]
                family.append(found[0])
            boxes.append(found[0])
        return _Boxes(self, boxes, float(h), bool(centre))


class _Box:
    """One field's values at the points of one box of a :class:`_NodeStore` (C order),
    ``done`` where they are known."""

    def __init__(self, family: list, i0: np.ndarray, n: np.ndarray):
        self.family, self.i0, self.n = family, i0, n
        self.values = np.zeros((int(np.prod(n)), 3))
        self.done = np.zeros(int(np.prod(n)), dtype=bool)

    def take(self, flat: np.ndarray) -> None:
        """Copy what the field's other boxes hold of the points ``flat``."""
        if len(self.family) == 1:
            return
        need = _unique_in(flat[~self.done[flat]], len(self.done))
        if not len(need):
            return
        idx = self.i0 + np.stack(np.unravel_index(need, tuple(self.n)), axis=1)
        for other in self.family:
            if other is self:
                continue
            loc = idx - other.i0
            pos = np.flatnonzero(~self.done[need] & np.all((loc >= 0) & (loc < other.n), axis=1))
            if not len(pos):
                continue
            of = np.ravel_multi_index(loc[pos].T, tuple(other.n))
            ok = other.done[of]
            self.values[need[pos[ok]]] = other.values[of[ok]]
            self.done[need[pos[ok]]] = True


class _Boxes:
    """The boxes of the K fields one evaluation fills together (:meth:`_NodeStore.box`)."""

    def __init__(self, store: _NodeStore, boxes: list, h: float, centre: bool):
        self.store, self.boxes, self.h, self.centre = store, boxes, h, centre
        self.values = [b.values for b in boxes]

    def fill(self, flat: np.ndarray, evaluate) -> None:
        """Make the points ``flat`` (indices into the boxes) known: from each field's other
        boxes where they hold them, else through ``evaluate(points (m, 3)) -> (m, K, 3)``,
        every field at once."""
        miss = np.zeros(len(flat), dtype=bool)
        for b in self.boxes:
            b.take(flat)
            miss |= ~b.done[flat]
        need = _unique_in(flat[miss], len(self.boxes[0].done))
        if not len(need):
            return
        b0 = self.boxes[0]
        idx = b0.i0 + np.stack(np.unravel_index(need, tuple(b0.n)), axis=1)
        v = evaluate(_lattice_points(self.store.anchor, self.h, idx, self.centre))
        self.store.evaluated += len(need)
        for f, b in enumerate(self.boxes):
            new = ~b.done[need]
            b.values[need[new]] = v[new, f]
            b.done[need[new]] = True


def _unique_in(idx: np.ndarray, n: int) -> np.ndarray:
    """``np.unique(idx)`` for indices in 0 .. n-1, by a mask: no sort of the many repeats
    a set of stencils or blocks holds."""
    mask = np.zeros(n, dtype=bool)
    mask[idx] = True
    return np.flatnonzero(mask)
