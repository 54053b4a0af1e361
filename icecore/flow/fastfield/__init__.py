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
  exact sum of every far component; and each of the other groups, one of the tree's
  clusters, acts by its expansion beyond ``theta`` radii too (a point next to a nacelle
  lies off their grids).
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
  cells its points read first.  The release grids fill the same way
  (:class:`_LazyFrames`): a release cell not filled yet is asked for after the
  whole-body cells (:func:`~icecore.flow.kernels.tables.pending_cells`).  A value does
  not depend on when or with which others it was evaluated, so the tables read, and
  every footprint, equal those of the whole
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

One module a job: :mod:`~icecore.flow.fastfield.grids` (the grid levels),
:mod:`~icecore.flow.fastfield.store` (the node store and its lattices),
:mod:`~icecore.flow.fastfield.tree` (the cluster tree), :mod:`~icecore.flow.fastfield.checks`
(flags, wake lines, complement tables), :mod:`~icecore.flow.fastfield.tabulation`
(tabulating with centre errors), :mod:`~icecore.flow.fastfield.fill` (lazy filling),
:mod:`~icecore.flow.fastfield.layout` (:class:`FastField` and the kernels' tuple),
:mod:`~icecore.flow.fastfield.plan` (where the grids go),
:mod:`~icecore.flow.fastfield.combine` (the basis combination) and
:mod:`~icecore.flow.fastfield.build` (:func:`build_fast_field`).  The names every module
holds are importable from the package, as they were from the single module before.
"""

from __future__ import annotations

from icecore.flow.fastfield.build import _OWN_LOCK as _OWN_LOCK
from icecore.flow.fastfield.build import (
    build_fast_field,
    exact_field,
)
from icecore.flow.fastfield.checks import (
    Complements,
    complements,
)
from icecore.flow.fastfield.checks import _flags as _flags
from icecore.flow.fastfield.checks import _frame_near_lines as _frame_near_lines
from icecore.flow.fastfield.checks import _live_lines as _live_lines
from icecore.flow.fastfield.checks import _near_lines as _near_lines
from icecore.flow.fastfield.checks import _within as _within
from icecore.flow.fastfield.combine import _basis_of as _basis_of
from icecore.flow.fastfield.combine import _basis_parts as _basis_parts
from icecore.flow.fastfield.combine import _combine as _combine
from icecore.flow.fastfield.combine import _evaluated as _evaluated
from icecore.flow.fastfield.combine import _group_ranges as _group_ranges
from icecore.flow.fastfield.combine import _Raw as _Raw
from icecore.flow.fastfield.combine import _raw as _raw
from icecore.flow.fastfield.combine import _TierSums as _TierSums
from icecore.flow.fastfield.fill import _BLOCK_CELLS as _BLOCK_CELLS
from icecore.flow.fastfield.fill import BLOCK
from icecore.flow.fastfield.fill import _cells_of as _cells_of
from icecore.flow.fastfield.fill import _LazyField as _LazyField
from icecore.flow.fastfield.fill import _LazyFrames as _LazyFrames
from icecore.flow.fastfield.fill import _LazyLevels as _LazyLevels
from icecore.flow.fastfield.fill import _neighbours as _neighbours
from icecore.flow.fastfield.fill import _stencil_nodes as _stencil_nodes
from icecore.flow.fastfield.grids import (
    Grids,
)
from icecore.flow.fastfield.layout import (
    FastField,
    tree_args,
)
from icecore.flow.fastfield.plan import (
    RELEASE_LEVELS,
    UPSTREAM_REACH,
    ReleaseLine,
    release_levels,
)
from icecore.flow.fastfield.plan import _kmeans as _kmeans
from icecore.flow.fastfield.plan import _Plan as _Plan
from icecore.flow.fastfield.plan import _plan_bodies as _plan_bodies
from icecore.flow.fastfield.plan import _plan_wing as _plan_wing
from icecore.flow.fastfield.plan import _span_slab as _span_slab
from icecore.flow.fastfield.store import _Box as _Box
from icecore.flow.fastfield.store import _Boxes as _Boxes
from icecore.flow.fastfield.store import _index_box as _index_box
from icecore.flow.fastfield.store import _lattice as _lattice
from icecore.flow.fastfield.store import _lattice_points as _lattice_points
from icecore.flow.fastfield.store import _NodeStore as _NodeStore
from icecore.flow.fastfield.store import _unique_in as _unique_in
from icecore.flow.fastfield.tabulation import _needs_check as _needs_check
from icecore.flow.fastfield.tabulation import _tabulate as _tabulate
from icecore.flow.fastfield.tabulation import _tabulate_lattice as _tabulate_lattice
from icecore.flow.fastfield.tree import (
    ClusterTree,
    TierAid,
    cluster_tree,
    group_vertices,
    multipole_coefficients,
    tier_aid,
)
from icecore.flow.fastfield.tree import _cluster_tables as _cluster_tables
from icecore.flow.fastfield.tree import _tables as _tables

__all__ = [
    "BLOCK",
    "ClusterTree",
    "Complements",
    "FastField",
    "Grids",
    "RELEASE_LEVELS",
    "ReleaseLine",
    "TierAid",
    "UPSTREAM_REACH",
    "build_fast_field",
    "cluster_tree",
    "complements",
    "exact_field",
    "group_vertices",
    "multipole_coefficients",
    "release_levels",
    "tier_aid",
    "tree_args",
]
