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

import dataclasses
import time
from collections.abc import Sequence

import numpy as np

from icecore.flow.basis import cached_basis, uses_basis
from icecore.flow.linear import solve_doublets
from icecore.flow.solution import FlowSolution, PanelSet
from icecore.geometry.aircraft import aircraft_mesh, unite
from icecore.geometry.mesh import PanelMesh
from icecore.geometry.wing import wing_mesh
from icecore.specs import AircraftSpec, FlowSpec, WingSpec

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
    reach = np.full(te.n_strips, length)
    if len(mesh.component_names) > 1:
        reach = np.minimum(reach, _reach_before_bodies(mesh, direction))
    far_start = te.start + reach[:, None] * direction
    far_end = te.end + reach[:, None] * direction
    # start -> downstream -> across -> back: counter-clockwise seen from above
    return np.ascontiguousarray(np.stack([te.start, far_start, far_end, te.end], axis=1))


def _reach_before_bodies(mesh: PanelMesh, direction: np.ndarray) -> np.ndarray:
    """How far (m) each wake strip runs before it would enter a body of the surface.

    A flat wake does not bend round the bodies behind it (a wing's wake through a
    nacelle's lip gave Cp of -240 there), so a strip stops where it meets one: rays from
    1/10, 1/2 and 9/10 of the way along its trailing-edge segment are cast downstream, and
    the strip ends a little (1 % of the hit distance, at most 5 cm) before the first
    panel a ray enters through (its outward normal facing the ray), ignoring the
    surface the strip leaves from (hits within 1 mm).
    """
    te = mesh.trailing_edge
    c = mesh.corners
    tris = np.concatenate([c[:, [0, 1, 2]], c[:, [0, 2, 3]]])
    out = np.full(te.n_strips, np.inf)
    across = np.array([0.1, 0.5, 0.9])
    for s in range(te.n_strips):
        origins = te.start[s][None, :] + across[:, None] * (te.end[s] - te.start[s])[None, :]
        hit = _first_entry(origins, direction, tris, skip=1e-3)
        if np.isfinite(hit):
            out[s] = hit - min(0.05, 0.01 * hit)
    return out


def _first_entry(origins: np.ndarray, d: np.ndarray, tris: np.ndarray, skip: float) -> float:
    """Smallest distance beyond ``skip`` at which rays from ``origins`` (k, 3) along the
    unit vector ``d`` enter a closed surface of triangles (T, 3, 3) (Moller-Trumbore)."""
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    e1, e2 = b - a, c - a
    entering = np.cross(e1, e2) @ d < 0.0  # the outward normal faces the ray
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, p)
    ok = entering & (np.abs(det) > 1e-300)
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    best = np.inf
    for o in origins:
        t_vec = o - a
        u = np.einsum("ij,ij->i", t_vec, p) * inv
        q = np.cross(t_vec, e1)
        v = (q @ d) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
        sel = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > skip)
        if sel.any():
            best = min(best, float(t[sel].min()))
    return best


def body_mesh(body: WingSpec | AircraftSpec | PanelMesh | Sequence) -> PanelMesh:
    """The panel mesh of a wing, an aircraft, a mesh, or a list of them united into one
    watertight surface (:func:`icecore.geometry.aircraft.unite`; list items are named by
    their component names, or ``body<k>``)."""
    if isinstance(body, PanelMesh):
        return body
    if isinstance(body, WingSpec):
        return wing_mesh(body)
    if isinstance(body, AircraftSpec):
        return aircraft_mesh(body)
    if isinstance(body, (list, tuple)) and body:
        named = []
        for k, item in enumerate(body):
            mesh = body_mesh(item)
            names = mesh.component_names
            if len(names) > 1:
                raise TypeError(
                    f"solve_flow list item {k} is already a multi-component surface: "
                    "give its components instead"
                )
            name = names[0] if names[0] not in (n for n, _ in named) else f"body{k}"
            named.append((name, mesh))
        ref = {
            key: named[0][1].info[key]
            for key in ("area", "mean_chord", "span", "moment_ref")
            if key in named[0][1].info
        }
        return unite(named, info=ref)
    raise TypeError(
        "solve_flow needs a WingSpec, an AircraftSpec, a PanelMesh or a list of them, "
        f"not {type(body).__name__}"
    )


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

    Returns
    -------
    FlowSolution
    """
    flow = flow or FlowSpec()
    if basis and uses_basis(body, flow):
        return _from_basis(body, flow)
    return _solve_one(body, flow)


def _from_basis(body, flow: FlowSpec) -> FlowSolution:
    base, built = cached_basis(body, flow)
    sol = base.solution(flow)
    changes = {}
    if built:  # this call paid for the basis: say so (mesh, assembly, solve of k columns)
        changes["timings"] = {**sol.timings, **base.timings}
    if isinstance(body, PanelMesh) and sol.mesh is not body:
        changes["mesh"] = body  # an equal mesh (same digest): hand back the caller's own
    return dataclasses.replace(sol, **changes) if changes else sol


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
