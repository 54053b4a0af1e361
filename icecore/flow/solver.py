"""Dirichlet source/doublet panel solution with a flat Kutta wake (PHYSICS.md section 2).

On every body panel i, the perturbation potential just inside the body is zero:

    sum_j C_ij mu_j + sum_w C_iw mu_w + sum_j B_ij sigma_j = 0,

with ``mu_w = mu_upper - mu_lower`` for each trailing-edge strip (Kutta condition).  The
potential inside the body is then the free stream's, so the jump across the surface gives
``phi_outside = -mu`` and ``d phi / dn = sigma``: the zero-normal-flow condition fixes
``sigma_j = -n_j . Q_inf`` with the kernels' sign convention (a source sheet of positive
strength pushes fluid outward).  Katz & Plotkin write ``sigma = n . Q_inf`` with their
opposite-signed source potential; the physics is the same (the sphere test checks it).
"""

from __future__ import annotations

import time

import numpy as np

from icecore.flow.linear import solve_doublets
from icecore.flow.solution import FlowSolution, PanelSet
from icecore.geometry.mesh import PanelMesh
from icecore.specs import FlowSpec, WingSpec

__all__ = ["solve_flow", "wake_panels"]


def wake_panels(mesh: PanelMesh, flow: FlowSpec) -> np.ndarray:
    """Corners (S, 4, 3) of the flat wake panels shed from the mesh's trailing edge.

    Each panel runs from its trailing-edge segment ``wake_length`` spans downstream, along
    +x (``wake_direction="chord"``) or along the free stream (``"freestream"``), ordered so
    its normal points to the upper side.
    """
    te = mesh.trailing_edge
    if te is None:
        return np.empty((0, 4, 3))
    span = float(mesh.info.get("span", np.ptp(mesh.vertices[:, 1]) or 1.0))
    length = flow.wake_length * span
    if flow.wake_direction == "chord":
        direction = np.array([1.0, 0.0, 0.0])
    else:
        direction = np.asarray(flow.freestream) / flow.speed
    far_start = te.start + length * direction
    far_end = te.end + length * direction
    # start -> downstream -> across -> back: counter-clockwise seen from above
    return np.ascontiguousarray(np.stack([te.start, far_start, far_end, te.end], axis=1))


def solve_flow(body: WingSpec | PanelMesh, flow: FlowSpec | None = None) -> FlowSolution:
    """Solve the potential flow about a wing or any closed panel mesh.

    Parameters
    ----------
    body : WingSpec or PanelMesh
        A wing (meshed with :func:`icecore.geometry.wing.wing_mesh`, Kutta wake added) or
        a mesh; a mesh without a trailing edge is solved as a non-lifting closed body.
    flow : FlowSpec, optional
        Free stream and panel settings (default: the thesis's Table 3.2 flow).

    Returns
    -------
    FlowSolution
    """
    from icecore.geometry.wing import wing_mesh

    flow = flow or FlowSpec()
    t0 = time.perf_counter()
    wing = body if isinstance(body, WingSpec) else None
    mesh = wing_mesh(body) if wing is not None else body
    if not isinstance(mesh, PanelMesh):
        raise TypeError(f"solve_flow needs a WingSpec or a PanelMesh, not {type(body).__name__}")
    t_mesh = time.perf_counter() - t0
    qinf = np.asarray(flow.freestream, dtype=np.float64)
    wake = PanelSet.from_corners(wake_panels(mesh, flow))
    te = mesh.trailing_edge
    sigma = -(mesh.normals @ qinf)
    no_te = np.empty(0, dtype=np.int64)
    # dense LU, or GMRES with a matrix-free operator above linear.MAX_DENSE panels
    mu, solve_info = solve_doublets(
        mesh,
        wake,
        te.upper if wake.n else no_te,
        te.lower if wake.n else no_te,
        sigma,
        far_factor=flow.far_factor,
        method=flow.solver,
        tol=flow.solver_tol,
    )
    mu_wake = mu[te.upper] - mu[te.lower] if wake.n else np.empty(0)
    return FlowSolution(
        mesh=mesh,
        flow=flow,
        wing=wing,
        sigma=sigma,
        mu=mu,
        wake=wake,
        mu_wake=mu_wake,
        timings={
            "mesh_s": t_mesh,
            "assemble_s": solve_info["assemble_s"],
            "solve_s": solve_info["solve_s"],
        },
    )
