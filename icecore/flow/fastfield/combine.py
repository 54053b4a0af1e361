"""The basis combination: unit solutions tabulated together on a plan's grids
(:func:`_raw`), kept on the flow basis (:func:`_basis_parts`) and combined with a flow's
weights (:func:`_combine`); the tier's own points served from its groups' values
(:class:`_TierSums`)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from icecore.flow.fastfield.fill import _LazyFrames, _LazyLevels
from icecore.flow.fastfield.grids import Grids
from icecore.flow.fastfield.plan import _Plan
from icecore.flow.fastfield.store import _lattice, _lattice_points, _NodeStore
from icecore.flow.fastfield.tabulation import _tabulate_lattice
from icecore.flow.fastfield.tree import (
    ClusterTree,
    TierAid,
    _tables,
    cluster_tree,
    tier_aid,
    wake_sums,
)


def _basis_of(sol):
    """The :class:`~icecore.flow.basis.FlowBasis` ``sol`` was combined from, while it is
    alive, or None (a solution solved on its own, or one whose ``core_ratio``, free for the
    strengths but not for tables next to the body, differs from the basis's)."""
    ref = sol.cache.basis
    basis = ref() if ref is not None else None
    if basis is None or basis.flow.core_ratio != sol.flow.core_ratio:
        return None
    return basis


def _evaluated(owner) -> int:
    store = owner.cache.nodes
    return 0 if store is None else store.evaluated


def _group_ranges(plan: _Plan) -> list[tuple[int, int]]:
    """The cluster tier's groups as ranges of tree clusters."""
    n = int(plan.labels.max()) + 1
    ranges = [(c, c + 1) for c in range(plan.own)]
    if plan.own < n:
        ranges.append((plan.own, n))
    return ranges


@dataclass(frozen=True, eq=False)
class _Raw:
    """One solution's grids with their centre errors, before flagging (per unit free
    stream of a basis, combined by :func:`_combine`); its whole-body levels are fields
    ``f`` (body and wake) and ``f_wake`` (wake alone) of ``levels``, its release grids
    (none without a release line) field ``f`` of ``release``, both filled where read."""

    levels: _LazyLevels
    f: int
    f_wake: int
    cluster_grids: Grids
    cluster_err: np.ndarray
    release: _LazyFrames | None


def _basis_parts(basis, key, coef: dict, raw_of) -> list[tuple[float, _Raw]]:
    """[(c_k, raw_k)] whose combination is the grids of a flow of weights ``coef`` on
    ``basis``; ``raw_of(keys)`` tabulates unit solutions (the ones a flow needs the
    first time, together), kept on the basis under ``key``.  Every flow's grids are the same sum in the
    same order whatever was tabulated before, so a footprint does not depend on which
    flows a process met first (bitwise, on any worker)."""
    with basis.cache.lock:
        store = basis.cache.raw.setdefault(key, {})
        # the missing ones together, with the geometry of each exact sum shared
        missing = [k for k in basis.keys if k in coef and k not in store]
        if missing:
            for k, raw in zip(missing, raw_of(missing)):
                store[k] = raw
        return [(c, store[k]) for k, c in coef.items()]


class _TierSums:
    """The whole-body tree sum at the cluster tier's own points, from its groups' values.

    When every group is one cluster of the whole-body tree, the tree's sum at a point is
    its clusters' parts added from zero in their order, and each group's value is its one
    cluster's part: so at a tier node or checked centre the sum of the groups' values
    (added in the same order) is the tree's sum to the bit.  The whole-body levels' points
    on the tier's lattice (every 0.05 m node next to the wing, every 0.1 m node and centre,
    a quarter of the 0.025 m points) are then not summed again.  A point is served only
    where its coordinates equal the tier point's exactly and every group holds it; any
    other takes the tree sum (:meth:`velocity`)."""

    def __init__(self, store: _NodeStore, group_tags: list, h: float, lattice: tuple):
        _, n, self.i0 = lattice
        self.store, self.anchor, self.h = store, store.anchor, float(h)
        self.boxes = [
            (centre, [store.box(tags, h, centre, self.i0, n - int(centre)) for tags in group_tags])
            for centre in (False, True)
        ]
        #: the points served so (not summed)
        self.served = 0

    def velocity(self, p: np.ndarray, tree: ClusterTree, aid: TierAid | None = None) -> np.ndarray:
        """(m, K, 3) m/s: the tree's sum at ``p`` (m, 3), from the tier where it holds it;
        elsewhere with ``aid``'s clean grids in place of near clusters' exact sums."""
        k = len(self.boxes[0][1][0].boxes)
        out = np.empty((len(p), k, 3))
        hit = np.zeros(len(p), dtype=bool)
        for centre, groups in self.boxes:
            off = 0.5 if centre else 0.0
            idx = np.rint((p - self.anchor) / self.h - off).astype(np.int64)
            loc = idx - self.i0
            n = groups[0].boxes[0].n
            on = (
                ~hit
                & np.all(_lattice_points(self.anchor, self.h, idx, centre) == p, axis=1)
                & np.all((loc >= 0) & (loc < n), axis=1)
            )
            pos = np.flatnonzero(on)
            if not len(pos):
                continue
            flat = np.ravel_multi_index(loc[pos].T, tuple(n))
            known = np.all([b.done[flat] for g in groups for b in g.boxes], axis=0)
            pos, flat = pos[known], flat[known]
            total = np.zeros((len(pos), k, 3))
            for g in groups:
                for f, b in enumerate(g.boxes):
                    total[:, f] = total[:, f] + b.values[flat]
            out[pos] = total
            hit[pos] = True
        self.served += int(hit.sum())
        # the store counts every point it is given (:meth:`_Boxes.put`); these were not summed
        self.store.evaluated -= int(hit.sum())
        rest = np.flatnonzero(~hit)
        if len(rest):
            out[rest] = tree.velocity(p[rest], aid=aid)
        return out


def _raw(names: list, owner, plan: _Plan, theta: float, budget: float) -> list[_Raw]:
    """Tabulate solutions on the plan's grids, together: each exact near sum's geometry is
    evaluated once for all of them.  ``owner`` is a :class:`~icecore.flow.basis.FlowBasis`
    (``names`` its unit solutions' keys) or a solution (``names`` = ["own"]); the values
    are kept in its :class:`_NodeStore`, and what an earlier plan on the same lattice
    evaluated is not evaluated again (the caller holds the owner's lock).  The whole-body
    levels hold the body's and the wake's parts together, and the wake's alone (for the
    cells where only the wake's fails, :class:`_LazyField`), filled where points read
    them (:class:`_LazyLevels`); the cluster tier the body's groups, tabulated here."""
    units = getattr(owner, "unit_solutions", None)
    sols = [owner] if units is None else [units[k] for k in names]
    mesh = sols[0].mesh
    if owner.cache.nodes is None:
        owner.cache.nodes = _NodeStore(mesh.vertices.min(axis=0))
    store = owner.cache.nodes
    trees = {}

    def tree_of(labels):
        # structural tables: a field's sum does not depend on the others evaluated with it
        key = labels.tobytes()
        if key not in trees:
            trees[key] = cluster_tree(list(sols), labels, theta, structural=True)
        return trees[key]

    wakes = [_tables(s, np.arange(s.panels.n) >= s.mesh.n_panels) for s in sols]
    whole = plan.labels if plan.tree_labels is None else plan.tree_labels
    anchor = store.anchor
    fine = _lattice(*plan.tier_box, plan.tier_h, anchor)
    ranges = _group_ranges(plan)
    group_tags = [
        [((plan.labels.tobytes(), float(theta)), s, ("group", a, b)) for s in names]
        for a, b in ranges
    ]
    # per group, per solution: (grids, err)
    groups = [
        _tabulate_lattice(
            [fine],
            [plan.tier_h],
            lambda p, a=a, b=b: tree_of(plan.labels).velocity(p, a, b),
            store,
            tags,
        )
        for (a, b), tags in zip(ranges, group_tags)
    ]
    tier, aid, near_tag = None, None, None
    if whole.tobytes() == plan.labels.tobytes() and all(b - a == 1 for a, b in ranges):
        tier = _TierSums(store, group_tags, plan.tier_h, fine)
        # next to the wing a near cluster's part comes from its tier grid where that grid
        # passes the check a flight's point trusts it by: its share of ``budget`` (of a
        # unit stream for a basis: a flow's weights on its k unit streams add up to at
        # most sqrt(k) U)
        keys = getattr(owner, "keys", ("own",))
        limit = budget * sols[0].flow.speed / (len(ranges) * math.sqrt(len(keys)))
        aid = tier_aid([[g[k] for k in range(len(sols))] for g in groups], limit)
        near_tag = ((whole.tobytes(), float(theta)), "tier", limit, *map(tuple, fine[1:]))

    wake_velocity = wake_sums(wakes)

    def body_and_wake(p, aid=None):
        w = wake_velocity(p)
        t = tree_of(whole)
        body = t.velocity(p) if tier is None else tier.velocity(p, t, aid)
        return np.concatenate([body + w, w], axis=1)

    # the tree's clusters (in their order) and its acceptance decide every value; the
    # near level's (in the tier's box) also the tier, whose box follows the release
    # stations, so its values are this plan's own (another station's plan evaluates them
    # again), while the other levels' are shared
    base = (whole.tobytes(), float(theta))
    tags = [(base, s, "body+wake") for s in names] + [(base, s, "wake") for s in names]
    near = [aid is not None and box is plan.tier_box for box in plan.boxes]
    levels = _LazyLevels(
        [_lattice(a, b, hh, anchor) for (a, b), hh in zip(plan.boxes, plan.spacings)],
        plan.spacings,
        [(lambda p: body_and_wake(p, aid)) if n else body_and_wake for n in near],
        store,
        [[(near_tag, *t[1:]) for t in tags] if n else tags for n in near],
    )
    release = None
    if plan.release:
        # next to the leading edge the tree visits nearly every panel exactly; these points
        # are their own (off every lattice), so they are not kept in the store
        release = _LazyFrames(
            plan.release, lambda p: body_and_wake(p, aid)[:, : len(sols)], len(sols)
        )
    out = []
    for k in range(len(sols)):
        cgrids = [g[k] for g in groups]
        node_base = np.cumsum([0] + [g.values.shape[0] for g, _ in cgrids[:-1]])
        cell_base = np.cumsum([0] + [g.flags.shape[0] for g, _ in cgrids[:-1]])

        def cat(name, cgrids=cgrids):
            return np.ascontiguousarray(np.concatenate([getattr(g, name) for g, _ in cgrids]))

        cluster_grids = Grids(
            cat("origin"),
            cat("h"),
            cat("shape"),
            np.ascontiguousarray(
                np.concatenate([g.node_off + b for (g, _), b in zip(cgrids, node_base)])
            ).astype(np.int64),
            np.ascontiguousarray(
                np.concatenate([g.cell_off + b for (g, _), b in zip(cgrids, cell_base)])
            ).astype(np.int64),
            cat("values"),
            cat("flags"),
        )
        out.append(
            _Raw(
                levels,
                k,
                len(sols) + k,
                cluster_grids,
                np.concatenate([e for _, e in cgrids]),
                release,
            )
        )
    return out


def _combine(parts) -> tuple[Grids, np.ndarray]:
    """sum_k c_k grids_k and sum_k c_k err_k of ``parts`` [(c_k, grids_k, err_k)] on the
    same levels: the interpolation and the tree sum are both linear in the strengths, so
    the second is the combination's own centre error, and its flags are the flow's own."""
    c0, g0, e0 = parts[0]
    values = c0 * g0.values
    err = c0 * e0
    for c, g, e in parts[1:]:
        values = values + c * g.values
        err = err + c * e
    return dataclasses.replace(g0, values=np.ascontiguousarray(values)), err
