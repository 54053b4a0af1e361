"""The checks on tabulated cells: flags from the centre errors (:func:`_flags`), the cells
next to the wake's trailing lines (:func:`_near_lines`, :func:`_frame_near_lines`), and the
cluster tier's complement tables (:class:`Complements`), flagged on their own errors."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from icecore.flow.fastfield.grids import Grids
from icecore.flow.fastfield.store import _frame_points
from icecore.flow.field import FieldTables


def _live_lines(wake: FieldTables) -> tuple[np.ndarray, np.ndarray]:
    """The wake edges that carry circulation: their start and end points (m)."""
    live = np.flatnonzero(wake.gamma != 0.0)
    return wake.verts[wake.edges[live, 0]], wake.verts[wake.edges[live, 1]]


def _within(c: np.ndarray, a: np.ndarray, ab: np.ndarray, r: float) -> np.ndarray:
    """Whether the points ``c`` (..., 3) lie within ``r`` of the segment a -> a + ab."""
    t = np.clip(((c - a) @ ab) / max(float(ab @ ab), 1e-300), 0.0, 1.0)
    return np.sum((c - a - t[..., None] * ab) ** 2, axis=-1) <= r * r


def _frame_near_lines(frames: list, wake: FieldTables, reach: float = 1.5):
    """A function of the release grids' cells (global indices, levels' cells in order)
    -> (m,) bool: those whose centre lies within ``reach`` of their level's largest step
    of a wake edge that carries circulation (see :func:`_near_lines`)."""
    a_all, b_all = _live_lines(wake)
    ab_all = b_all - a_all
    shape = np.array([n for _, _, n in frames], dtype=np.int64)
    cell_off = np.cumsum([0] + [int(np.prod(n - 1)) for n in shape[:-1]]).astype(np.int64)

    def near(cells: np.ndarray) -> np.ndarray:
        out = np.zeros(len(cells), dtype=bool)
        lev = np.searchsorted(cell_off, cells, side="right") - 1
        for lv in np.unique(lev):
            o, b, n = frames[lv]
            pos = np.flatnonzero(lev == lv)
            ijk = np.stack(np.unravel_index(cells[pos] - cell_off[lv], tuple(n - 1)), axis=1)
            c = _frame_points(o, b, ijk, True)
            r = reach * float(np.linalg.norm(b, axis=0).max())
            lo, hi = c.min(axis=0) - r, c.max(axis=0) + r
            hit = np.zeros(len(c), dtype=bool)
            for a, ab in zip(a_all, ab_all):
                if np.any(np.minimum(a, a + ab) > hi) or np.any(np.maximum(a, a + ab) < lo):
                    continue
                hit |= _within(c, a, ab, r)
            out[pos] = hit
        return out

    return near


def _flags(grids: Grids, err: np.ndarray, limit: float) -> np.ndarray:
    """(cells,) uint8: 1 where the centre error ``err`` (cells, 3) exceeds ``limit`` (m/s)
    in a component, and next to such a cell (the largest errors of a clean cell sit next
    to a flagged one)."""
    flags = []
    for lev, part in enumerate(np.split(np.abs(err).max(axis=1), grids.cell_off[1:])):
        bad = (part > limit).reshape(tuple(grids.shape[lev] - 1))
        grown = bad.copy()
        for axis in range(3):
            grown |= np.roll(bad, 1, axis=axis) | np.roll(bad, -1, axis=axis)
        flags.append(grown.ravel().astype(np.uint8))
    return np.ascontiguousarray(np.concatenate(flags))


def _near_lines(grids: Grids, wake: FieldTables, reach: float = 1.5) -> np.ndarray:
    """(cells,) bool: the cells whose centre lies within ``reach`` of their level's spacing
    of a wake edge that carries circulation.  A trailing vortex line through a cell bends
    the field between the nodes more than the centre check sees; where the line runs
    through the cell centres themselves the check sees only its regularised core (measured
    on the small aircraft: 2.5e-3 U one centimetre from a trailing line in 0.2 m cells
    whose centres it crosses, every centre passing).  The error next to the wake is the
    same for reaches of 1 to 2.5 spacings (3.65e-4 U at the test's points); 1.5 leaves a
    margin for 0.6 % more cells summing the wake."""
    out = []
    for lev in range(len(grids.h)):
        h = float(grids.h[lev])
        n = grids.shape[lev] - 1
        o = grids.origin[lev] + 0.5 * h
        near = np.zeros(tuple(n), dtype=bool)
        r = reach * h
        for a, b in zip(*_live_lines(wake)):
            i0 = np.maximum(np.floor((np.minimum(a, b) - r - o) / h).astype(np.int64), 0)
            i1 = np.minimum(np.ceil((np.maximum(a, b) + r - o) / h).astype(np.int64) + 1, n)
            if np.any(i1 <= i0):
                continue
            axes = [o[d] + h * np.arange(i0[d], i1[d]) for d in range(3)]
            c = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
            near[i0[0] : i1[0], i0[1] : i1[1], i0[2] : i1[2]] |= _within(c, a, b - a, r)
        out.append(near.ravel())
    return np.concatenate(out) if out else np.zeros(0, dtype=bool)


@dataclass(frozen=True, eq=False)
class Complements:
    """The cluster tier's complement tables.  ``values`` holds the sum of every group's
    grid, on the groups' shared level.  A cell of set s (``cell_set``, -1 where none
    serves) sums the groups ``members[mem_off[s]:mem_off[s+1]]`` exactly: a point there
    reads ``values``, and for each of those groups takes away its grid's part and adds its
    exact sum, instead of reading every group's grid."""

    cell_set: np.ndarray
    values: np.ndarray
    mem_off: np.ndarray
    members: np.ndarray

    @classmethod
    def empty(cls) -> Complements:
        i0 = np.zeros(1, dtype=np.int64)
        return cls(np.zeros(0, dtype=np.int64), np.zeros((0, 3)), i0, np.zeros(0, np.int64))

    def args(self) -> tuple:
        return (self.cell_set, self.values, self.mem_off, self.members)

    @property
    def nbytes(self) -> int:
        return self.values.nbytes + self.cell_set.nbytes + self.members.nbytes

    @property
    def exact_groups(self) -> float:
        """The groups a cell sums exactly, on average over the cells."""
        if not self.cell_set.size:
            return 0.0
        return float(np.mean(np.diff(self.mem_off)[self.cell_set]))


