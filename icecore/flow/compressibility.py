"""Subsonic compressibility: the Prandtl-Glauert / Gothert transformation and Cp rules.

The linearised compressible perturbation potential of a free stream ``U`` along x obeys

    beta² phi_xx + phi_yy + phi_zz = 0,    beta = sqrt(1 - M²),

and with ``x' = x / beta`` it is Laplace's equation.  The *equivalent incompressible
problem* (Gothert's rule; Katz & Plotkin, *Low-Speed Aerodynamics*, 2nd ed., 2001, the
Prandtl-Glauert transformation of the small-disturbance equation; Anderson, *Modern
Compressible Flow*, 3rd ed., 2003, ch. 9) is:

* the body stretched along x by ``1 / beta`` about x = 0 (:func:`stretch_mesh`);
* the free stream ``(U cos a, 0, beta U sin a)`` (:func:`equivalent_flow`: the angle
  ``tan a' = beta tan a``), so that the thin-body normal-flow condition matches;
* then ``phi_c(x, y, z) = phi_i(x / beta, y, z) / beta``, and the perturbation velocities
  are ``u_c = u_i / beta²``, ``v_c = v_i / beta``, ``w_c = w_i / beta``, taken at the
  stretched point (:func:`map_velocity`).

x is the body x axis, which for small angles of attack is the stream direction (as
VSAERO does); the stretch so keeps the AOA-free flow basis (one basis per geometry and
Mach number).  Check: on a 2D flat plate the circulation is ``pi c U a / beta``, so
``CL = 2 pi a / beta``.

The thin-body matching drops the term ``u_i F_x`` of the exact wall condition, so at a
stagnation point (where ``u_i = -U``) the mapped flow does not stagnate: its x velocity is
``U (1 - 1 / beta²)`` (-0.14 U at M = 0.35).  The rule is a small-disturbance rule; next
to a blunt nose it is an approximation of its own order, documented in
``docs/compressibility.md`` with what it does to the near-nose velocity.

Pressure coefficient (``FlowSpec.cp_rule``):

* ``"prandtl_glauert"``: Gothert's form, ``Cp = Cp_i / beta²``, with ``Cp_i = 1 - |V_i|² /
  |Q_i|²`` the equivalent (stretched) body's incompressible Cp at the same panel;
* ``"karman_tsien"``: ``Cp = Cp0 / (beta + M² / (1 + beta) Cp0 / 2)``;
* ``"laitone"``: ``Cp = Cp0 / (beta + M² (1 + (gamma - 1) M² / 2) Cp0 / (2 beta))``,

where, as both rules are stated (Anderson, *Modern Compressible Flow*, ch. 9, "improved
compressibility corrections"), ``Cp0`` is the incompressible Cp of the *same* (physical,
unstretched) body at the same angle of attack: a second, M = 0 solution.  The rules
change the pressure only; the velocity field the pieces fly through is Gothert's in every
case.  :func:`critical_cp` is the isentropic sonic Cp*; a lowest Cp below it means the
flow is locally supersonic, outside every rule here (``solve_flow`` warns).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from icecore.geometry.mesh import PanelMesh, _frames, panel_geometry
from icecore.specs import FlowSpec

__all__ = [
    "GAMMA",
    "beta",
    "critical_cp",
    "equivalent_flow",
    "field_map",
    "gothert_cp",
    "karman_tsien_cp",
    "laitone_cp",
    "map_points",
    "map_velocity",
    "stretch_mesh",
]

#: Ratio of specific heats of air.
GAMMA = 1.4


def beta(mach: float) -> float:
    """The Prandtl-Glauert factor sqrt(1 - M²)."""
    return math.sqrt(1.0 - mach * mach)


def stretch_x(points: np.ndarray, factor: float) -> np.ndarray:
    """A copy of ``points`` (..., 3) with x multiplied by ``factor``."""
    out = np.array(points, dtype=np.float64, copy=True)
    out[..., 0] *= factor
    return out


def stretch_mesh(mesh: PanelMesh, factor: float) -> PanelMesh:
    """The mesh stretched along x by ``factor`` about x = 0 (vertices, trailing edge and
    every derived array recomputed; the topology, tags and ``info`` kept)."""
    vertices = stretch_x(mesh.vertices, factor)
    corners = np.ascontiguousarray(vertices[mesh.quads])
    centroids, normals, areas, sizes = panel_geometry(corners)
    te = mesh.trailing_edge
    if te is not None:
        te = dataclasses.replace(
            te,
            start=stretch_x(te.start, factor),
            end=stretch_x(te.end, factor),
            body_lines=tuple(
                dataclasses.replace(line, points=stretch_x(line.points, factor))
                for line in te.body_lines
            ),
            detours=tuple(
                dataclasses.replace(
                    d, start=stretch_x(d.start, factor), end=stretch_x(d.end, factor)
                )
                for d in te.detours
            ),
        )
    return dataclasses.replace(
        mesh,
        vertices=vertices,
        corners=corners,
        centroids=centroids,
        normals=normals,
        areas=areas,
        sizes=sizes,
        frames=_frames(corners, normals),
        trailing_edge=te,
        info=dict(mesh.info),
    )


def equivalent_flow(flow: FlowSpec) -> FlowSpec:
    """The equivalent incompressible flow: M = 0, free stream ``(U cos a, 0, beta U sin a)``
    (speed ``U sqrt(cos² a + beta² sin² a)``, angle ``atan(beta tan a)``), every other
    field as ``flow``'s."""
    b = beta(flow.mach)
    a = math.radians(flow.aoa_deg)
    qx, qz = flow.speed * math.cos(a), b * flow.speed * math.sin(a)
    return flow.replace(
        mach=0.0, speed=math.hypot(qx, qz), aoa_deg=math.degrees(math.atan2(qz, qx))
    )


