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
from icecore.flow.kernels import field_layout as slot
from icecore.flow.kernels.tables import (
    PENDING,
    WAKE_EXACT,
    WAKE_GRID,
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
    lazy, release_lazy : _LazyField, optional
        What fills the whole-body grid's and the release grids' cells where points read
        them (:meth:`fill`).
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
    release_lazy: _LazyField | None = field(default=None, repr=False)
    mach: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    v_list: np.ndarray = field(init=False, repr=False)
    v_off: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        v_list, v_off = group_vertices(self.clusters, self.e_off, self.s_off)
        object.__setattr__(self, "v_list", v_list)
        object.__setattr__(self, "v_off", v_off)

    def flat_args(self) -> tuple:
        """The kernels' field tuple: :data:`~icecore.flow.kernels.field_layout.N_SLOTS`
        arrays, each put in the slot :mod:`icecore.flow.kernels.field_layout` names (a slot
        left unfilled is an error)."""
        s: list = [None] * slot.N_SLOTS
        (
            s[slot.GRID_ORIGIN],
            s[slot.GRID_H],
            s[slot.GRID_SHAPE],
            s[slot.GRID_NODE_OFF],
            s[slot.GRID_CELL_OFF],
            s[slot.GRID_VALUES],
            s[slot.GRID_FLAGS],
        ) = self.grid.args()
        (
            s[slot.CLUSTER_ORIGIN],
            s[slot.CLUSTER_H],
            s[slot.CLUSTER_SHAPE],
            s[slot.CLUSTER_NODE_OFF],
            s[slot.CLUSTER_CELL_OFF],
            s[slot.CLUSTER_VALUES],
            s[slot.CLUSTER_FLAGS],
        ) = self.cluster_grids.args()
        s[slot.CLUSTER_LEVELS] = np.array([self.cluster_levels], dtype=np.int64)
        c = self.clusters
        s[slot.BODY_VERTS] = c.verts
        s[slot.BODY_VCORE2] = c.vcore2
        s[slot.BODY_EDGES] = c.edges
        s[slot.BODY_ELEN] = c.elen
        s[slot.BODY_ECORE2] = c.ecore2
        s[slot.BODY_GAMMA] = c.gamma
        s[slot.BODY_ESRC] = c.esrc
        s[slot.BODY_SQUADS] = c.squads
        s[slot.BODY_SSRC] = c.ssrc
        s[slot.BODY_E_OFF] = self.e_off
        s[slot.BODY_S_OFF] = self.s_off
        (
            s[slot.WAKE_VERTS],
            s[slot.WAKE_VCORE2],
            s[slot.WAKE_EDGES],
            s[slot.WAKE_ELEN],
            s[slot.WAKE_ECORE2],
            s[slot.WAKE_GAMMA],
            s[slot.WAKE_ESRC],
            s[slot.WAKE_SQUADS],
            s[slot.WAKE_SSRC],
            s[slot.WAKE_QINF],
        ) = self.wake.args()
        s[slot.QINF] = self.qinf
        s[slot.V_LIST] = self.v_list
        s[slot.V_OFF] = self.v_off
        (
            s[slot.REST_GROUP],
            s[slot.REST_E_OFF],
            s[slot.REST_S_OFF],
            s[slot.REST_V_LIST],
            s[slot.REST_V_OFF],
            s[slot.REST_CENTRES],
            s[slot.REST_RADIUS2],
            s[slot.REST_COEF],
            s[slot.REST_THETA2],
            s[slot.REST_GAMMA],
            s[slot.REST_ESRC],
            s[slot.REST_SSRC],
        ) = tree_args(self.rest, self.rest_group)
        (
            s[slot.COMP_CELL_SET],
            s[slot.COMP_VALUES],
            s[slot.COMP_MEM_OFF],
            s[slot.COMP_MEMBERS],
        ) = (self.comp or Complements.empty()).args()
        s[slot.GRID_WAKE] = np.zeros((0, 3)) if self.grid_wake is None else self.grid_wake
        s[slot.FRAMES] = np.zeros((0, 4, 3)) if self.frames is None else self.frames
        # the release grids are in their lattices' index coordinates: no origin or spacing
        (
            _,
            _,
            s[slot.RELEASE_SHAPE],
            s[slot.RELEASE_NODE_OFF],
            s[slot.RELEASE_CELL_OFF],
            s[slot.RELEASE_VALUES],
            s[slot.RELEASE_FLAGS],
        ) = (self.release or Grids.empty()).args()
        s[slot.MACH_MAP] = self.mach
        missing = [slot.SLOTS[k] for k, a in enumerate(s) if a is None]
        if missing:
            raise AssertionError(f"field tuple slots left unfilled: {missing}")
        return tuple(s)

    def coverage(self) -> list[dict]:
        """Per whole-body level: the fraction of its readable cells (those with a whole
        stencil) tabulated so far, and of those the fractions the near tiers serve (flagged
        1 or :data:`~icecore.flow.kernels.tables.WAKE_GRID`) and those flagged
        :data:`~icecore.flow.kernels.tables.WAKE_EXACT`."""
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
                    "flagged": float(np.sum((filled == 1) | (filled == WAKE_GRID)) / m),
                    "wake_exact": float(np.sum(filled == WAKE_EXACT) / m),
                }
            )
        return out

    def _lazies(self) -> list:
        return [z for z in (self.lazy, self.release_lazy) if z is not None]

    @property
    def fill_stats(self) -> dict:
        """What filling the whole-body levels and the release grids has cost so far: the
        fills (each the blocks one round of stopped pieces asked for), their time (s) and
        the points evaluated (this build's included)."""
        return {
            "fills": sum(z.fills for z in self._lazies()),
            "fill_s": sum(z.fill_s for z in self._lazies()),
            "evaluated": self.evaluated,
        }

    @property
    def evaluated(self) -> int:
        """The points this field's build and its fills so far evaluated (those an earlier
        plan on the geometry left in the store are not evaluated again)."""
        return int(self.info.get("evaluated", 0)) + sum(z.evaluated for z in self._lazies())

    def fill(self, cells) -> None:
        """Tabulate the cells ``cells`` (the ones a flight's pieces asked for: whole-body
        cells by their global index, release cells after them,
        :func:`~icecore.flow.kernels.tables.pending_cells`) and the blocks around them;
        a no-op for tables without pending cells."""
        cells = np.asarray(cells, dtype=np.int64)
        n_grid = len(self.grid.flags)
        if self.lazy is not None:
            self.lazy.fill(cells[cells < n_grid])
        if self.release_lazy is not None:
            self.release_lazy.fill(cells[cells >= n_grid] - n_grid)

    def complete(self) -> FastField:
        """Tabulate every cell (the whole tables, as a dense build would); returns self."""
        for z in self._lazies():
            z.complete()
        return self

    def _filled_for(self, pts: np.ndarray) -> tuple:
        args = self.flat_args()
        # a release cell filled and flagged sends a point on to a coarser one, or to the
        # whole-body grid: fill until none it reads is pending
        while self._lazies():
            asked = pending_cells(pts, args)
            if not np.any(asked >= 0):
                break
            self.fill(asked[asked >= 0])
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
            + sum(z.nbytes for z in self._lazies())
        )


def tree_args(tree: ClusterTree | None, group=(-1, 0, 0)) -> tuple:
    """The field tuple's tree part (slots ``REST_GROUP`` .. ``REST_SSRC`` of
    :mod:`icecore.flow.kernels.field_layout`, in that order): a one-set
    :class:`ClusterTree` and the group it sums, or empty arrays."""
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