def complements(grids: Grids, err: np.ndarray, limit: float) -> Complements:
    """The complement tables of cluster-tier grids (one level per group, all on the same
    nodes) from their values and centre errors ``err`` (cells, 3).

    In each cell the groups are taken from their grids smallest error first, as long as
    the sum of their errors stays within ``limit`` (m/s), and the rest are summed exactly.
    A group's error in a cell is the largest component of its centre error there and in
    the six neighbours (the largest errors of a clean cell sit next to a flagged one, as
    :func:`_flags` has it).  Adding the errors' sizes leaves no room for their signs to
    cancel at the centres and not between them.  A group flagged at its equal share of
    the budget has an error above ``limit / groups``, so a cell never sums more groups
    exactly than those flags would have it; next to the wing, where a few nearby
    clusters carry most of the error, it sums far fewer."""
    g = len(grids.h)
    if g < 1 or not all(np.array_equal(grids.shape[c], grids.shape[0]) for c in range(g)):
        return Complements.empty()
    nn = int(np.prod(grids.shape[0]))
    cells = tuple(int(n) for n in grids.shape[0] - 1)
    size = np.abs(err).max(axis=1).reshape(g, *cells)
    grown = size.copy()
    for axis in (1, 2, 3):
        grown = np.maximum(
            grown, np.maximum(np.roll(size, 1, axis=axis), np.roll(size, -1, axis=axis))
        )
    grown = grown.reshape(g, -1)
    order = np.argsort(grown, axis=0, kind="stable")
    kept = np.cumsum(np.take_along_axis(grown, order, axis=0), axis=0) <= limit
    exact = np.zeros_like(kept)
    np.put_along_axis(exact, order, ~kept, axis=0)
    keys = np.packbits(exact, axis=0, bitorder="little").T  # (cells, bytes): the set
    uniq, inv = np.unique(keys, axis=0, return_inverse=True)
    members = [np.flatnonzero(np.unpackbits(u, bitorder="little")[:g]) for u in uniq]
    return Complements(
        np.ascontiguousarray(inv.reshape(-1).astype(np.int64)),
        np.ascontiguousarray(grids.values.reshape(g, nn, 3).sum(axis=0)),
        np.cumsum([0] + [len(m) for m in members]).astype(np.int64),
        np.ascontiguousarray(np.concatenate(members)).astype(np.int64),
    )
