"""The fast field-velocity path: the body's perturbation velocity tabulated on grids.

Contract: at every point outside the contact margin, ``|V_fast - V_exact| <= tol * U_inf``
(max norm of the components), V_exact being the exact panel sum
(:meth:`FlowSolution.velocity`).

How it is met:

* The velocity is split into the free stream, the body panels' part and the Kutta wake's
  part.  The whole-body grid tabulates the body's and the wake's parts together, and the
  wake's alone beside them.  The wake's trailing lines run downstream through the region
  the pieces cross; a cell whose error fails only by the wake, next to such a line, is
  flagged apart and takes the wake's exact sum in place of its table.  Everywhere else
  off the whole-body grid the wake is summed exactly too.  (Summing it everywhere, as
  before, cost more than the grid lookup itself: the default wing's 19 wake edges.)
* Whole-body tier: three nested uniform grids, a coarse one over the flight domain (shed
  point to past the collection plane), a finer belt around the wing and the finest next to
  it; Catmull-Rom tricubic interpolation (C1, third order) from the finest level holding
  the point.
* Cluster tier, for the cells next to the wing that the whole-body grid cannot serve: the
  panels are split into spatial clusters (k-means on the centroids), each with its own
  fine grid.  A point there takes each cluster's part from that cluster's grid, or its exact
  sum when it is next to that cluster's own panels - so only the few nearby clusters are
  summed exactly.  On several bodies the group holding the rest of the aircraft is, off
  its grid, a tree sum (multipole beyond ``theta`` radii, as the tabulation), not the
  exact sum of every far component.
* Release grids, next to the leading edge the pieces leave (:func:`release_levels`): two
  levels on lattices along the edge, fine across it and coarse along it, holding the body's
  and the wake's parts together.  A point they hold in a clean cell takes their value
  before any other tier; there every other grid's stencil reaches into the wing.
* Every cell of every grid is checked once at its centre against the sum of what it
  tabulates; a cell whose error exceeds ``safety * tol * U`` is flagged, and so are its
  neighbours (the largest errors of a clean cell sit next to a flagged one).  Flagged
  cells and points outside the grids fall through to the next tier, and finally to the
  exact sum.
* The grid values are tree sums: a cluster acts by its multipole expansion (to
  quadrupole order) beyond ``theta`` = 6 of its radii, by its exact sum nearer, evaluated
  for 32 points at a time in vectorised loops
  (:func:`~icecore.flow.kernels.tabulate.tree_field_velocity`: about 2.5x the
  point-by-point sum next to the wing, equal to it to rounding); measured
  error at most 3.8e-6 U on the default wing's tabulated nodes, 1.7e-5 U with eight large
  clusters on a 48 x 6 wing (``tests/unit/test_cluster_tree.py``).  With ``y_range`` the
  grids next to the wing cover only the release stations and the part of the wing there
  (a swept wing's other stations lie up- or downstream), with ``release_line`` no level
  reaches far upstream of the release points; points outside take a coarser level, another
  tier or the exact sum.
* Every level's nodes lie on a lattice anchored at the body's bounding-box corner, and the
  values are kept per lattice point (:class:`_NodeStore`, on the flow basis): tables for
  another release station evaluate only the points the earlier ones lack, and equal a
  fresh build's to the last bit.
* The whole-body levels are tabulated where points read them (:class:`_LazyLevels`,
  :class:`_LazyField`): a cell starts
  :data:`~icecore.flow.kernels.tables.PENDING`; a flight's piece that reads one stops
  at the step it was in, the blocks of 4 x 4 x 4 cells the stopped pieces asked for are
  filled together (their stencils' nodes, their own and their neighbours' centre checks,
  then their flags), and the pieces fly on from that step
  (:func:`icecore.particle.trajectory._run`); :meth:`FastField.velocity` fills the
  cells its points read first.  A value does not depend on when or with which others it
  was evaluated, so the tables read, and every footprint, equal those of the whole
  tables to the last bit on any number of threads or workers
  (:meth:`FastField.complete` fills them all).  The pieces of a default study read about
  a fifth of the cells; a new flow on the same geometry starts with every cell an
  earlier flow asked for.  Where a whole-body point lies on the cluster tier's lattice
  and every group is one cluster (a wing), its value is the sum of the groups' values,
  the tree's own sum to the bit (:class:`_TierSums`): a tenth of the first flight's
  tree sums, all of them next to the wing.  The near level's other points and the
  release grids' take a near cluster's part from the tier's grid of it where that grid
  passes its check at its share of the budget (:class:`TierAid`), its exact sum
  elsewhere: their tree sums cost about half.  The tier's box follows the release
  stations, so the near level's values are each plan's own; the other levels' are shared.

Built once per flow solution and plane position and cached on the solution
(:meth:`FlowSolution.fast_field`), so it is invalidated with it.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.cluster.vq

from icecore.flow.field import FieldTables
from icecore.flow.kernels.tables import (
    PENDING,
    WAKE_EXACT,
    fast_field_tiers,
    fast_field_velocity,
    pending_cells,
)
from icecore.flow.kernels.tabulate import (
    cell_centre_values,
    grid_cell_values,
    mark_stencils,
    tree_field_velocity,
)
from icecore.geometry.mesh import panel_geometry

__all__ = ["FastField", "build_fast_field", "exact_field"]

# guards the node stores of solutions tabulated on their own (a lock kept on the solution
# would not pickle when it is sent to a Dask worker; a basis keeps its own)
_OWN_LOCK = threading.Lock()


@dataclass(frozen=True, eq=False)
class Grids:
    """Nested uniform grid levels (see :func:`icecore.flow.kernels.tables.grid_lookup`)."""

    origin: np.ndarray
    h: np.ndarray
    shape: np.ndarray
    node_off: np.ndarray
    cell_off: np.ndarray
    values: np.ndarray
    flags: np.ndarray

    def args(self) -> tuple:
        return (
            self.origin,
            self.h,
            self.shape,
            self.node_off,
            self.cell_off,
            self.values,
            self.flags,
        )

    @classmethod
    def empty(cls) -> Grids:
        return cls(
            np.zeros((0, 3)),
            np.zeros(0),
            np.zeros((0, 3), dtype=np.int64),
            np.zeros(0, dtype=np.int64),
            np.zeros(0, dtype=np.int64),
            np.zeros((0, 3)),
            np.zeros(0, dtype=np.uint8),
        )

    @property
    def nbytes(self) -> int:
        return int(self.values.nbytes + self.flags.nbytes)


@dataclass(frozen=True, eq=False)
class FastField:
    """Everything :func:`icecore.flow.kernels.tables.fast_point_velocity` needs.

    Attributes
    ----------
    grid : Grids
        Whole-body tier.
    cluster_grids : Grids
        Cluster tier: ``cluster_levels`` consecutive levels per cluster.
    cluster_levels : int
    clusters : FieldTables
        The clusters' exact tables on shared vertices, cluster c owning edges
        ``e_off[c]:e_off[c+1]`` and source panels ``s_off[c]:s_off[c+1]``.
    e_off, s_off : (C + 1,) int64
    v_list, v_off : int64
        Derived: the vertices cluster c's edges and source panels use,
        ``v_list[v_off[c]:v_off[c+1]]`` (an exact cluster sum needs only their offsets).
    wake : FieldTables
        The Kutta wake, summed exactly where the whole-body grid does not hold it.
    comp : Complements, optional
        The cluster tier's complement tables (:func:`complements`).
    rest : ClusterTree, optional
        On several bodies, the tree of the cluster tier's last group (the body beyond the
        shed surface's own clusters): where its grid does not serve, that group is a tree
        sum (multipole beyond ``theta`` radii, 4e-6 U), not an exact sum of the whole
        aircraft.  Its tables are ``clusters``; ``rest_group`` is (group, c0, c1), its
        tree clusters c0 .. c1-1 (-1, 0, 0 without one).
    qinf : (3,) float64
    tol : float
        The contract, in units of the free-stream speed (0 for the exact field).
    info : dict
        Set-up time, grid sizes, flagged fractions, and ``evaluated``: the lattice points
        this build evaluated (those an earlier plan on the geometry left in the store are
        not evaluated again, :class:`_NodeStore`).
    grid_wake : (nodes, 3) float64, optional
        The wake's part alone at the whole-body grid's nodes (``grid.values`` holds the
        body's and the wake's together): a cell flagged
        :data:`~icecore.flow.kernels.tables.WAKE_EXACT` subtracts it and sums the wake.
    release : Grids, optional
        The release grids next to the leading edge the pieces leave, the body's and the
        wake's parts together, in their lattices' index coordinates; ``frames`` (L, 4, 3)
        maps a point there (:func:`~icecore.flow.kernels.tables.frame_lookup`).
    mach : (0,) or (7,) float64
        The compressibility map (:func:`icecore.flow.compressibility.field_map`): empty in
        incompressible flow; else the tables hold the equivalent incompressible flow about
        the stretched body and the kernel maps points and velocities
        (:func:`~icecore.flow.kernels.tables.fast_point_velocity`).
    """

    grid: Grids
    cluster_grids: Grids
    cluster_levels: int
    clusters: FieldTables
    e_off: np.ndarray
    s_off: np.ndarray
    wake: FieldTables
    qinf: np.ndarray
    tol: float
    info: dict = field(default_factory=dict)
    rest: ClusterTree | None = None
    rest_group: tuple[int, int, int] = (-1, 0, 0)
    comp: Complements | None = None
    grid_wake: np.ndarray | None = None
    release: Grids | None = None
    frames: np.ndarray | None = None
    lazy: _LazyField | None = field(default=None, repr=False)
    mach: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    v_list: np.ndarray = field(init=False, repr=False)
    v_off: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        v_list, v_off = group_vertices(self.clusters, self.e_off, self.s_off)
        object.__setattr__(self, "v_list", v_list)
        object.__setattr__(self, "v_off", v_off)

    def flat_args(self) -> tuple:
        """The kernels' field tuple (63 arrays; the layout is in
        :func:`icecore.flow.kernels.tables.fast_point_velocity`)."""
        c = self.clusters
        return (
            *self.grid.args(),
            *self.cluster_grids.args(),
            np.array([self.cluster_levels], dtype=np.int64),
            c.verts,
            c.vcore2,
            c.edges,
            c.elen,
            c.ecore2,
            c.gamma,
            c.esrc,
            c.squads,
            c.ssrc,
            self.e_off,
            self.s_off,
            *self.wake.args(),
            self.qinf,
            self.v_list,
            self.v_off,
            *tree_args(self.rest, self.rest_group),
            *(self.comp or Complements.empty()).args(),
            np.zeros((0, 3)) if self.grid_wake is None else self.grid_wake,
            np.zeros((0, 4, 3)) if self.frames is None else self.frames,
            *(self.release or Grids.empty()).args()[2:],
            self.mach,
        )

    def coverage(self) -> list[dict]:
        """Per whole-body level: the fraction of its readable cells (those with a whole
        stencil) tabulated so far, and of those the fractions flagged 1 (the near tiers)
        and :data:`~icecore.flow.kernels.tables.WAKE_EXACT`."""
        g = self.grid
        out = []
        for lev in range(len(g.h)):
            n = g.shape[lev] - 1
            start = g.cell_off[lev]
            f = g.flags[start : start + int(np.prod(n))].reshape(tuple(n))[1:-1, 1:-1, 1:-1]
            filled = f[f != PENDING]
            m = max(filled.size, 1)
            out.append(
                {
                    "h": float(g.h[lev]),
                    "filled": float(filled.size / max(f.size, 1)),
                    "flagged": float(np.sum(filled == 1) / m),
                    "wake_exact": float(np.sum(filled == WAKE_EXACT) / m),
                }
            )
        return out

    @property
    def fill_stats(self) -> dict:
        """What filling the whole-body levels has cost so far: the fills (each the blocks
        one round of stopped pieces asked for), their time (s) and the points evaluated
        (this build's included)."""
        lazy = self.lazy
        return {
            "fills": lazy.fills if lazy else 0,
            "fill_s": lazy.fill_s if lazy else 0.0,
            "evaluated": self.evaluated,
        }

    @property
    def evaluated(self) -> int:
        """The lattice points this field's build and its fills so far evaluated (those an
        earlier plan on the geometry left in the store are not evaluated again)."""
        return int(self.info.get("evaluated", 0)) + (self.lazy.evaluated if self.lazy else 0)

    def fill(self, cells) -> None:
        """Tabulate the whole-body cells ``cells`` (global indices, the ones a flight's
        pieces asked for) and the blocks around them; a no-op for tables without
        pending cells."""
        if self.lazy is not None:
            self.lazy.fill(np.asarray(cells, dtype=np.int64))

    def complete(self) -> FastField:
        """Tabulate every whole-body cell (the whole table, as a dense build would);
        returns self."""
        if self.lazy is not None:
            self.lazy.complete()
        return self

    def _filled_for(self, pts: np.ndarray) -> tuple:
        args = self.flat_args()
        if self.lazy is not None:
            asked = pending_cells(pts, args)
            if np.any(asked >= 0):
                self.lazy.fill(asked[asked >= 0])
        return args

    def velocity(self, points) -> np.ndarray:
        """Total velocity (m/s) at ``points`` (n, 3) m (the cells they read are
        tabulated first)."""
        pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))
        return fast_field_velocity(pts, self._filled_for(pts))

    def tiers(self, points) -> dict:
        """How the velocity at ``points`` (n, 3) m is served: the fractions whose body part
        is taken from the whole-body grid, from the cluster tier's grids alone and by at
        least one exact cluster sum, the mean number of panel edges summed exactly per
        point (the cost of the exact sums; a grid lookup reads 64 nodes), and the
        fraction whose wake is summed exactly."""
        pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))
        t = fast_field_tiers(pts, self._filled_for(pts))
        n = max(len(pts), 1)
        return {
            "release": float(np.sum(t[:, 0] == 3) / n),
            "grid": float(np.sum(t[:, 0] == 0) / n),
            "cluster_grids": float(np.sum(t[:, 0] == 1) / n),
            "exact": float(np.sum(t[:, 0] == 2) / n),
            "exact_edges_per_point": float(t[:, 1].sum() / n),
            "wake_exact": float(np.sum(t[:, 2]) / n),
        }

    @property
    def nbytes(self) -> int:
        return (
            self.grid.nbytes
            + self.cluster_grids.nbytes
            + (self.comp.nbytes if self.comp else 0)
            + (self.grid_wake.nbytes if self.grid_wake is not None else 0)
            + (self.release.nbytes if self.release is not None else 0)
            + (self.lazy.nbytes if self.lazy is not None else 0)
        )


