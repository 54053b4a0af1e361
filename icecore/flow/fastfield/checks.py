"""The checks on tabulated cells: flags from the centre errors (:func:`_flags`), the cells
next to the wake's trailing lines (:func:`_near_lines`, :func:`_frame_near_lines`), and the
cluster tier's complement tables (:class:`Complements`), flagged on their own errors."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from icecore.flow.fastfield.grids import Grids
from icecore.flow.fastfield.store import _index_box
from icecore.flow.field import FieldTables


def _live_lines(wake: FieldTables) -> tuple[np.ndarray, np.ndarray]:
    """The wake edges that carry circulation: their start and end points (m)."""
    live = np.flatnonzero(wake.gamma != 0.0)
    return wake.verts[wake.edges[live, 0]], wake.verts[wake.edges[live, 1]]


def _within(c: np.ndarray, a: np.ndarray, ab: np.ndarray, r: float) -> np.ndarray:
    """Whether the points ``c`` (..., 3) lie within ``r`` of the segment a -> a + ab."""
    t = np.clip(((c - a) @ ab) / max(float(ab @ ab), 1e-300), 0.0, 1.0)
    return np.sum((c - a - t[..., None] * ab) ** 2, axis=-1) <= r * r


def _frame_near_lines(frames: list, wake: FieldTables, reach: float = 1.5) -> np.ndarray:
    """(cells,) bool: the release grids' cells whose centre lies within ``reach`` of their
    level's largest step of a wake edge that carries circulation (see
    :func:`_near_lines`)."""
    a_all, b_all = _live_lines(wake)
    ab_all = b_all - a_all
    out = []
    for o, b, n in frames:
        c = o + (_index_box(np.zeros(3, np.int64), n - 1) + 0.5) @ b.T
        r = reach * float(np.linalg.norm(b, axis=0).max())
        near = np.zeros(len(c), dtype=bool)
        lo, hi = c.min(axis=0) - r, c.max(axis=0) + r
        for a, ab in zip(a_all, ab_all):
            if np.any(np.minimum(a, a + ab) > hi) or np.any(np.maximum(a, a + ab) < lo):
                continue
            near |= _within(c, a, ab, r)
        out.append(near)
    return np.concatenate(out) if out else np.zeros(0, dtype=bool)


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
    """The cluster tier's complement tables: where a cell of the groups' shared level has
    the flagged groups ``members[mem_off[s]:mem_off[s+1]]`` (set s), the sum of every other
    group's grid is tabulated once, as grid s of ``values`` (each the shared level's
    node count), and flagged on its own error at the full budget.  A point in a cell of
    set s (``cell_set``, -1 where none serves) then reads one grid and sums its flagged
    groups exactly, instead of reading every group's grid."""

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
        return self.values.nbytes + self.cell_set.nbytes


def complements(grids: Grids, err: np.ndarray, limit: float, max_sets: int = 64) -> Complements:
    """The complement tables of cluster-tier grids (one level per group, all on the same
    nodes) from their values, flags and signed centre errors ``err`` (cells, 3): for the
    ``max_sets`` sets of flagged groups that most cells have (between one group and all
    but one), the other groups' sum and its flags (its centre error is the sum of theirs,
    as the values are)."""
    g = len(grids.h)
    if g < 2 or not all(np.array_equal(grids.shape[c], grids.shape[0]) for c in range(g)):
        return Complements.empty()
    nn = int(np.prod(grids.shape[0]))
    nc = int(np.prod(grids.shape[0] - 1))
    vals = grids.values.reshape(g, nn, 3)
    errs = err.reshape(g, nc, 3)
    flags = grids.flags.reshape(g, nc).astype(bool)
    count = flags.sum(axis=0)
    keys = np.packbits(flags, axis=0, bitorder="little").T  # (cells, bytes): the set
    use = (count >= 1) & (count < g)
    cell_set = np.full(nc, -1, dtype=np.int64)
    if not use.any():
        return Complements.empty()
    uniq, inv, n_cells = np.unique(keys[use], axis=0, return_inverse=True, return_counts=True)
    order = np.argsort(-n_cells, kind="stable")[:max_sets]
    total_v, total_e = vals.sum(axis=0), errs.sum(axis=0)
    level = dataclasses.replace(
        grids,
        origin=grids.origin[:1],
        h=grids.h[:1],
        shape=grids.shape[:1],
        node_off=grids.node_off[:1] * 0,
        cell_off=grids.cell_off[:1] * 0,
    )
    values, members, mem_off = [], [], [0]
    cells = np.flatnonzero(use)
    for s, u in enumerate(order):
        member = np.flatnonzero(np.unpackbits(uniq[u], bitorder="little")[:g])
        w_err = total_e - errs[member].sum(axis=0)
        clean = _flags(level, w_err, limit) == 0
        mine = cells[inv.ravel() == u]
        cell_set[mine[clean[mine]]] = s
        values.append(total_v - vals[member].sum(axis=0))
        members.append(member)
        mem_off.append(mem_off[-1] + len(member))
    return Complements(
        cell_set,
        np.ascontiguousarray(np.concatenate(values)),
        np.array(mem_off, dtype=np.int64),
        np.ascontiguousarray(np.concatenate(members)).astype(np.int64),
    )
