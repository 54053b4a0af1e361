"""The build: :func:`build_fast_field` (a solved flow's tabulated field) and
:func:`exact_field` (the exact panel sum in the same layout)."""

from __future__ import annotations

import dataclasses
import threading
import time

import numpy as np

from icecore.flow.fastfield.checks import _flags, _frame_near_lines, _near_lines, complements
from icecore.flow.fastfield.combine import (
    _basis_of,
    _basis_parts,
    _combine,
    _evaluated,
    _group_ranges,
    _raw,
)
from icecore.flow.fastfield.fill import _LazyField
from icecore.flow.fastfield.grids import Grids
from icecore.flow.fastfield.layout import FastField
from icecore.flow.fastfield.plan import (
    RELEASE_LEVELS,
    ReleaseLine,
    _plan_bodies,
    _plan_wing,
    release_levels,
)
from icecore.flow.fastfield.tree import _cluster_tables, _tables, cluster_tree

# guards the node stores of solutions tabulated on their own (a lock kept on the solution
# would not pickle when it is sent to a Dask worker; a basis keeps its own)
_OWN_LOCK = threading.Lock()


def exact_field(sol) -> FastField:
    """The exact panel sum in the fast path's layout (no grids, one cluster holding every
    body panel): one kernel serves both velocity models."""
    labels = np.zeros(sol.mesh.n_panels, dtype=np.int64)
    clusters, e_off, s_off = _cluster_tables(sol, labels)
    wake = _tables(sol, np.arange(sol.panels.n) >= sol.mesh.n_panels)
    return FastField(
        Grids.empty(),
        Grids.empty(),
        0,
        clusters,
        e_off,
        s_off,
        wake,
        np.ascontiguousarray(sol.qinf),
        0.0,
        {"model": "exact"},
    )