def tree_args(tree: ClusterTree | None, group=(-1, 0, 0)) -> tuple:
    """The field tuple's tree part (arrays 39-50, see
    :func:`icecore.flow.kernels.tables.fast_point_velocity`): a one-set :class:`ClusterTree`
    and the group it sums, or empty arrays."""
    g = np.array(group, dtype=np.int64)
    if tree is None:
        z = np.zeros
        i0 = np.zeros(1, dtype=np.int64)
        return (g, i0, i0, z(0, np.int64), i0, z((0, 3)), z(0), z((0, 1, 10)),
                z(1), z((0, 1)), z((0, 1, 3)), z((0, 1, 3)))  # fmt: skip
    return (
        g,
        tree.e_off,
        tree.s_off,
        tree.v_list,
        tree.v_off,
        tree.centres,
        tree.radius2,
        tree.coef,
        np.array([tree.theta**2]),
        tree.gamma,
        tree.esrc,
        tree.ssrc,
    )


def group_vertices(tables: FieldTables, e_off, s_off) -> tuple[np.ndarray, np.ndarray]:
    """The vertices each group of ``tables`` uses (its edges ``e_off[c]:e_off[c+1]`` and
    source panels ``s_off[c]:s_off[c+1]``): ``v_list[v_off[c]:v_off[c+1]]``, sorted."""
    used = [
        np.unique(
            np.concatenate(
                [
                    tables.edges[e_off[c] : e_off[c + 1]].ravel(),
                    tables.squads[s_off[c] : s_off[c + 1]].ravel(),
                ]
            )
        )
        for c in range(len(e_off) - 1)
    ]
    v_off = np.cumsum([0] + [len(u) for u in used]).astype(np.int64)
    v_list = np.concatenate(used) if used else np.zeros(0)
    return np.ascontiguousarray(v_list, dtype=np.int64), v_off


