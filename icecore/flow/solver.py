"""Dirichlet source/doublet panel solution with a flat Kutta wake (docs/physics.md section 2).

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

import dataclasses
import time
import warnings
from collections.abc import Sequence

import numpy as np

from icecore.flow import compressibility as cmp
from icecore.flow.basis import cached_basis, uses_basis
from icecore.flow.linear import solve_doublets
from icecore.flow.problem import body_mesh, wake_panels
from icecore.flow.solution import FlowSolution, PanelSet
from icecore.geometry.mesh import PanelMesh
from icecore.specs import AircraftSpec, FlowSpec, WingSpec

__all__ = ["body_mesh", "solve_flow", "wake_panels"]


def solve_flow(
    body: WingSpec | AircraftSpec | PanelMesh | Sequence,
    flow: FlowSpec | None = None,
    *,
    basis: bool = True,
) -> FlowSolution:
    """Solve the potential flow about a wing, a whole aircraft, or any closed panel mesh.

    With the wake along the chord (the default) the solution is linear in the free stream:
    the first call for a geometry solves the unit free streams once
    (:class:`icecore.flow.basis.FlowBasis`, cached per process, keyed on the body and the
    flow's geometry settings), and every flow on that geometry, at any angle of attack or
    speed, is combined from them without a solve (``timings["solve_s"]`` 0,
    ``solver_info["from_basis"]`` True).  A free-stream wake moves with the flow and is
    solved per flow.

    Parameters
    ----------
    body : WingSpec, AircraftSpec, PanelMesh, or a list of them
        A wing (meshed with :func:`icecore.geometry.wing.wing_mesh`, Kutta wake added), an
        aircraft (:func:`icecore.geometry.aircraft.aircraft_mesh`: one watertight surface,
        a Kutta wake from every lifting surface, through-flow nacelle faces), a mesh (one
        without a trailing edge is solved as a non-lifting closed body), or a list of
        these, united into one surface.
    flow : FlowSpec, optional
        Free stream and panel settings (default: the thesis's Table 3.2 flow).
    basis : bool
        Combine the solution from the geometry's cached flow basis where the flow allows
        it (default); False solves this flow alone, as before.

    At ``flow.mach > 0`` the flow is the linearised compressible one (Prandtl-Glauert /
    Gothert, :mod:`icecore.flow.compressibility`): the equivalent incompressible problem
    about the body stretched along x is solved (``FlowSolution.equivalent``) and mapped
    back; a warning says when the lowest Cp passes the critical Cp*.

    Returns
    -------
    FlowSolution
        Source and doublet strengths on the body (``sigma``, ``mu``) and the wake, with
        :meth:`~FlowSolution.velocity` (m/s at points in m), ``cp`` per panel, the
        coefficients ``cl``, ``cdi``, ``cm`` and :meth:`~FlowSolution.component_loads`,
        ``timings`` (s) and ``solver_info``.

    Examples
    --------
    >>> import icecore as ic
    >>> sol = ic.solve_flow(ic.WingSpec.thesis_mesh(), ic.FlowSpec())
    >>> sol.mesh.n_panels
    126
    >>> 0.2 < sol.cl < 0.6
    True
    """
    flow = flow or FlowSpec()
    if flow.mach > 0.0:
        return _compressible(body, flow, basis)
    if basis and uses_basis(body, flow):
        return _from_basis(body, flow)
    return _solve_one(body, flow)


def _compressible(body, flow: FlowSpec, basis: bool) -> FlowSolution:
    """A flow at M > 0: the equivalent incompressible problem about the body stretched by
    1/beta along x (:mod:`icecore.flow.compressibility`), solved as any other (from its
    own cached basis: one per geometry and Mach number), wrapped on the physical mesh."""
    t0 = time.perf_counter()
    mesh = body_mesh(body)
    b = flow.beta
    eq = solve_flow(cmp.stretch_mesh(mesh, 1.0 / b), cmp.equivalent_flow(flow), basis=basis)
    t_mesh = time.perf_counter() - t0
    incompressible = None
    if flow.cp_rule != "prandtl_glauert":
        incompressible = solve_flow(mesh, flow.replace(mach=0.0), basis=basis)
    sol = FlowSolution(
        mesh=mesh,
        flow=flow,
        wing=body if isinstance(body, WingSpec) else None,
        aircraft=body if isinstance(body, AircraftSpec) else None,
        sigma=eq.sigma / b,
        mu=eq.mu / b,
        wake=PanelSet.from_corners(cmp.stretch_x(eq.wake.corners, b)),
        mu_wake=eq.mu_wake / b,
        timings={**eq.timings, "mesh_s": t_mesh},
        solver_info={**eq.solver_info, "mach": flow.mach, "beta": b},
        equivalent=eq,
        incompressible=incompressible,
    )
    cp_star = cmp.critical_cp(flow.mach)
    cp_min = float(sol.cp.min(initial=np.inf))
    if cp_min < cp_star:
        warnings.warn(
            f"the lowest Cp ({cp_min:.3f}) is below the critical Cp* ({cp_star:.3f}) at "
            f"M = {flow.mach:g}: the flow is locally supersonic there and the linearised "
            f"compressibility rule ({flow.cp_rule}) does not hold",
            stacklevel=3,
        )
    return sol


def _from_basis(body, flow: FlowSpec) -> FlowSolution:
    base, built = cached_basis(body, flow)
    sol = base.solution(flow)
    changes = {}
    if built:  # this call paid for the basis: say so (mesh, assembly, solve of k columns)
        changes["timings"] = {**sol.timings, **base.timings}
    # an equal body (same spec JSON, same mesh digest): hand back the caller's own object
    if isinstance(body, PanelMesh) and sol.mesh is not body:
        changes["mesh"] = body
    elif isinstance(body, WingSpec) and sol.wing is not body:
        changes["wing"] = body
    elif isinstance(body, AircraftSpec) and sol.aircraft is not body:
        changes["aircraft"] = body
    if not changes:
        return sol
    out = dataclasses.replace(sol, **changes)
    out.cache.basis = sol.cache.basis  # what its fast field is combined from
    return out


def _solve_one(body, flow: FlowSpec) -> FlowSolution:
    """One flow's own solve (a free-stream wake, or ``solve_flow(basis=False)``)."""
    t0 = time.perf_counter()
    wing = body if isinstance(body, WingSpec) else None
    aircraft = body if isinstance(body, AircraftSpec) else None
    mesh = body_mesh(body)
    t_mesh = time.perf_counter() - t0
    qinf = np.asarray(flow.freestream, dtype=np.float64)
    wake = PanelSet.from_corners(wake_panels(mesh, flow))
    te = mesh.trailing_edge
    # through-flow faces (nacelle inlet and exhaust) carry their normal velocity
    vn = np.asarray(mesh.info.get("vn_per_speed", 0.0)) * flow.speed
    sigma = vn - mesh.normals @ qinf
    no_te = np.empty(0, dtype=np.int64)
    # dense LU, or GMRES with a matrix-free operator above linear.MAX_DENSE panels
    mu, solve_info = solve_doublets(
        mesh,
        wake,
        te.wake_upper if wake.n else no_te,
        te.wake_lower if wake.n else no_te,
        sigma,
        far_factor=flow.far_factor,
        method=flow.solver,
        tol=flow.solver_tol,
    )
    mu_wake = mu[te.wake_upper] - mu[te.wake_lower] if wake.n else np.empty(0)
    return FlowSolution(
        mesh=mesh,
        flow=flow,
        wing=wing,
        aircraft=aircraft,
        sigma=sigma,
        mu=mu,
        wake=wake,
        mu_wake=mu_wake,
        timings={
            "mesh_s": t_mesh,
            "assemble_s": solve_info["assemble_s"],
            "solve_s": solve_info["solve_s"],
        },
        solver_info=solve_info,
    )
