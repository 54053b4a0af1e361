"""The field's layout: :class:`FastField`, what the kernels read, and the flat tuple it
hands them (:meth:`FastField.flat_args`, slots named in
:mod:`icecore.flow.kernels.field_layout`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from icecore.flow.fastfield.checks import Complements
from icecore.flow.fastfield.fill import _LazyField
from icecore.flow.fastfield.grids import Grids
from icecore.flow.fastfield.tree import ClusterTree, group_vertices
from icecore.flow.field import FieldTables
from icecore.flow.kernels.tables import (
    PENDING,
    WAKE_EXACT,
    fast_field_tiers,
    fast_field_velocity,
    pending_cells,
)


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