def _tables(sol, include, compact=True, structural=False) -> FieldTables:
    sigma, mu = sol.strengths
    return sol.field_topology().tables(
        sigma, mu, np.zeros(3), include=include, compact=compact, structural=structural
    )


def _cluster_tables(
    sol, labels: np.ndarray, structural: bool = False
) -> tuple[FieldTables, np.ndarray, np.ndarray]:
    """Per-cluster exact tables, concatenated on the shared vertex set, with the offsets of
    each cluster's edges and source panels (``structural``: see
    :meth:`~icecore.flow.field.FieldTopology.tables`)."""
    nb = sol.mesh.n_panels
    n = sol.panels.n
    parts = []
    for c in range(labels.max() + 1):
        inc = np.zeros(n, dtype=bool)
        inc[:nb] = labels == c
        parts.append(_tables(sol, inc, compact=False, structural=structural))
    cat = lambda name: np.ascontiguousarray(np.concatenate([getattr(t, name) for t in parts]))  # noqa: E731
    e_off = np.cumsum([0] + [len(t.edges) for t in parts]).astype(np.int64)
    s_off = np.cumsum([0] + [len(t.squads) for t in parts]).astype(np.int64)
    first = parts[0]
    combined = FieldTables(
        first.verts,
        first.vcore2,
        cat("edges"),
        cat("elen"),
        cat("ecore2"),
        cat("gamma"),
        cat("esrc"),
        cat("squads"),
        cat("ssrc"),
        first.qinf,
    )
    return combined, e_off, s_off


@dataclass(frozen=True, eq=False)
class ClusterTree:
    """The clusters' exact tables plus, per cluster, its vertices, centre, radius and
    multipole coefficients (:func:`icecore.flow.kernels.tabulate.tree_field_velocity`), for
    K strength sets on the same panels: ``gamma`` (E, K), ``esrc`` (E, K, 3), ``ssrc``
    (S, K, 3), ``coef`` (C, K, 10) (``tables`` holds the geometry)."""

    tables: FieldTables
    e_off: np.ndarray
    s_off: np.ndarray
    v_list: np.ndarray
    v_off: np.ndarray
    centres: np.ndarray
    radius2: np.ndarray
    coef: np.ndarray
    theta: float
    gamma: np.ndarray
    esrc: np.ndarray
    ssrc: np.ndarray

    @property
    def n(self) -> int:
        return len(self.e_off) - 1

    def args(self) -> tuple:
        """The tables as :func:`~icecore.flow.kernels.tabulate.tree_field_velocity` takes them."""
        t = self.tables
        return (
            t.verts,
            t.vcore2,
            t.edges,
            t.elen,
            t.ecore2,
            self.gamma,
            self.esrc,
            t.squads,
            self.ssrc,
            self.e_off,
            self.s_off,
            self.v_list,
            self.v_off,
            self.centres,
            self.radius2,
            self.coef,
        )

    def velocity(
        self,
        points: np.ndarray,
        c0: int = 0,
        c1: int | None = None,
        aid: TierAid | None = None,
    ) -> np.ndarray:
        """Perturbation velocity (M, K, 3) m/s of clusters c0 .. c1-1 at ``points`` (M, 3)
        m, for each of the K strength sets; near clusters from the tier ``aid`` where it
        is clean (default: none, every near cluster's exact sum)."""
        aid = aid or TierAid.none(self.gamma.shape[1])
        return tree_field_velocity(
            np.ascontiguousarray(points, dtype=np.float64),
            self.args(),
            self.theta**2,
            int(c0),
            int(self.n if c1 is None else c1),
            aid.args(),
        )


