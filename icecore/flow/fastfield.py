"""The fast field-velocity path: the body's perturbation velocity tabulated on nested grids.

Contract: at every point outside the contact margin, ``|V_fast - V_exact| <= tol * U_inf``
(max norm of the components), V_exact being the exact panel sum
(:meth:`FlowSolution.velocity`).

How it is met:

* The velocity is split into the free stream, the body panels' part and the Kutta wake's
  part.  The wake is a handful of vortex segments whose trailing lines run downstream
  through the region the pieces cross, so it is always summed exactly (cheap); only the
  body's part, smooth away from the body, is tabulated.
* Three nested uniform grids: a coarse one over the whole flight domain (shed point to
  past the collection plane), a finer belt around the wing and the finest next to it.  Catmull-Rom tricubic interpolation
  (C1, third order) from the finest level holding the point.
* Every cell is checked once at its centre against the exact sum; a cell whose error
  exceeds ``safety * tol * U`` is flagged, and so are its neighbours (the largest errors of
  a clean cell are next to a flagged one); points in flagged cells get the exact sum.  Cells that
  touch the body fail this check by themselves (the field jumps across the surface).  Points
  outside both grids also get the exact sum.

Built once per flow solution and plane position, cached on the solution
(:meth:`FlowSolution.fast_field`), so it is invalidated with it.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from icecore.flow import kernels
from icecore.flow.field import FieldTables, build_field_tables

__all__ = ["FastField", "build_fast_field", "exact_field", "split_tables"]


@dataclass(frozen=True, eq=False)
class FastField:
    """Grid levels and exact tables for :func:`icecore.flow.kernels.fast_point_velocity`."""

    origin: np.ndarray
    h: np.ndarray
    shape: np.ndarray
    node_off: np.ndarray
    cell_off: np.ndarray
    values: np.ndarray
    flags: np.ndarray
    body: FieldTables
    wake: FieldTables
    qinf: np.ndarray
    tol: float
    info: dict = field(default_factory=dict)

    def args(self) -> tuple:
        """Arguments of :func:`~icecore.flow.kernels.fast_point_velocity` after the point."""
        return (self.origin, self.h, self.shape, self.node_off, self.cell_off, self.values, self.flags,
                self.body.args(), self.wake.args(), self.qinf)

    def flat_args(self) -> tuple:
        """:meth:`args` flattened into 28 arrays (grid levels, body tables, wake tables, free
        stream), the form the trajectory kernels take."""
        return (self.origin, self.h, self.shape, self.node_off, self.cell_off, self.values, self.flags,
                *self.body.args(), *self.wake.args(), self.qinf)

    def velocity(self, points) -> np.ndarray:
        pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))
        return kernels.fast_field_velocity(pts, *self.args())

    @property
    def nbytes(self) -> int:
        return int(self.values.nbytes + self.flags.nbytes)


def split_tables(sol) -> tuple[FieldTables, FieldTables]:
    """Exact tables of the body panels alone and of the wake alone (zero free stream);
    their sum is the whole perturbation velocity."""
    sigma, mu = sol.strengths
    p = sol.panels
    nb = sol.mesh.n_panels
    core = float(sol.flow.core_ratio)
    is_body = np.arange(p.n) < nb
    zero = np.zeros(3)
    body = build_field_tables(p.corners, p.sizes, sigma, mu, nb, zero, core, include=is_body)
    wake = build_field_tables(p.corners, p.sizes, sigma, mu, nb, zero, core, include=~is_body)
    return body, wake


def _no_levels() -> dict:
    return dict(origin=np.zeros((0, 3)), h=np.zeros(0), shape=np.zeros((0, 3), dtype=np.int64), node_off=np.zeros(0, dtype=np.int64),
                cell_off=np.zeros(0, dtype=np.int64), values=np.zeros((0, 3)), flags=np.zeros(0, dtype=np.uint8))


def exact_field(sol) -> FastField:
    """The exact panel sum in the fast path's layout (no grid levels): the same kernel
    serves both velocity models."""
    body, wake = split_tables(sol)
    return FastField(**_no_levels(), body=body, wake=wake, qinf=np.ascontiguousarray(sol.qinf), tol=0.0, info={"model": "exact"})


def _level(lo: np.ndarray, hi: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Origin and node counts of a grid of spacing h covering [lo, hi] with one spare node
    on each side (the tricubic stencil)."""
    n = np.ceil((hi - lo) / h).astype(np.int64) + 3
    origin = lo - h
    return origin, n


