"""The particle layer's jitted kernels, one module per step (plain float64 arrays in and out).

* :mod:`icecore.particle.kernels.aero`: state and plate-parameter layouts (``N_STATE``,
  ``P_*``, law codes), attitude (quaternions, rotation matrix) and the plate's
  aerodynamic loads (C_N laws, centre of pressure, pitch and roll moments).
* :mod:`icecore.particle.kernels.integrator`: the 6-DOF right-hand side, the RK4 step and
  the per-piece and batch drivers (``N_EVENT``, ``N_PATH``).
* :mod:`icecore.particle.kernels.events`: plane crossing and strike detection on the
  step's Hermite interpolant, the distance to the body, the outcome codes.

Import from the step's module; this package re-exports nothing.
"""