@dataclass(frozen=True, eq=False)
class TierAid:
    """The cluster tier's grids of single tree clusters, where a tree sum takes a near
    cluster's part from them (:func:`~icecore.flow.kernels.tabulate._lane_sums`):
    one lattice level (``origin`` (1, 3), ``h`` (1,), ``shape`` (1, 3)), strength set k of
    cluster c at rows ``(c K + k) n`` of ``values`` (n nodes a grid), ``clean`` (C, K,
    cells) where that grid passes its own check (:func:`tier_aid`)."""

    origin: np.ndarray
    h: np.ndarray
    shape: np.ndarray
    values: np.ndarray
    clean: np.ndarray

    @classmethod
    def none(cls, k: int) -> TierAid:
        """No tier: every near cluster takes its exact sum."""
        return cls(
            np.zeros((0, 3)),
            np.zeros(0),
            np.zeros((0, 3), dtype=np.int64),
            np.zeros((0, 3)),
            np.zeros((0, k, 0), dtype=np.uint8),
        )

    def args(self) -> tuple:
        return (self.origin, self.h, self.shape, self.values, self.clean)


def tier_aid(groups: list, limit: float) -> TierAid:
    """The tier's grids ``groups`` (per cluster, per strength set: (grids, centre errors)
    of one level, :func:`_tabulate_lattice`) as a :class:`TierAid`, clean where a set's
    centre error is within ``limit`` (m/s) in the cell and its neighbours
    (:func:`_flags`, each set on its own)."""
    g0 = groups[0][0][0]
    values = [g.values for per in groups for g, _ in per]
    clean = [[1 - _flags(g, err, limit) for g, err in per] for per in groups]
    return TierAid(
        np.ascontiguousarray(g0.origin[:1]),
        np.ascontiguousarray(g0.h[:1]),
        np.ascontiguousarray(g0.shape[:1]),
        np.ascontiguousarray(np.concatenate(values)),
        np.ascontiguousarray(np.array(clean, dtype=np.uint8)),
    )


def multipole_coefficients(
    corners: np.ndarray, sigma: np.ndarray, mu: np.ndarray, centre: np.ndarray
) -> np.ndarray:
    """(10,) expansion of constant source (``sigma``) and doublet (``mu``) quads (N, 4, 3)
    about ``centre``, as :func:`icecore.flow.kernels.tree.cluster_multipole_velocity` takes it.

    Each quad is the two triangles (c0, c1, c2), (c0, c2, c3) the kernels use.  Sources give
    the monopole q = sum sigma A, the dipole sum sigma int s dS and the second moment
    Q = sum sigma int s s^T dS (s = Q - centre); doublets the dipole m = sum mu A n and
    M = sum mu A n (g - centre)^T.  Then d = p + m and T = Q / 2 + sym(M)."""
    q = 0.0
    d = np.zeros(3)
    T = np.zeros((3, 3))
    for tri in ((0, 1, 2), (0, 2, 3)):
        w = corners[:, tri, :] - centre  # (N, 3 vertices, 3)
        av = 0.5 * np.cross(w[:, 1] - w[:, 0], w[:, 2] - w[:, 0])
        area = np.linalg.norm(av, axis=1)
        g = w.mean(axis=1)
        q += float(np.sum(sigma * area))
        d += (sigma * area) @ g + mu @ av
        ssum = w.sum(axis=1)
        second = (area / 12.0)[:, None, None] * (
            np.einsum("nki,nkj->nij", w, w) + ssum[:, :, None] * ssum[:, None, :]
        )
        T += 0.5 * np.einsum("n,nij->ij", sigma, second)
        M = np.einsum("n,ni,nj->ij", mu, av, g)
        T += 0.5 * (M + M.T)
    return np.array([q, *d, T[0, 0], T[1, 1], T[2, 2], T[0, 1], T[0, 2], T[1, 2]])


def cluster_tree(
    sols, labels: np.ndarray, theta: float = 6.0, structural: bool | None = None
) -> ClusterTree:
    """The body panels of a solution (or of several on one mesh, ``sols`` a list: their
    sums are evaluated together) grouped by ``labels`` (N_body,) for tree sums; a
    cluster acts by its expansion beyond ``theta`` × its radius.  ``structural`` (default:
    for several solutions) keeps every edge whatever its strength
    (:meth:`~icecore.flow.field.FieldTopology.tables`), and every source panel some
    solution's strength reaches: each solution's sum is then the same to the last bit
    whichever others are evaluated with it."""
    sols = list(sols) if isinstance(sols, (list, tuple)) else [sols]
    if structural is None:
        structural = len(sols) > 1
    per = [_cluster_tables(s, labels, structural=structural) for s in sols]
    tables, e_off, s_off = per[0]
    ssrc = np.stack([t.ssrc for t, _, _ in per], axis=1)
    # a source panel no set's strength reaches (the tip caps' of the x and z unit streams,
    # a quarter of the default wing's) adds zeros: dropped, every set's sum keeps its bits
    live = np.any(ssrc != 0.0, axis=(1, 2))
    if not live.all():
        tables = dataclasses.replace(tables, squads=tables.squads[live], ssrc=tables.ssrc[live])
        ssrc = ssrc[live]
        kept = [int(live[a:b].sum()) for a, b in zip(s_off[:-1], s_off[1:])]
        s_off = np.cumsum([0] + kept).astype(np.int64)
    sol = sols[0]
    nb = sol.mesh.n_panels
    corners = sol.mesh.corners
    strengths = [s.strengths for s in sols]
    v_list, v_off = group_vertices(tables, e_off, s_off)
    centres, radius2, coef = [], [], []
    for c in range(len(e_off) - 1):
        sel = np.flatnonzero(labels == c)
        area = panel_geometry(corners[sel])[2]
        centre = (area @ corners[sel].mean(axis=1)) / max(area.sum(), 1e-300)
        centres.append(centre)
        radius2.append(float(np.max(np.sum((corners[sel].reshape(-1, 3) - centre) ** 2, axis=1))))
        coef.append(
            [
                multipole_coefficients(corners[sel], sigma[:nb][sel], mu[:nb][sel], centre)
                for sigma, mu in strengths
            ]
        )

    def stack(name):
        return np.ascontiguousarray(np.stack([getattr(t, name) for t, _, _ in per], axis=1))

    return ClusterTree(
        tables,
        e_off,
        s_off,
        v_list,
        v_off,
        np.ascontiguousarray(centres),
        np.array(radius2),
        np.ascontiguousarray(coef),
        float(theta),
        stack("gamma"),
        stack("esrc"),
        np.ascontiguousarray(ssrc),
    )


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


@dataclass(frozen=True)
class ReleaseLine:
    """Where the pieces leave a lifting surface's leading edge: the release points (m),
    the edge's direction there and the local chord (m), as tuples of floats (hashable by
    value: a flow caches its fast field under it).  Build with :meth:`of`."""

    points: tuple
    axis: tuple
    chord: float

    @classmethod
    def of(cls, points, axis, chord: float) -> ReleaseLine:
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return cls(
            tuple(tuple(float(v) for v in p) for p in pts),
            tuple(float(v) for v in np.asarray(axis, dtype=np.float64).reshape(3)),
            float(chord),
        )


