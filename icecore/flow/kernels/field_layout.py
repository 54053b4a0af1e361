"""The fast field's kernel tuple, slot by slot: one named index a slot.

The field kernels (:func:`icecore.flow.kernels.tables.fast_point_velocity` and the
flight's :func:`icecore.particle.kernels.integrator.field_velocity_at`) take the tabulated
field as one flat tuple of :data:`N_SLOTS` arrays (a parallel loop cannot take nested
tuples or objects), built by :meth:`icecore.flow.fastfield.FastField.flat_args` from these
same names.  Kernels read ``field[GRID_VALUES]``, never a bare number: Numba folds a
module-level integer into a compile-time constant, so a named slot compiles to the same
code as a literal.  Adding an array means adding one name here (the slots after it move
with it) and filling it in ``flat_args``, which checks that every slot is filled.

Shapes: L grid levels (Lr of the release grids), C cluster-tier groups, T tree clusters,
V vertices, E edges, S source panels; units in brackets; every array not marked int64 or
uint8 is float64.  The whole-body grid holds the body's and the wake's parts together.

The slots::

    =====================  ===================  ================================================
    slot                   shape                what
    =====================  ===================  ================================================
    Whole-body grid (:class:`~icecore.flow.fastfield.Grids`)
    --------------------------------------------------------------------------------------------
    GRID_ORIGIN       0    (L, 3)               level origins [m]
    GRID_H            1    (L,)                 level spacings [m]
    GRID_SHAPE        2    (L, 3) int64         node counts per axis
    GRID_NODE_OFF     3    (L,) int64           first node of each level
    GRID_CELL_OFF     4    (L,) int64           first cell of each level
    GRID_VALUES       5    (nodes, 3)           perturbation velocity at the nodes [m/s]
    GRID_FLAGS        6    (cells,) uint8       0 clean, 1 flagged, ``WAKE_EXACT``,
                                                ``WAKE_GRID``, ``PENDING``
    Cluster tier (``CLUSTER_LEVELS`` consecutive levels a group; the body's part of the group)
    --------------------------------------------------------------------------------------------
    CLUSTER_ORIGIN    7    (C L, 3)             as ``GRID_ORIGIN`` [m]
    CLUSTER_H         8    (C L,)               [m]
    CLUSTER_SHAPE     9    (C L, 3) int64
    CLUSTER_NODE_OFF  10   (C L,) int64
    CLUSTER_CELL_OFF  11   (C L,) int64
    CLUSTER_VALUES    12   (nodes, 3)           [m/s]
    CLUSTER_FLAGS     13   (cells,) uint8       0 clean, 1 flagged (the group's exact sum)
    CLUSTER_LEVELS    14   (1,) int64           levels a group (0: no cluster tier)
    The groups' exact tables on shared vertices (:class:`~icecore.flow.field.FieldTables`)
    --------------------------------------------------------------------------------------------
    BODY_VERTS        15   (V, 3)               vertices [m]
    BODY_VCORE2       16   (V,)                 squared regularisation core [m²]
    BODY_EDGES        17   (E, 2) int64         edges as vertex pairs
    BODY_ELEN         18   (E,)                 edge lengths [m]
    BODY_ECORE2       19   (E,)                 squared core × length² [m⁴]
    BODY_GAMMA        20   (E,)                 net circulation [m²/s]
    BODY_ESRC         21   (E, 3)               net source in-plane vector [m/s per m]
    BODY_SQUADS       22   (S, 4) int64         source panels' corner vertices
    BODY_SSRC         23   (S, 3)               sigma × normal [m/s]
    BODY_E_OFF        24   (C + 1,) int64       group c's edges ``e_off[c]:e_off[c+1]``
    BODY_S_OFF        25   (C + 1,) int64       group c's source panels
    The Kutta wake's tables (summed exactly where the whole-body grid does not hold it)
    --------------------------------------------------------------------------------------------
    WAKE_VERTS        26   (Vw, 3)              as ``BODY_VERTS`` .. ``BODY_SSRC`` [m, m/s]
    WAKE_VCORE2       27   (Vw,)
    WAKE_EDGES        28   (Ew, 2) int64
    WAKE_ELEN         29   (Ew,)
    WAKE_ECORE2       30   (Ew,)
    WAKE_GAMMA        31   (Ew,)
    WAKE_ESRC         32   (Ew, 3)
    WAKE_SQUADS       33   (Sw, 4) int64
    WAKE_SSRC         34   (Sw, 3)
    WAKE_QINF         35   (3,)                 zeros (the free stream is ``QINF``) [m/s]
    Free stream and the groups' vertices
    --------------------------------------------------------------------------------------------
    QINF              36   (3,)                 free stream [m/s]
    V_LIST            37   (n,) int64           group c's vertices ``v_list[v_off[c]:v_off[c+1]]``
    V_OFF             38   (C + 1,) int64
    The rest-of-the-body group's tree (:class:`~icecore.flow.fastfield.ClusterTree`, one set)
    --------------------------------------------------------------------------------------------
    REST_GROUP        39   (3,) int64           (group, c0, c1); (-1, 0, 0): none
    REST_E_OFF        40   (T + 1,) int64       tree cluster t's edges (on the ``BODY_*`` tables)
    REST_S_OFF        41   (T + 1,) int64       tree cluster t's source panels
    REST_V_LIST       42   (n,) int64           tree cluster t's vertices
    REST_V_OFF        43   (T + 1,) int64
    REST_CENTRES      44   (T, 3)               expansion centres [m]
    REST_RADIUS2      45   (T,)                 squared cluster radii [m²]
    REST_COEF         46   (T, 1, 10)           multipole coefficients
    REST_THETA2       47   (1,)                 squared acceptance (radii)
    REST_GAMMA        48   (E, 1)               the tree's circulations [m²/s]
    REST_ESRC         49   (E, 1, 3)            its edge source vectors [m/s per m]
    REST_SSRC         50   (S, 1, 3)            its panels' sigma × normal [m/s]
    The cluster tier's complement tables (:class:`~icecore.flow.fastfield.Complements`)
    --------------------------------------------------------------------------------------------
    COMP_CELL_SET     51   (cells,) int64       the set serving a cell, -1 none
    COMP_VALUES       52   (nodes, 3)           every group's grid summed [m/s]
    COMP_MEM_OFF      53   (sets + 1,) int64    set s's groups, summed exactly
    COMP_MEMBERS      54   (n,) int64           ``members[mem_off[s]:mem_off[s+1]]``
    The wake's part alone at the whole-body grid's nodes
    --------------------------------------------------------------------------------------------
    GRID_WAKE         55   (nodes, 3)           [m/s] (read in ``WAKE_EXACT`` and ``WAKE_GRID``
                                                cells)
    Release grids on sheared lattices along the leading edge (in index coordinates)
    --------------------------------------------------------------------------------------------
    FRAMES            56   (Lr, 4, 3)           origin [m] and inverse axes [1/m] of each level
    RELEASE_SHAPE     57   (Lr, 3) int64        node counts
    RELEASE_NODE_OFF  58   (Lr,) int64
    RELEASE_CELL_OFF  59   (Lr,) int64
    RELEASE_VALUES    60   (nodes, 3)           body and wake parts together [m/s]
    RELEASE_FLAGS     61   (cells,) uint8       0 clean
    Compressibility
    --------------------------------------------------------------------------------------------
    MACH_MAP          62   (0,) or (7,)         (1/beta, sx, sy, sz, Qx, Qy, Qz), empty when
                                                incompressible
                                                (:func:`icecore.flow.compressibility.field_map`)
    =====================  ===================  ================================================
"""