def build_fast_field(
    sol,
    plane_x: float | None = None,
    tol: float = 1e-3,
    h_fine: float | None = None,
    h_coarse: float | None = None,
    safety: float = 0.5,
    panels_per_cluster: int = 48,
    near_level: bool = True,
    y_range: tuple[float, float] | None = None,
    theta: float = 6.0,
    release=None,
    release_line: ReleaseLine | None = None,
    release_grids=RELEASE_LEVELS,
) -> FastField:
    """Tabulate the body's perturbation velocity of a solved flow.

    Parameters
    ----------
    sol : FlowSolution
    plane_x : float, optional
        Collection plane; the coarse grid reaches 0.5 chord past it (default: 6.5 mean
        chords behind the trailing edge).
    tol : float
        Error contract, as a fraction of the free-stream speed.
    h_fine, h_coarse : float, optional
        Grid spacings of a wing, m (default 0.05 and 0.25 mean chords; the middle level is
        twice the fine one, the cluster grids use the fine one).
    safety : float
        Cells are flagged where the centre error exceeds ``safety * tol * U``.
    panels_per_cluster : int
        Average cluster size of the cluster tier and of the tree that tabulates the grids
        (for a wing 8 to 63 clusters; <= 0: no cluster tier).  A point next to the wing
        sums every cluster's grid, so fewer, larger clusters fly faster (measured on the
        default mesh: 19 clusters of 48 fly 1.25x faster than 56 of 16).
    near_level : bool
        Add a level of half the fine spacing within 0.15 chord of the wing (where the
        pieces start; the cluster tier's box either way): a little more set-up for shorter
        flights and a closer fast-vs-exact crossing (measurements:
        docs/developer/history.md).
    theta : float
        Tree acceptance: a cluster acts by its multipole expansion at points beyond
        ``theta`` × its radius from its centre (its exact sum nearer).  The error falls
        as about theta^-5: on eight large clusters of a 48 x 6 wing 1.7e-5, 4.5e-5 and
        1.4e-4 U at 6, 5 and 4 radii.  5 radii tabulate the default wing 1.17x faster,
        but the tree's error is smooth and one-signed along a path, where the
        interpolation's oscillates, so it adds up: at 9 degrees the fast-vs-exact
        crossing difference of 200 default pieces went from median 0.055 to 0.117 mm
        (max 0.28 to 4.7 mm).  Hence 6.
    y_range : (float, float), optional
        Span stations (m) the pieces are released from, for a wing.  The grids next to the
        wing then cover only these stations plus a quarter chord (a piece drifts
        millimetres spanwise while it is that close to the wing), and the coarse grid the
        flight domain around them; a point outside every grid takes the exact sum, so the
        contract holds everywhere.  Default: the whole span.
    release : (k, 3) array, optional
        Release points (m) of the pieces.  On a body of several components (an
        aircraft) the grids are planned around the surface they leave and the corridor
        they fly through (:func:`_plan_bodies`; default: every component's centre, that
        is everywhere, slow to set up).  Ignored for a single wing.
    release_line : ReleaseLine, optional
        The leading edge the pieces leave.  Release grids, on lattices that follow it
        (:func:`release_levels`, levels ``release_grids``), then serve the points next to
        it, where no other grid passes the check.
    """
    t0 = time.perf_counter()
    mesh = sol.mesh
    multi = int(mesh.component.max()) > 0
    if not multi:
        release = None  # a single body's plan does not use it
    if multi:
        if release is None:
            lo_c = [
                mesh.centroids[mesh.component == k].mean(axis=0)
                for k in range(int(mesh.component.max()) + 1)
            ]
            release = np.array(lo_c)
        plan = _plan_bodies(sol, plane_x, panels_per_cluster, release)
    else:
        plan = _plan_wing(
            sol, plane_x, h_fine, h_coarse, panels_per_cluster, near_level, y_range, release_line
        )
    plan = dataclasses.replace(plan, release=release_levels(release_line, release_grids))
    limit = safety * tol * sol.flow.speed
    n = sol.panels.n
    nb = mesh.n_panels
    wake = _tables(sol, np.arange(n) >= nb)
    # the grids: for a flow combined from a basis, built once per geometry for its unit
    # free streams and combined with this flow's weights (:func:`_basis_parts`: a new AOA
    # or speed re-tabulates nothing); for a flow without one, tabulated for it alone
    key = (
        plan.info["plane_x"],
        y_range,
        None if release is None else np.asarray(release, dtype=np.float64).tobytes(),
        h_fine,
        h_coarse,
        panels_per_cluster,
        near_level,
        theta,
        release_line,
        release_grids,
        safety * tol,
    )
    basis = _basis_of(sol)
    owner = sol if basis is None else basis
    evaluated0 = _evaluated(owner)
    if basis is not None:
        coef = {k: c for k, c in basis.coefficients(sol.flow).items() if c != 0.0}
        parts = _basis_parts(
            basis, key, coef, lambda ks: _raw(ks, basis, plan, theta, safety * tol)
        )
    else:
        coef = None
        with _OWN_LOCK:
            parts = [(1.0, _raw(["own"], sol, plan, theta, safety * tol)[0])]
    # the whole-body grid, filled where points read it (:class:`_LazyField`)
    grid = parts[0][1].levels.pending_grids()
    wake_values = np.zeros_like(grid.values)
    lazy = _LazyField(
        grid,
        wake_values,
        [(c, r.levels, r.f, r.f_wake) for c, r in parts],
        limit,
        _near_lines(grid, wake),
    )
    release, frames, release_lazy = Grids.empty(), np.zeros((0, 4, 3)), None
    if plan.release:
        # the release grids, filled where points read them as the whole-body grid is
        rl = parts[0][1].release
        release = rl.pending_grids()
        release_lazy = _LazyField(
            release,
            None,
            [(c, r.release, r.f, None) for c, r in parts],
            limit,
            _frame_near_lines(plan.release, wake),
        )
        frames = rl.mats
    t_grid = time.perf_counter() - t0
    info = {
        "grid_s": t_grid,
        # the lattice points this build evaluated (not those earlier plans left in the store)
        "evaluated": _evaluated(owner) - evaluated0,
        "nodes": int(grid.values.shape[0]),
        "h": plan.spacings,
        "release_nodes": int(release.values.shape[0]),
        "basis": coef,
        **plan.info,
    }
    if panels_per_cluster <= 0:
        ex = exact_field(sol)
        info.update(setup_s=time.perf_counter() - t0, clusters=0)
        return FastField(
            grid,
            Grids.empty(),
            0,
            ex.clusters,
            ex.e_off,
            ex.s_off,
            wake,
            np.ascontiguousarray(sol.qinf),
            tol,
            info,
            grid_wake=wake_values,
            release=release,
            frames=frames,
            lazy=lazy,
            release_lazy=release_lazy,
        )
    # cluster tier over the finest box: groups 0 .. own-1 are single clusters, the last
    # one (if any) the rest of the body; each group's share of the budget is equal, since
    # a point in this tier sums every group's part
    ranges = _group_ranges(plan)
    rest, rest_group = None, (-1, 0, 0)
    if ranges[-1][1] - ranges[-1][0] > 1:
        rest = cluster_tree(sol, plan.labels, theta)
        rest_group = (len(ranges) - 1, *ranges[-1])
        tables, c_e_off, c_s_off = rest.tables, rest.e_off, rest.s_off
    else:
        tables, c_e_off, c_s_off = _cluster_tables(sol, plan.labels)
    e_off = np.array([c_e_off[a] for a, _ in ranges] + [c_e_off[-1]], dtype=np.int64)
    s_off = np.array([c_s_off[a] for a, _ in ranges] + [c_s_off[-1]], dtype=np.int64)
    cluster_grids, cerr = _combine([(c, r.cluster_grids, r.cluster_err) for c, r in parts])
    cluster_grids = dataclasses.replace(
        cluster_grids, flags=_flags(cluster_grids, cerr, limit / len(ranges))
    )
    comp = complements(cluster_grids, cerr, limit)
    info.update(
        setup_s=time.perf_counter() - t0,
        cluster_nodes=int(cluster_grids.values.shape[0]),
        clusters=len(ranges),
        tree_clusters=int(plan.labels.max()) + 1,
        theta=theta,
        cluster_flagged_fraction=float(cluster_grids.flags.mean()),
        complement_sets=len(comp.mem_off) - 1,
        complement_exact_groups=comp.exact_groups,
    )
    return FastField(
        grid,
        cluster_grids,
        1,
        tables,
        np.ascontiguousarray(e_off),
        np.ascontiguousarray(s_off),
        wake,
        np.ascontiguousarray(sol.qinf),
        tol,
        info,
        rest,
        rest_group,
        comp,
        wake_values,
        release,
        frames,
        lazy,
        release_lazy=release_lazy,
    )