def map_points(points: np.ndarray, mach: float) -> np.ndarray:
    """Physical points (n, 3) m -> the equivalent problem's (x / beta, y, z)."""
    return stretch_x(points, 1.0 / beta(mach))


def velocity_scale(mach: float) -> np.ndarray:
    """(1/beta², 1/beta, 1/beta): the factors on the equivalent perturbation velocity."""
    b = beta(mach)
    return np.array([1.0 / (b * b), 1.0 / b, 1.0 / b])


def map_velocity(v_eq: np.ndarray, q_eq: np.ndarray, flow: FlowSpec) -> np.ndarray:
    """Compressible total velocity (n, 3) m/s from the equivalent problem's total velocity
    ``v_eq`` (n, 3) with its free stream ``q_eq`` (3,): ``Q + S (v_eq - q_eq)``."""
    q = np.asarray(flow.freestream, dtype=np.float64)
    return q + velocity_scale(flow.mach) * (np.asarray(v_eq) - np.asarray(q_eq))


def field_map(flow: FlowSpec) -> np.ndarray:
    """The fast-field kernel's compressibility map (7,): ``(1/beta, 1/beta², 1/beta,
    1/beta, Qx, Qy, Qz)`` (:func:`icecore.flow.kernels.tables.fast_point_velocity`)."""
    b = beta(flow.mach)
    return np.ascontiguousarray(
        [1.0 / b, *velocity_scale(flow.mach), *flow.freestream], dtype=np.float64
    )


def critical_cp(mach: float, gamma: float = GAMMA) -> float:
    """Isentropic critical pressure coefficient Cp*: where the local Mach number is 1
    (Anderson, *Modern Compressible Flow*, ch. 9):
    ``Cp* = 2 / (gamma M²) [((2 + (gamma - 1) M²) / (gamma + 1))^(gamma / (gamma - 1)) - 1]``.
    -inf at M = 0."""
    if mach <= 0.0:
        return -math.inf
    m2 = mach * mach
    ratio = ((2.0 + (gamma - 1.0) * m2) / (gamma + 1.0)) ** (gamma / (gamma - 1.0))
    return 2.0 / (gamma * m2) * (ratio - 1.0)


def gothert_cp(cp_equivalent: np.ndarray, mach: float) -> np.ndarray:
    """Gothert's rule: Cp = Cp_i / beta², Cp_i of the stretched body."""
    b = beta(mach)
    return np.asarray(cp_equivalent) / (b * b)


def karman_tsien_cp(cp0: np.ndarray, mach: float) -> np.ndarray:
    """Karman-Tsien: Cp = Cp0 / (beta + M² / (1 + beta) Cp0 / 2), Cp0 of the same body in
    incompressible flow."""
    b = beta(mach)
    cp0 = np.asarray(cp0)
    return cp0 / (b + mach * mach / (1.0 + b) * cp0 / 2.0)


def laitone_cp(cp0: np.ndarray, mach: float, gamma: float = GAMMA) -> np.ndarray:
    """Laitone: Cp = Cp0 / (beta + M² (1 + (gamma - 1) M² / 2) Cp0 / (2 beta)), Cp0 of the
    same body in incompressible flow."""
    b = beta(mach)
    cp0 = np.asarray(cp0)
    m2 = mach * mach
    return cp0 / (b + m2 * (1.0 + 0.5 * (gamma - 1.0) * m2) * cp0 / (2.0 * b))