#: The release grids (:func:`release_levels`), finest first: the spacing along the stream,
#: along the edge and across it, and how far the box reaches beyond the release points
#: along the same three axes (lower, upper), all in chords.  Measured on the Table 3.2
#: wing (NACA 0012, 1 cm ahead of the leading edge), the exact sum at the stencils: a
#: spacing of 0.002 chord passes the check at 88 % of the points the exact sum served in
#: the first 20 steps, 0.003 at 27 %, 0.0015 at 86 %; along the edge the error is the same
#: for 0.002 and 0.1 chord.  The coarse box holds the first 20 steps of 200 pieces at -5,
#: 0, 5 and 13 degrees.  Set-up and 500 pieces' flight (probe 0.26-0.28, same runs): no
#: release grids, 1.8-2.2 s a flight; a fine box of 0.08 x 0.12 chord at 0.1 along the
#: edge with a coarse level of 0.006 chord, 9.7 s set-up and 1.03-1.20 s; the coarse level
#: at 0.015, 6.2 s and 1.06-1.18 s, and with 0.15 along the fine box's edge, 4.6 s and
#: 1.15-1.18 s; the fine box cut to 0.05 x 0.08 chord, 3.7 s and 1.17-1.28 s.  These are
#: the last two together: 2.9 s and 1.04-1.24 s (none: 1.59-1.96 s, the same run).
RELEASE_LEVELS = (
    ((0.002, 0.15, 0.002), (-0.02, -0.15, -0.04), (0.03, 0.15, 0.04)),
    ((0.015, 0.15, 0.015), (-0.06, -0.3, -0.14), (0.25, 0.3, 0.14)),
)


