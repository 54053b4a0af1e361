"""Tabulating fields on grid levels with each cell's centre error (:func:`_tabulate`), on
lattice levels through the node store (:func:`_tabulate_lattice`)."""

from __future__ import annotations

import numpy as np

from icecore.flow.fastfield.grids import Grids
from icecore.flow.fastfield.store import _index_box, _NodeStore
from icecore.flow.kernels.tabulate import grid_cell_values


def _needs_check(origin, h, shape, lev) -> np.ndarray:
    """(cells,) uint8: 1 for the cells of level ``lev`` that some point reads, those not
    wholly inside a finer level's served region.  (A cell only partly inside one serves
    the rest of itself, so it is checked even where its centre lies in the finer level.)"""
    n = shape[lev] - 1
    lo = [origin[lev, d] + h[lev] * np.arange(n[d]) for d in range(3)]
    covered = np.zeros(tuple(n), dtype=bool)
    for finer in range(lev):
        masks = []
        for d in range(3):
            f0 = (lo[d] - origin[finer, d]) / h[finer]
            f1 = (lo[d] + h[lev] - origin[finer, d]) / h[finer]
            masks.append((f0 >= 1.0) & (f1 <= shape[finer, d] - 2.0))
        covered |= masks[0][:, None, None] & masks[1][None, :, None] & masks[2][None, None, :]
    return np.ascontiguousarray((~covered).ravel().astype(np.uint8))


def _tabulate(origin, h, shape, values_at, k: int) -> list[tuple[Grids, np.ndarray]]:
    """Tabulate k fields on the levels of ``origin`` (L, 3), ``h`` (L,), ``shape`` (L, 3)
    (node (i, j, k) of level l at ``origin[l] + h[l] (i, j, k)``), through ``values_at(l,
    centre, idx)``: the k fields' (M, 3) values at level l's nodes ``idx`` (M, 3), or at
    the centres of the cells they start (``centre``).  Per field, the grids (flags unset)
    and, per cell, the interpolation's error at its centre ((cells, 3), m/s, signed:
    linear in the strengths like the values; 0 where a cell is not checked: one wholly
    inside a finer level's served region is never read)."""
    shape = np.asarray(shape, dtype=np.int64)
    values = [
        values_at(lev, False, _index_box(np.zeros(3, np.int64), n)) for lev, n in enumerate(shape)
    ]
    node_off = np.cumsum([0] + [int(np.prod(n)) for n in shape[:-1]]).astype(np.int64)
    cell_off = np.cumsum([0] + [int(np.prod(n - 1)) for n in shape[:-1]]).astype(np.int64)
    n_cells = int(sum(np.prod(n - 1) for n in shape))
    fields = [np.ascontiguousarray(np.concatenate([v[f] for v in values])) for f in range(k)]
    errs = [[] for _ in fields]
    for lev, n in enumerate(shape):
        ncell = int(np.prod(n - 1))
        todo_lev = _needs_check(origin, h, shape, lev)
        interps = [
            grid_cell_values(origin, h, shape, node_off, v, lev, ncell, todo_lev) for v in fields
        ]
        # cells without a full stencil, or served by a finer level, are not checked (inf)
        todo = np.isfinite(interps[0][:, 0])
        exact = values_at(lev, True, _index_box(np.zeros(3, np.int64), n - 1)[todo])
        for f, interp in enumerate(interps):
            err = np.zeros((ncell, 3))
            err[todo] = interp[todo] - exact[f]
            errs[f].append(err)
    return [
        (
            Grids(origin, h, shape, node_off, cell_off, v, np.zeros(n_cells, dtype=np.uint8)),
            np.concatenate(e),
        )
        for v, e in zip(fields, errs)
    ]


def _tabulate_lattice(levels, hs, evaluate, store: _NodeStore, tags: list):
    """:func:`_tabulate` on lattice levels (:func:`_lattice`), through ``store``:
    ``evaluate`` (points (M, 3) -> velocities (M, K, 3) of the K fields named by ``tags``)
    runs only where the store lacks a value."""
    origin = np.array([lv[0] for lv in levels])
    shape = np.array([lv[1] for lv in levels], dtype=np.int64)
    h = np.asarray(hs, dtype=np.float64)

    def values_at(lev, centre, idx):
        n = shape[lev] - (1 if centre else 0)
        box = store.box(tags, hs[lev], centre, levels[lev][2], n)
        flat = np.ravel_multi_index(idx.T, tuple(n))
        box.fill(flat, evaluate)
        return [v[flat] for v in box.values]

    return _tabulate(origin, h, shape, values_at, len(tags))