from __future__ import annotations

# whole-body grid
GRID_ORIGIN = 0
GRID_H = 1
GRID_SHAPE = 2
GRID_NODE_OFF = 3
GRID_CELL_OFF = 4
GRID_VALUES = 5
GRID_FLAGS = 6
# cluster tier
CLUSTER_ORIGIN = 7
CLUSTER_H = 8
CLUSTER_SHAPE = 9
CLUSTER_NODE_OFF = 10
CLUSTER_CELL_OFF = 11
CLUSTER_VALUES = 12
CLUSTER_FLAGS = 13
CLUSTER_LEVELS = 14
# the groups' exact tables
BODY_VERTS = 15
BODY_VCORE2 = 16
BODY_EDGES = 17
BODY_ELEN = 18
BODY_ECORE2 = 19
BODY_GAMMA = 20
BODY_ESRC = 21
BODY_SQUADS = 22
BODY_SSRC = 23
BODY_E_OFF = 24
BODY_S_OFF = 25
# the wake's tables
WAKE_VERTS = 26
WAKE_VCORE2 = 27
WAKE_EDGES = 28
WAKE_ELEN = 29
WAKE_ECORE2 = 30
WAKE_GAMMA = 31
WAKE_ESRC = 32
WAKE_SQUADS = 33
WAKE_SSRC = 34
WAKE_QINF = 35
# free stream, the groups' vertices
QINF = 36
V_LIST = 37
V_OFF = 38
# the rest-of-the-body group's tree
REST_GROUP = 39
REST_E_OFF = 40
REST_S_OFF = 41
REST_V_LIST = 42
REST_V_OFF = 43
REST_CENTRES = 44
REST_RADIUS2 = 45
REST_COEF = 46
REST_THETA2 = 47
REST_GAMMA = 48
REST_ESRC = 49
REST_SSRC = 50
# complement tables
COMP_CELL_SET = 51
COMP_VALUES = 52
COMP_MEM_OFF = 53
COMP_MEMBERS = 54
# the wake's part on the whole-body grid
GRID_WAKE = 55
# release grids
FRAMES = 56
RELEASE_SHAPE = 57
RELEASE_NODE_OFF = 58
RELEASE_CELL_OFF = 59
RELEASE_VALUES = 60
RELEASE_FLAGS = 61
# compressibility
MACH_MAP = 62

#: The tuple's length.
N_SLOTS = 63

#: The slots' names in order (``SLOTS[GRID_FLAGS] == "GRID_FLAGS"``).
SLOTS = tuple(
    name
    for name, _ in sorted(
        (
            (k, v)
            for k, v in globals().items()
            if k.isupper() and isinstance(v, int) and k != "N_SLOTS"
        ),
        key=lambda kv: kv[1],
    )
)
assert SLOTS and len(SLOTS) == N_SLOTS and [globals()[s] for s in SLOTS] == list(range(N_SLOTS))