def release_levels(line: ReleaseLine | None, levels=RELEASE_LEVELS) -> list:
    """The release grids' levels about ``line``: [(o (3,), b (3, 3), n (3,))], node
    (i, j, k) at ``o + b @ (i, j, k)``.  The lattice's axes are the stream (x), the edge
    and their normal, so the coarse spacing along the edge follows a swept one; none for
    an edge within 25 degrees of the stream (no leading edge to follow)."""
    if line is None:
        return []
    a = np.asarray(line.axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    x = np.array([1.0, 0.0, 0.0])
    if abs(a[0]) > math.cos(math.radians(25.0)):
        return []
    n3 = np.cross(x, a)
    axes = np.column_stack([x, a, n3 / np.linalg.norm(n3)])
    pts = np.asarray(line.points, dtype=np.float64).reshape(-1, 3)
    p0 = pts[0]
    c = np.linalg.solve(axes, (pts - p0).T).T
    out = []
    for h, lo, hi in levels:
        h = np.asarray(h, dtype=np.float64) * line.chord
        i0 = np.floor((c.min(axis=0) + np.asarray(lo) * line.chord) / h).astype(np.int64) - 1
        i1 = np.ceil((c.max(axis=0) + np.asarray(hi) * line.chord) / h).astype(np.int64) + 1
        b = axes * h
        out.append((p0 + b @ i0, b, i1 - i0 + 1))
    return out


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


def _tabulate(
    origin, h, shape, values_at, k: int, nested: bool = True
) -> list[tuple[Grids, np.ndarray]]:
    """Tabulate k fields on the levels of ``origin`` (L, 3), ``h`` (L,), ``shape`` (L, 3)
    (node (i, j, k) of level l at ``origin[l] + h[l] (i, j, k)``), through ``values_at(l,
    centre, idx)``: the k fields' (M, 3) values at level l's nodes ``idx`` (M, 3), or at
    the centres of the cells they start (``centre``).  Per field, the grids (flags unset)
    and, per cell, the interpolation's error at its centre ((cells, 3), m/s, signed:
    linear in the strengths like the values; 0 where a cell is not checked).  ``nested``:
    a cell wholly inside a finer level's served region is not checked (it is never read);
    levels that fall through to the next one where flagged check every cell."""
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
        todo_lev = _needs_check(origin, h, shape, lev) if nested else np.ones(ncell, dtype=np.uint8)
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


def _tabulate_frames(frames: list, evaluate, k: int):
    """:func:`_tabulate` on sheared lattices (:func:`release_levels`): the grids in index
    coordinates (origin 0, spacing 1), where the interpolation is the same, and the
    frames (L, 4, 3) that map a point to them (:func:`~icecore.flow.kernels.tables.frame_lookup`)."""
    shape = np.array([n for _, _, n in frames], dtype=np.int64)

    def values_at(lev, centre, idx):
        o, b, _ = frames[lev]
        got = evaluate(np.ascontiguousarray(o + (idx + (0.5 if centre else 0.0)) @ b.T))
        return [got[:, f] for f in range(k)]

    zeros = np.zeros((len(frames), 3))
    tabulated = _tabulate(zeros, np.ones(len(frames)), shape, values_at, k, nested=False)
    mats = np.array([np.vstack([o, np.linalg.inv(b)]) for o, b, _ in frames]).reshape(-1, 4, 3)
    return tabulated, np.ascontiguousarray(mats)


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


#: Cells filled together along each axis when a point asks for one (a block of BLOCK^3):
#: a piece reads its neighbours next, and one pass over many cells costs less than many
#: over few.
BLOCK = 4
_BLOCK_CELLS = np.stack(np.meshgrid(*[np.arange(BLOCK)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)


def _unique_in(idx: np.ndarray, n: int) -> np.ndarray:
    """``np.unique(idx)`` for indices in 0 .. n-1, by a mask: no sort of the many repeats
    a set of stencils or blocks holds."""
    mask = np.zeros(n, dtype=bool)
    mask[idx] = True
    return np.flatnonzero(mask)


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

    def __init__(self, levels, hs, evaluate, store: _NodeStore, tags: list):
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
        todo = [_needs_check(self.origin, self.h, self.shape, lv) for lv in range(len(self.h))]
        #: the cells :func:`_tabulate` checks (the others' error is 0)
        self.checked = self.full & np.concatenate(todo).astype(bool)
        self.check_done = ~self.checked
        #: the cells some flow's pieces have asked for (with their blocks): a new flow on
        #: these levels fills them at once, where the pieces of the last one went
        self.asked = np.zeros(n_cells, dtype=bool)
        self.lock = threading.Lock()

    def ensure(self, cells: np.ndarray) -> None:
        """Centre errors of ``cells`` (global indices) and their stencils' node values."""
        with self.lock:
            cells = _unique_in(cells[~self.check_done[cells]], len(self.check_done))
            for lv, pos, ijk in _cells_of(self.shape, self.cell_off, cells):
                nodes = _stencil_nodes(self.shape, self.node_off, lv, ijk)
                new = nodes[~self.node_done[nodes]]
                if len(new):
                    box = self.store.box(
                        self.tags[lv], self.h[lv], False, self.i0[lv], self.shape[lv]
                    )
                    local = new - self.node_off[lv]
                    box.fill(local, self.evaluate[lv])
                    for mine, theirs in zip(self.values, box.values):
                        mine[new] = theirs[local]
                    self.node_done[new] = True
                loc = cells[pos] - self.cell_off[lv]
                cbox = self.store.box(
                    self.tags[lv], self.h[lv], True, self.i0[lv], self.shape[lv] - 1
                )
                cbox.fill(loc, self.evaluate[lv])
                ijk = np.ascontiguousarray(ijk)
                for f, v in enumerate(self.values):
                    interp = cell_centre_values(
                        self.origin, self.h, self.shape, self.node_off, v, lv, ijk
                    )
                    self.err[f][cells[pos]] = interp - cbox.values[f][loc]
            self.check_done[cells] = True


class _LazyField:
    """One flow's whole-body grid (``grid``, with the wake's part alone at its nodes,
    ``wake``), filled where points read it from the lazy levels of its parts ``[(c,
    levels, f, f_wake)]``: the flow is sum_k c_k (field f of levels_k), as
    :func:`_combine` sums whole tables.  A filled cell's flag is 0 where the sum's centre
    error passes (:func:`_flags`: the cell's and its six neighbours' errors within
    ``limit`` m/s) away from the wake's lines (``near_wake``, :func:`_near_lines`),
    :data:`~icecore.flow.kernels.tables.WAKE_EXACT` where it does not but the body's
    alone does (the wake is then summed exactly), 1 where both fail; one not filled yet
    is :data:`~icecore.flow.kernels.tables.PENDING`."""

    def __init__(self, grid: Grids, wake: np.ndarray, parts: list, limit: float, near_wake):
        self.grid, self.wake, self.parts = grid, wake, parts
        self.limit, self.near_wake = float(limit), near_wake
        lazy = parts[0][1]
        self.checked = lazy.checked
        n_cells = len(grid.flags)
        self.err = np.zeros((n_cells, 3))
        self.wake_err = np.zeros((n_cells, 3))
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
                    n0 = lazy.store.evaluated
                    lazy.ensure(checks)
                    self.evaluated += lazy.store.evaluated - n0
                    lazy.asked[block] = True
            new = checks[~self.check_done[checks]]
            self.err[new] = self._combined("err", new, False)
            self.wake_err[new] = self._combined("err", new, True)
            self.check_done[new] = True
            # the nodes the block's read cells interpolate from
            read = block[self.checked[block]]
            for lv, _, ijk in _cells_of(g.shape, g.cell_off, read):
                nodes = _stencil_nodes(g.shape, g.node_off, lv, ijk)
                nodes = nodes[~self.node_done[nodes]]
                g.values[nodes] = self._combined("values", nodes, False)
                self.wake[nodes] = self._combined("values", nodes, True)
                self.node_done[nodes] = True
            # flags as in a whole table: bad in the cell or a neighbour, by the sum's
            # error, or by the body's alone (the wake then summed exactly)
            bad_total = np.zeros(len(flags), dtype=bool)
            bad_body = np.zeros(len(flags), dtype=bool)
            bad_total[near] = np.abs(self.err[near]).max(axis=1) > self.limit
            bad_body[near] = np.abs(self.err[near] - self.wake_err[near]).max(axis=1) > self.limit
            total = np.zeros(len(block), dtype=bool)
            body = np.zeros(len(block), dtype=bool)
            for lv, pos, ijk in _cells_of(g.shape, g.cell_off, block):
                for idx in [block[pos]] + _neighbours(g.shape, g.cell_off, lv, ijk):
                    total[pos] |= bad_total[idx]
                    body[pos] |= bad_body[idx]
            out = np.where(~total & ~self.near_wake[block], 0, np.where(~body, WAKE_EXACT, 1))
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


@dataclass(frozen=True, eq=False)
class _Plan:
    """Where the grids go and how the panels are grouped (:func:`build_fast_field`).

    ``boxes``/``spacings``: the whole-body levels, finest first.  ``labels`` (N_body,):
    the tree's panel clusters, ordered so that each of the first ``own`` clusters is its
    own cluster-tier group and the rest form one more group (none when ``own`` equals the
    cluster count).  ``tier_box``/``tier_h``: the cluster tier's grid.  ``tree_labels``:
    the same clusters in an order that does not depend on where the pieces start, for the
    whole-body levels' tree sums (their values are then shared by every plan on the
    geometry, :class:`_NodeStore`; default ``labels``).  ``release``: the release grids'
    levels (:func:`release_levels`), none without a release line."""

    boxes: list
    spacings: list
    labels: np.ndarray
    own: int
    tier_box: tuple
    tier_h: float
    info: dict
    tree_labels: np.ndarray | None = None
    release: list = dataclasses.field(default_factory=list)


def _kmeans(points: np.ndarray, k: int) -> np.ndarray:
    """Labels 0 .. k'-1 (k' <= k: empty clusters dropped) of a seeded k-means."""
    if k <= 1 or len(points) <= 1:
        return np.zeros(len(points), dtype=np.int64)
    _, labels = scipy.cluster.vq.kmeans2(points, k, seed=0, minit="++")
    return np.unique(labels, return_inverse=True)[1].reshape(-1).astype(np.int64)


#: How far upstream of its release points (in local chords) a piece is tabulated for:
#: released just ahead of a leading edge, the pieces move downstream.  Measured, 1,000
#: pieces each on the Table 3.2 wing at -5, 0, 5 and 13 degrees, with the fastest and
#: widest initial motions of the sensitivity ranges, the release 3 cm ahead, the lightest
#: and smallest plates, and on a 30 degree swept wing: none came more than 0.09 chord
#: upstream of its release point (at 13 degrees).
UPSTREAM_REACH = 0.25


def _span_slab(corners: np.ndarray, y0: float, y1: float) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) (3,) m of the panels ``corners`` (N, 4, 3) that reach into the span stations
    [y0, y1]: a bound on the part of the surface there (the whole surface where none do)."""
    y = corners[..., 1]
    sel = (y.max(axis=1) >= y0) & (y.min(axis=1) <= y1)
    pts = corners[sel if sel.any() else slice(None)].reshape(-1, 3)
    return pts.min(axis=0), pts.max(axis=0)


def _plan_wing(
    sol, plane_x, h_fine, h_coarse, panels_per_cluster, near_level, y_range, release_line=None
):
    """The one-wing plan: nested boxes about the whole wing, every cluster its own group.
    With ``y_range``, the levels next to the wing cover only the part of it near the release
    stations; with ``release_line``, no level reaches further upstream of the release
    points than :data:`UPSTREAM_REACH` chords."""
    mesh = sol.mesh
    chord = float(mesh.info.get("mean_chord", np.ptp(mesh.vertices[:, 0]) or 1.0))
    h1 = float(h_fine or 0.05 * chord)
    h0 = float(h_coarse or 0.25 * chord)
    lo = mesh.vertices.min(axis=0)
    hi = mesh.vertices.max(axis=0)
    if plane_x is None:
        plane_x = float(hi[0] + 6.5 * chord)
    span = float(np.ptp(mesh.vertices[:, 1]))
    nb = mesh.n_panels
    k = int(np.clip(round(nb / max(panels_per_cluster, 1)), min(8, nb), 63))
    labels = _kmeans(mesh.centroids, k)
    # whole-body tier: finest first; the coarse level covers the flight domain
    lo2 = np.array([lo[0] - 1.5 * chord, lo[1] - 0.4 * span - chord, lo[2] - 3.5 * chord])
    hi2 = np.array(
        [max(hi[0], plane_x) + 0.5 * chord, hi[1] + 0.4 * span + chord, hi[2] + 3.5 * chord]
    )
    # the box within 0.15 chord is the cluster tier's, and the near level's if it has one
    margins = [0.15 * chord, 0.3 * chord, 1.2 * chord]
    boxes = [(lo - m, hi + m) for m in margins]
    if y_range is not None:
        # next to the wing a piece is milliseconds from its release and close to its
        # release station: each near level reaches its own margin plus a quarter chord
        # either side of the stations (measured: the pieces over the wing stay within it),
        # and along the stream and across the wing its own margin about the part of the
        # wing there (a swept or tapered wing's other stations lie elsewhere); further out
        # the coarse level covers the spread of the footprint
        y0, y1 = sorted(float(v) for v in y_range)
        for (box_lo, box_hi), m in zip(boxes, margins):
            box_lo[1] = max(box_lo[1], y0 - m - 0.25 * chord)
            box_hi[1] = min(box_hi[1], y1 + m + 0.25 * chord)
            s_lo, s_hi = _span_slab(mesh.corners, box_lo[1], box_hi[1])
            box_lo[[0, 2]] = np.maximum(box_lo[[0, 2]], s_lo[[0, 2]] - m)
            box_hi[[0, 2]] = np.minimum(box_hi[[0, 2]], s_hi[[0, 2]] + m)
        lo2[1] = max(lo2[1], y0 - 0.4 * span - chord)
        hi2[1] = min(hi2[1], y1 + 0.4 * span + chord)
    boxes.append((lo2, hi2))
    if release_line is not None:
        x0 = min(p[0] for p in release_line.points) - UPSTREAM_REACH * release_line.chord
        for box_lo, _ in boxes:
            box_lo[0] = max(box_lo[0], x0)
    tier_box = boxes[0]
    if not near_level:
        boxes = boxes[1:]
    spacings = ([0.5 * h1] if near_level else []) + [h1, 2.0 * h1, h0]
    own = int(labels.max()) + 1
    info = {"plane_x": plane_x, "y_range": y_range}
    return _Plan(boxes, spacings, labels, own, tier_box, h1, info)


def _plan_bodies(sol, plane_x, panels_per_cluster, release, body_h):
    """The plan for several bodies (an aircraft), around where the pieces go.

    The surface the pieces leave (the component nearest the release points) gets the
    wing plan's three levels next to it, cut to the release stations along its span, and
    the cluster tier; every other component gets a fine and a middle level scaled on its
    own size (the median of its bounding-box extents: a tail's chord, a fuselage's or
    nacelle's diameter).  All levels are cut to the flight corridor, the coarse level:
    from just upstream of the release points to past the collection plane, the
    footprint's spread across and above.  What lies outside every grid takes the exact
    sum, so this only decides speed."""
    mesh = sol.mesh
    comp = mesh.component
    corners = mesh.corners
    rel = np.atleast_2d(np.asarray(release, dtype=np.float64))
    r_lo, r_hi = rel.min(axis=0), rel.max(axis=0)
    centre = 0.5 * (r_lo + r_hi)
    s = int(comp[np.argmin(np.sum((mesh.centroids - centre) ** 2, axis=1))])
    n_comp = int(comp.max()) + 1
    lo_k = np.array([corners[comp == k].reshape(-1, 3).min(axis=0) for k in range(n_comp)])
    hi_k = np.array([corners[comp == k].reshape(-1, 3).max(axis=0) for k in range(n_comp)])
    ext = hi_k - lo_k
    scale = np.median(ext, axis=1)
    # the shed surface's span axis (its longest extent across the stream) and its chord
    # at the stations: the streamwise extent of its panels there
    ax = 1 + int(np.argmax(ext[s, 1:]))
    band = (comp == s) & (
        np.abs(mesh.centroids[:, ax] - centre[ax]) <= 0.5 * (r_hi - r_lo)[ax] + 0.5 * scale[s]
    )
    chord = float(np.ptp(corners[band][:, :, 0])) if band.any() else float(scale[s])
    scale[s] = chord
    if plane_x is None:
        plane_x = float(r_hi[0] + 6.5 * chord)
    # the footprint spreads with the span on the release side (a wing's half, not both)
    half = float(ext[s, ax])
    if lo_k[s, ax] < centre[ax] < hi_k[s, ax] and lo_k[s, ax] < 0.0 < hi_k[s, ax]:
        half = float(hi_k[s, ax] if centre[ax] >= 0.0 else -lo_k[s, ax])
    spread = 0.4 * half + chord
    lo2 = r_lo - np.array([1.5 * chord, spread, 3.5 * chord])
    hi2 = r_hi + np.array([0.0, spread, 3.5 * chord])
    hi2[0] = max(r_hi[0], plane_x) + 0.5 * chord
    levels = []
    for k in range(n_comp):
        h = (0.05 if k == s else body_h) * float(scale[k])
        spec = [(0.5 * h, 0.15), (h, 0.3), (2.0 * h, 1.2)] if k == s else [(h, 0.3), (2.0 * h, 1.2)]
        for hh, frac in spec:
            m = frac * float(scale[k])
            a, b = lo_k[k] - m, hi_k[k] + m
            if k == s:
                a[ax] = max(a[ax], r_lo[ax] - m - 0.25 * chord)
                b[ax] = min(b[ax], r_hi[ax] + m + 0.25 * chord)
            a, b = np.maximum(a, lo2), np.minimum(b, hi2)
            if np.all(b > a):
                levels.append((hh, k == s, a, b))
    # finest first; at equal spacing the shed surface's level first
    levels.sort(key=lambda lv: (lv[0], not lv[1]))
    boxes = [(a, b) for _, _, a, b in levels] + [(lo2, hi2)]
    spacings = [hh for hh, _, _, _ in levels] + [0.25 * chord]
    # the cluster tier covers the shed surface's finest box, where the pieces start (a small
    # component, a pylon, may have a finer level of its own elsewhere)
    shed_boxes = [(a, b) for _, own, a, b in levels if own]
    tier_box = shed_boxes[0] if shed_boxes else boxes[0]
    # panel clusters per component (a cluster never straddles two bodies)
    ppc = max(panels_per_cluster, 1)
    labels = np.empty(mesh.n_panels, dtype=np.int64)
    nxt = 0
    for k in range(n_comp):
        idx = np.flatnonzero(comp == k)
        lab = _kmeans(mesh.centroids[idx], max(1, round(len(idx) / ppc)))
        labels[idx] = lab + nxt
        nxt += int(lab.max()) + 1
    # the cluster tier's own groups: the shed surface's clusters that reach its box (a
    # cluster further away is smooth there, and joins the rest)
    reach = 0.5 * chord
    own_mask = np.zeros(nxt, dtype=bool)
    for c in range(nxt):
        sel = labels == c
        if comp[sel][0] != s:
            continue
        pts = corners[sel].reshape(-1, 3)
        own_mask[c] = bool(
            np.all(pts.max(axis=0) >= tier_box[0] - reach)
            and np.all(pts.min(axis=0) <= tier_box[1] + reach)
        )
    order = np.concatenate([np.flatnonzero(own_mask), np.flatnonzero(~own_mask)])
    rank = np.empty(nxt, dtype=np.int64)
    rank[order] = np.arange(nxt)
    canonical, labels = labels, rank[labels]
    info = {
        "plane_x": plane_x,
        "release": rel.tolist(),
        "shed_component": mesh.component_names[s],
        "scales": {mesh.component_names[k]: float(scale[k]) for k in range(n_comp)},
    }
    own = int(own_mask.sum())
    return _Plan(boxes, spacings, labels, own, tier_box, 0.05 * chord, info, canonical)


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
    body_h: float = 0.1,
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
        pieces start; the cluster tier's box either way).  Measured on the default study
        (5,000 pieces, December 2026): without it a new geometry's set-up is 0.5-0.7 s
        shorter (2.3-2.5 against 3.0 s), a new AOA's flight 8-22 % longer, and the
        fast-vs-exact crossing difference at 9 degrees larger (median 0.065 against
        0.056 mm, max 0.64 against 0.33 mm).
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
    body_h : float
        On several bodies, the fine spacing next to each component but the shed surface,
        in units of its size (the middle level twice that).  Measured on
        ``thesis_wing_body``: 0.1 against 0.05 halves the nodes (442,000 to 210,000) and
        the set-up CPU time (145 to 89 s on a loaded machine) for the same outcomes; the
        pieces that pass close to a body take more exact sums there.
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
        plan = _plan_bodies(sol, plane_x, panels_per_cluster, release, body_h)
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
        body_h,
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
    lv = parts[0][1].levels
    grid = Grids(
        lv.origin,
        lv.h,
        lv.shape,
        lv.node_off,
        lv.cell_off,
        np.zeros((len(lv.node_done), 3)),
        # a cell without a whole stencil is never read (1); the others wait to be read
        np.where(lv.full, PENDING, 1).astype(np.uint8),
    )
    wake_values = np.zeros_like(grid.values)
    lazy = _LazyField(
        grid,
        wake_values,
        [(c, r.levels, r.f, r.f_wake) for c, r in parts],
        limit,
        _near_lines(grid, wake),
    )
    release, frames = Grids.empty(), np.zeros((0, 4, 3))
    if plan.release:
        release, rerr = _combine([(c, r.release, r.release_err) for c, r in parts])
        rflags = _flags(release, rerr, limit) | _frame_near_lines(plan.release, wake)
        release = dataclasses.replace(release, flags=np.ascontiguousarray(rflags.astype(np.uint8)))
        frames = parts[0][1].frames
    t_grid = time.perf_counter() - t0
    info = {
        "grid_s": t_grid,
        # the lattice points this build evaluated (not those earlier plans left in the store)
        "evaluated": _evaluated(owner) - evaluated0,
        "nodes": int(grid.values.shape[0]),
        "h": plan.spacings,
        "release_nodes": int(release.values.shape[0]),
        "release_flagged_fraction": [
            float(np.mean(f != 0)) for f in np.split(release.flags, release.cell_off[1:])
        ]
        if plan.release
        else [],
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
        complement_cells=float(np.mean(comp.cell_set >= 0)) if comp.cell_set.size else 0.0,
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
    )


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


def _basis_of(sol):
    """The :class:`~icecore.flow.basis.FlowBasis` ``sol`` was combined from, while it is
    alive, or None (a solution solved on its own, or one whose ``core_ratio``, free for the
    strengths but not for tables next to the body, differs from the basis's)."""
    ref = sol.__dict__.get("_basis")
    basis = ref() if ref is not None else None
    if basis is None or basis.flow.core_ratio != sol.flow.core_ratio:
        return None
    return basis


def _evaluated(owner) -> int:
    store = owner.__dict__.get("_nodes")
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
    ``f`` (body and wake) and ``f_wake`` (wake alone) of ``levels``, filled where read."""

    levels: _LazyLevels
    f: int
    f_wake: int
    cluster_grids: Grids
    cluster_err: np.ndarray
    release: Grids
    release_err: np.ndarray
    frames: np.ndarray


def _basis_parts(basis, key, coef: dict, raw_of) -> list[tuple[float, _Raw]]:
    """[(c_k, raw_k)] whose combination is the grids of a flow of weights ``coef`` on
    ``basis``; ``raw_of(keys)`` tabulates unit solutions (the ones a flow needs the
    first time, together), kept on the basis under ``key``.  Every flow's grids are the same sum in the
    same order whatever was tabulated before, so a footprint does not depend on which
    flows a process met first (bitwise, on any worker)."""
    lock = basis.__dict__.setdefault("_raw_lock", threading.Lock())
    with lock:
        store = basis.__dict__.setdefault("_raw", {}).setdefault(key, {})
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
    store = owner.__dict__.setdefault("_nodes", _NodeStore(mesh.vertices.min(axis=0)))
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

    def body_and_wake(p, aid=None):
        w = np.stack([wk.velocity(p) for wk in wakes], axis=1)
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
    release, frames = [None] * len(sols), np.zeros((0, 4, 3))
    if plan.release:
        # next to the leading edge the tree visits nearly every panel exactly; these points
        # are few and their own (off every lattice), so they are not kept in the store
        release, frames = _tabulate_frames(
            plan.release,
            lambda p: body_and_wake(p, aid)[:, : len(sols)],
            len(sols),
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
                *(release[k] or (Grids.empty(), np.zeros((0, 3)))),
                frames,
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
