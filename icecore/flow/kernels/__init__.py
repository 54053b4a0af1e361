"""The flow layer's jitted kernels, one module per step (plain float64 arrays in and out).

* :mod:`icecore.flow.kernels.influence`: one panel at one point (potentials, velocities,
  solid angle, point-panel far field), the dense influence matrices, and the near-field
  and point-sum pieces of the matrix-free solver; ``FOUR_PI`` and ``EDGE_EPS``.
* :mod:`icecore.flow.kernels.velocity`: the exact field velocity, panel by panel and per
  unique edge and vertex, and the solid-angle sum.
* :mod:`icecore.flow.kernels.tables`: the tabulated (fast) field: Catmull-Rom grid lookup,
  body and total velocity from the tables.
* :mod:`icecore.flow.kernels.tree`: the cluster-tree sum point by point (multipole
  expansions far, exact sums near).
* :mod:`icecore.flow.kernels.tabulate`: what fills the tables: the tree sum at many
  points at once (vectorised), the grids' values at cell centres for their checks.

Import from the step's module; this package re-exports nothing.
"""
