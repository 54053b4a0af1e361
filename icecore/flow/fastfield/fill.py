"""Lazy filling: the whole-body levels tabulated where points read them, block by block
(:class:`_LazyLevels` per tabulation, :class:`_LazyField` per flow)."""

from __future__ import annotations

import threading
import time

import numpy as np

from icecore.flow.fastfield.grids import Grids
from icecore.flow.fastfield.store import _frame_points, _NodeStore, _unique_in
from icecore.flow.fastfield.tabulation import _needs_check
from icecore.flow.kernels.tables import PENDING, WAKE_EXACT, WAKE_GRID, WAKE_GRID_SHARE
from icecore.flow.kernels.tabulate import cell_centre_values, mark_stencils

#: Cells filled together along each axis when a point asks for one (a block of BLOCK^3):
#: a piece reads its neighbours next, and one pass over many cells costs less than many
#: over few.
BLOCK = 4


_BLOCK_CELLS = np.stack(np.meshgrid(*[np.arange(BLOCK)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)


def _cells_of(shape: np.ndarray, cell_off: np.ndarray, cells: np.ndarray):
    """Per level l holding some of ``cells`` (global cell indices, unique): (l, their
    positions in ``cells``, their (m, 3) cell indices)."""
    lev = np.searchsorted(cell_off, cells, side="right") - 1
    for lv in np.unique(lev):
        pos = np.flatnonzero(lev == lv)
        nc = tuple(shape[lv] - 1)
        yield int(lv), pos, np.stack(np.unravel_index(cells[pos] - cell_off[lv], nc), axis=1)


def _neighbours(shape, cell_off, lv: int, ijk: np.ndarray) -> list[np.ndarray]:
    """The global indices of the six face neighbours of level ``lv``'s cells ``ijk`` (m,
    3), which have all six (a full stencil), one array per direction."""
    nc = tuple(shape[lv] - 1)
    out = []
    for axis in range(3):
        for step in (-1, 1):
            nb = ijk.copy()
            nb[:, axis] += step
            out.append(np.ravel_multi_index(nb.T, nc) + cell_off[lv])
    return out


def _stencil_nodes(shape, node_off, lv: int, ijk: np.ndarray) -> np.ndarray:
    """The global indices of the stencil nodes of level ``lv``'s cells ``ijk`` (m, 3)."""
    mask = np.zeros(int(np.prod(shape[lv])), dtype=bool)
    mark_stencils(np.ascontiguousarray(shape[lv]), np.ascontiguousarray(ijk, dtype=np.int64), mask)
    return np.flatnonzero(mask) + node_off[lv]


class _LazyLevels:
    """The whole-body levels of one tabulation (:func:`_raw`), filled where they are read.

    K fields on the lattice levels ``levels``, level l's named ``tags[l]`` (the unit
    solutions' body-and-wake and wake parts) and evaluated by ``evaluate[l]``;
    :meth:`ensure` gives cells their centre errors (the interpolation's against the tree
    sum, as :func:`_tabulate` computes them: 0 for a cell it does not check) and their
    stencils' node values, all through the store, so every number is the one a table
    tabulated whole holds."""

    def __init__(self, levels, hs, evaluate, store: _NodeStore, tags: list, nested=True):
        self.origin = np.array([lv[0] for lv in levels])
        self.shape = np.array([lv[1] for lv in levels], dtype=np.int64)
        self.h = np.asarray(hs, dtype=np.float64)
        self.i0 = [lv[2] for lv in levels]
        self.node_off = np.cumsum([0] + [int(np.prod(n)) for n in self.shape[:-1]]).astype(np.int64)
        self.cell_off = np.cumsum([0] + [int(np.prod(n - 1)) for n in self.shape[:-1]]).astype(
            np.int64
        )
        n_nodes = int(sum(np.prod(n) for n in self.shape))
        n_cells = int(sum(np.prod(n - 1) for n in self.shape))
        self.evaluate, self.store, self.tags = evaluate, store, tags
        self.values = [np.zeros((n_nodes, 3)) for _ in tags[0]]
        self.err = [np.zeros((n_cells, 3)) for _ in tags[0]]
        self.node_done = np.zeros(n_nodes, dtype=bool)
        full = []
        for n in self.shape:
            f = np.zeros(tuple(n - 1), dtype=bool)
            f[1:-1, 1:-1, 1:-1] = True
            full.append(f.ravel())
        #: the cells with a whole stencil inside their level (the only ones read)
        self.full = np.concatenate(full)
        #: the cells :func:`_tabulate` checks (the others' error is 0): with ``nested``, not
        #: those wholly inside a finer level's served region
        self.checked = self.full.copy()
        if nested:
            todo = [_needs_check(self.origin, self.h, self.shape, lv) for lv in range(len(self.h))]
            self.checked &= np.concatenate(todo).astype(bool)
        self.check_done = ~self.checked
        #: the cells some flow's pieces have asked for (with their blocks): a new flow on
        #: these levels fills them at once, where the pieces of the last one went
        self.asked = np.zeros(n_cells, dtype=bool)
        self.lock = threading.Lock()

    def pending_grids(self) -> Grids:
        """A flow's grids on these levels before any fill: every value 0, a cell without a
        whole stencil flagged 1 (never read), the others :data:`PENDING`."""
        return Grids(
            self.origin,
            self.h,
            self.shape,
            self.node_off,
            self.cell_off,
            np.zeros((len(self.node_done), 3)),
            np.where(self.full, PENDING, 1).astype(np.uint8),
        )

    def _values(self, lv: int, centre: bool, local: np.ndarray) -> list[np.ndarray]:
        """The fields' values at level ``lv``'s nodes (or cell centres) ``local`` (flat
        indices in the level), through the store."""
        n = self.shape[lv] - (1 if centre else 0)
        box = self.store.box(self.tags[lv], self.h[lv], centre, self.i0[lv], n)
        box.fill(local, self.evaluate[lv])
        return [v[local] for v in box.values]

    def _evaluated(self) -> int:
        return self.store.evaluated

    def ensure(self, cells: np.ndarray) -> None:
        """Centre errors of ``cells`` (global indices) and their stencils' node values."""
        with self.lock:
            cells = _unique_in(cells[~self.check_done[cells]], len(self.check_done))
            for lv, pos, ijk in _cells_of(self.shape, self.cell_off, cells):
                nodes = _stencil_nodes(self.shape, self.node_off, lv, ijk)
                new = nodes[~self.node_done[nodes]]
                if len(new):
                    got = self._values(lv, False, new - self.node_off[lv])
                    for mine, theirs in zip(self.values, got):
                        mine[new] = theirs
                    self.node_done[new] = True
                centres = self._values(lv, True, cells[pos] - self.cell_off[lv])
                ijk = np.ascontiguousarray(ijk)
                for f, v in enumerate(self.values):
                    interp = cell_centre_values(
                        self.origin, self.h, self.shape, self.node_off, v, lv, ijk
                    )
                    self.err[f][cells[pos]] = interp - centres[f]
            self.check_done[cells] = True


class _LazyFrames(_LazyLevels):
    """The release grids of one tabulation (:func:`release_levels`), filled where they
    are read, as :class:`_LazyLevels`: on sheared lattices ``frames`` [(o, b, n)], in
    their index coordinates (origin 0, spacing 1, where the interpolation is the same),
    every readable cell checked (a flagged one falls through to the next level), the K
    fields ``evaluate(points (M, 3)) -> (M, K, 3)`` evaluated point by point (the points
    are their own, off every lattice, so no store keeps them)."""

    def __init__(self, frames: list, evaluate, k: int):
        zeros = np.zeros(3)
        levels = [(zeros, np.asarray(n, dtype=np.int64), zeros) for _, _, n in frames]
        self.frames = frames
        self.n_evaluated = 0
        super().__init__(levels, np.ones(len(frames)), evaluate, None, [[None] * k], False)

    def _values(self, lv: int, centre: bool, local: np.ndarray) -> list[np.ndarray]:
        o, b, _ = self.frames[lv]
        n = self.shape[lv] - (1 if centre else 0)
        idx = np.stack(np.unravel_index(local, tuple(n)), axis=1)
        got = self.evaluate(np.ascontiguousarray(_frame_points(o, b, idx, centre)))
        self.n_evaluated += len(local)
        return [got[:, f] for f in range(got.shape[1])]

    def _evaluated(self) -> int:
        return self.n_evaluated

    @property
    def mats(self) -> np.ndarray:
        """The frames (L, 4, 3) that map a point to the lattices' index coordinates
        (:func:`~icecore.flow.kernels.tables.frame_lookup`)."""
        m = [np.vstack([o, np.linalg.inv(b)]) for o, b, _ in self.frames]
        return np.ascontiguousarray(np.array(m).reshape(-1, 4, 3))


class _LazyField:
    """One flow's whole-body grid (``grid``, with the wake's part alone at its nodes,
    ``wake``), filled where points read it from the lazy levels of its parts ``[(c,
    levels, f, f_wake)]``: the flow is sum_k c_k (field f of levels_k), as
    :func:`_combine` sums whole tables.  A filled cell's flag is 0 where the sum's centre
    error passes (:func:`_flags`: the cell's and its six neighbours' errors within
    ``limit`` m/s) away from the wake's lines (``near_wake``, :func:`_near_lines`),
    :data:`~icecore.flow.kernels.tables.WAKE_EXACT` where it does not but the body's
    alone does (the wake is then summed exactly),
    :data:`~icecore.flow.kernels.tables.WAKE_GRID` where the body's fails but the wake's
    alone passes at :data:`~icecore.flow.kernels.tables.WAKE_GRID_SHARE` of ``limit``
    away from its lines (the body then from the near tiers, the wake from its table), 1
    where both fail; one not filled yet is :data:`~icecore.flow.kernels.tables.PENDING`.

    The release grids' cells fill the same way from their parts' :class:`_LazyFrames`
    (``wake`` None, ``f_wake`` unused; ``near_wake`` a function of the cells): a filled
    cell is 0 where the sum's check passes away from the wake's lines, else 1."""

    def __init__(self, grid: Grids, wake, parts: list, limit: float, near_wake):
        self.grid, self.wake, self.parts = grid, wake, parts
        self.limit, self.near_wake = float(limit), near_wake
        lazy = parts[0][1]
        self.checked = lazy.checked
        n_cells = len(grid.flags)
        self.err = np.zeros((n_cells, 3))
        self.wake_err = np.zeros((n_cells, 3) if wake is not None else (0, 3))
        self.check_done = ~self.checked
        self.node_done = np.zeros(len(grid.values), dtype=bool)
        #: the lattice points this flow's fills evaluated (not those other flows had),
        #: the fills and their time (s)
        self.evaluated = 0
        self.fills = 0
        self.fill_s = 0.0
        self.lock = threading.Lock()
        # what earlier flows on the same levels asked for costs this one a combination
        known = np.zeros(n_cells, dtype=bool)
        for _, lv, _, _ in parts:
            known |= lv.asked
        if known.any():
            self.fill(np.flatnonzero(known))

    def _combined(self, which: str, idx: np.ndarray, wake: bool) -> np.ndarray:
        out = None
        for c, lazy, f, fw in self.parts:
            part = c * getattr(lazy, which)[fw if wake else f][idx]
            out = part if out is None else out + part
        return out

    def fill(self, cells: np.ndarray) -> None:
        """Tabulate the blocks of the cells ``cells`` (global indices) asks for."""
        g = self.grid
        flags = g.flags
        with self.lock:
            cells = np.unique(np.asarray(cells, dtype=np.int64))
            cells = cells[flags[cells] == PENDING]
            if not len(cells):
                return
            t0 = time.perf_counter()
            # the blocks, their full-stencil cells still pending
            blocks = []
            for lv, _, ijk in _cells_of(g.shape, g.cell_off, cells):
                nc = g.shape[lv] - 1
                nb = -(-nc // BLOCK)
                occupied = _unique_in(
                    np.ravel_multi_index((ijk // BLOCK).T, tuple(nb)), np.prod(nb)
                )
                b0 = np.stack(np.unravel_index(occupied, tuple(nb)), axis=1) * BLOCK
                c = (b0[:, None, :] + _BLOCK_CELLS[None]).reshape(-1, 3)
                c = c[np.all((c >= 1) & (c <= nc - 2), axis=1)]
                blocks.append(np.ravel_multi_index(c.T, tuple(nc)) + g.cell_off[lv])
            block = _unique_in(np.concatenate(blocks), len(flags))
            block = block[flags[block] == PENDING]
            # the cells whose errors their flags grow from: themselves and six neighbours
            near = [block]
            for lv, _, ijk in _cells_of(g.shape, g.cell_off, block):
                near += _neighbours(g.shape, g.cell_off, lv, ijk)
            near = _unique_in(np.concatenate(near), len(flags))
            checks = near[self.checked[near]]
            seen = set()
            for _, lazy, _, _ in self.parts:
                if id(lazy) not in seen:
                    seen.add(id(lazy))
                    n0 = lazy._evaluated()
                    lazy.ensure(checks)
                    self.evaluated += lazy._evaluated() - n0
                    lazy.asked[block] = True
            new = checks[~self.check_done[checks]]
            self.err[new] = self._combined("err", new, False)
            if self.wake is not None:
                self.wake_err[new] = self._combined("err", new, True)
            self.check_done[new] = True
            # the nodes the block's read cells interpolate from
            read = block[self.checked[block]]
            for lv, _, ijk in _cells_of(g.shape, g.cell_off, read):
                nodes = _stencil_nodes(g.shape, g.node_off, lv, ijk)
                nodes = nodes[~self.node_done[nodes]]
                g.values[nodes] = self._combined("values", nodes, False)
                if self.wake is not None:
                    self.wake[nodes] = self._combined("values", nodes, True)
                self.node_done[nodes] = True
            # flags as in a whole table: bad in the cell or a neighbour, by the sum's
            # error, or by the body's alone (the wake then summed exactly)
            has_wake = self.wake is not None
            bad = [np.zeros(len(flags), dtype=bool) for _ in range(3 if has_wake else 1)]
            bad[0][near] = np.abs(self.err[near]).max(axis=1) > self.limit
            if has_wake:
                body_err = self.err[near] - self.wake_err[near]
                bad[1][near] = np.abs(body_err).max(axis=1) > self.limit
                bad[2][near] = (
                    np.abs(self.wake_err[near]).max(axis=1) > WAKE_GRID_SHARE * self.limit
                )
            grown = [np.zeros(len(block), dtype=bool) for _ in bad]
            for lv, pos, ijk in _cells_of(g.shape, g.cell_off, block):
                for idx in [block[pos]] + _neighbours(g.shape, g.cell_off, lv, ijk):
                    for mine, b in zip(grown, bad):
                        mine[pos] |= b[idx]
            line = self.near_wake(block) if callable(self.near_wake) else self.near_wake[block]
            total = grown[0]
            if has_wake:
                body, wake = grown[1], grown[2]
                near_tiers = np.where(~wake & ~line, WAKE_GRID, 1)
                out = np.where(~total & ~line, 0, np.where(~body, WAKE_EXACT, near_tiers))
            else:
                out = np.where(~total & ~line, 0, 1)
            flags[block] = out.astype(np.uint8)
            self.fills += 1
            self.fill_s += time.perf_counter() - t0

    @property
    def nbytes(self) -> int:
        """Bytes of this flow's own arrays (its errors and masks; the grid is counted
        with the field, the levels with the flow basis's store)."""
        return int(self.err.nbytes + self.wake_err.nbytes + self.node_done.nbytes)

    def complete(self) -> None:
        """Fill every cell (the whole table, as it was built before tables were lazy)."""
        self.fill(np.flatnonzero(self.grid.flags == PENDING))