def build_fast_field(sol, plane_x: float | None = None, tol: float = 1e-3, h_fine: float | None = None,
                     h_coarse: float | None = None, safety: float = 0.5) -> FastField:
    """Tabulate the body's perturbation velocity of a solved flow.

    Parameters
    ----------
    sol : FlowSolution
    plane_x : float, optional
        Collection plane; the coarse grid reaches 0.5 chord past it (default: 6.5 root chords
        behind the trailing edge).
    tol : float
        Error contract, as a fraction of the free-stream speed.
    h_fine, h_coarse : float, optional
        Grid spacings, m (default 0.05 and 0.25 mean chords; the middle level is twice the
        fine one).
    safety : float
        Cells are flagged exact where the centre error exceeds ``safety * tol * U``.
    """
    t0 = time.perf_counter()
    mesh = sol.mesh
    chord = float(mesh.info.get("mean_chord", np.ptp(mesh.vertices[:, 0]) or 1.0))
    h1 = float(h_fine or 0.05 * chord)
    h0 = float(h_coarse or 0.25 * chord)
    lo = mesh.vertices.min(axis=0)
    hi = mesh.vertices.max(axis=0)
    if plane_x is None:
        plane_x = float(hi[0] + 6.5 * chord)
    span = float(np.ptp(mesh.vertices[:, 1]))
    # nested levels, finest first: around the wing, a belt around it, the flight domain
    # (pieces move downstream and spread a few chords in z)
    lo2 = np.array([lo[0] - 1.5 * chord, lo[1] - 0.4 * span - chord, lo[2] - 3.5 * chord])
    hi2 = np.array([max(hi[0], plane_x) + 0.5 * chord, hi[1] + 0.4 * span + chord, hi[2] + 3.5 * chord])
    spacings = [h1, 2.0 * h1, h0]
    boxes = [(lo - 0.3 * chord, hi + 0.3 * chord), (lo - 1.2 * chord, hi + 1.2 * chord), (lo2, hi2)]
    levels = [_level(b_lo, b_hi, hh) for (b_lo, b_hi), hh in zip(boxes, spacings)]
    hs = np.array(spacings)
    body, wake = split_tables(sol)
    values = []
    node_off, cell_off = [], []
    n_nodes = n_cells = 0
    for origin, n in levels:
        axes = [origin[d] + hs[len(values)] * np.arange(n[d]) for d in range(3)]
        X, Y, Z = np.meshgrid(*axes, indexing="ij")
        pts = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
        values.append(body.velocity(pts))
        node_off.append(n_nodes)
        cell_off.append(n_cells)
        n_nodes += pts.shape[0]
        n_cells += int(np.prod(n - 1))
    origin = np.array([lv[0] for lv in levels])
    shape = np.array([lv[1] for lv in levels], dtype=np.int64)
    values = np.ascontiguousarray(np.concatenate(values))
    node_off = np.array(node_off, dtype=np.int64)
    cell_off = np.array(cell_off, dtype=np.int64)
    t_tab = time.perf_counter() - t0
    limit = safety * tol * sol.flow.speed
    flags = []
    max_err = []
    for lev in range(len(levels)):
        ncell = int(np.prod(shape[lev] - 1))
        err = kernels.grid_cell_errors(origin, hs, shape, node_off, values, body.args(), lev, ncell)
        # cells without a full stencil (err = inf) are never used: leave them out
        bad = (np.isfinite(err) & (err > limit)).reshape(tuple(shape[lev] - 1))
        # the largest errors of a clean cell sit next to a flagged one: grow the flags by a cell
        grown = bad.copy()
        for axis in range(3):
            grown |= np.roll(bad, 1, axis=axis) | np.roll(bad, -1, axis=axis)
        flags.append(grown.ravel().astype(np.uint8))
        finite = err[np.isfinite(err) & (err <= limit)]
        max_err.append(float(finite.max()) if finite.size else 0.0)
    flags = np.ascontiguousarray(np.concatenate(flags))
    info = {
        "setup_s": time.perf_counter() - t0,
        "tabulate_s": t_tab,
        "nodes": int(n_nodes),
        "flagged_fraction": [float(f.mean()) for f in np.split(flags, cell_off[1:])],
        "h": hs.tolist(),
        "plane_x": plane_x,
        "max_centre_error_clean_cells": max_err,
    }
    return FastField(origin, hs, shape, node_off, cell_off, values, flags, body, wake, np.ascontiguousarray(sol.qinf), tol, info)
