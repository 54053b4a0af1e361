"""The panel problem's geometry: the body's mesh and its flat Kutta wake.

:func:`body_mesh` meshes whatever :func:`icecore.flow.solver.solve_flow` is given (a wing,
an aircraft, a mesh or a list of them); :func:`wake_panels` sheds the flat wake from its
trailing edges.  Both the per-flow solve and the flow basis (:mod:`icecore.flow.basis`)
build their linear system on them (re-exported by :mod:`icecore.flow.solver`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from icecore.geometry.aircraft import aircraft_mesh, unite
from icecore.geometry.detour import ACROSS, strip_hits
from icecore.geometry.mesh import PanelMesh
from icecore.geometry.wing import wing_mesh
from icecore.specs import AircraftSpec, FlowSpec, WingSpec

__all__ = ["body_mesh", "wake_panels"]


def wake_panels(mesh: PanelMesh, flow: FlowSpec) -> np.ndarray:
    """Corners (S, 4, 3) of the flat wake panels shed from the mesh's trailing edge.

    Each panel runs from its trailing-edge segment ``wake_length`` spans downstream, along
    +x (``wake_direction="chord"``) or along the free stream (``"freestream"``), ordered so
    its normal points to the upper side; a strip with a detour
    (:mod:`icecore.geometry.detour`) follows its path first, then runs on straight.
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
    detours = {d.strip: d for d in te.detours}
    if len(mesh.component_names) > 1:
        reach = np.minimum(reach, _reach_before_bodies(mesh, direction, detours))
    far_start = te.start + reach[:, None] * direction
    far_end = te.end + reach[:, None] * direction
    first_start, first_end = far_start.copy(), far_end.copy()
    for s, d in detours.items():
        first_start[s], first_end[s] = d.start[1], d.end[1]
    # start -> downstream -> across -> back: counter-clockwise seen from above
    panels = [np.stack([te.start, first_start, first_end, te.end], axis=1)]
    for line in te.body_lines:
        panels.append(_body_line_panels(line, te, reach[line.strip], direction))
    for d in te.detours:
        # the path's further steps, then on straight to where the strip's wake ends
        a = np.concatenate(
            [
                d.start[1:],
                (d.start[-1] + _leg(d.start, reach[d.strip], direction) * direction)[None],
            ]
        )
        b = np.concatenate(
            [d.end[1:], (d.end[-1] + _leg(d.end, reach[d.strip], direction) * direction)[None]]
        )
        panels.append(np.stack([a[:-1], a[1:], b[1:], b[:-1]], axis=1))
    return np.ascontiguousarray(np.concatenate(panels))


def _leg(path: np.ndarray, reach: float, direction: np.ndarray) -> float:
    """How far a detour's wake runs on straight beyond its path, so that it ends
    ``reach`` downstream of its trailing edge."""
    return max(reach - float((path[-1] - path[0]) @ direction), 0.0)


def _body_line_panels(line, te, reach: float, direction: np.ndarray) -> np.ndarray:
    """The wake between a strip's own wake and the body line its junction sheds along
    (:mod:`icecore.geometry.bodywake`): (K, 4, 3), one panel between each pair of the
    line's points, in the strip's wake plane, then one from the line's last point to the
    end of the strip's wake.

    Each panel spans from the line point to the strip's wake edge at the same x (the
    line through the junction along +x), ordered as the strip's own panel so its normal
    points the same way."""
    p = line.points
    junction = te.start[line.strip] if line.at_start else te.end[line.strip]
    edge = junction[None, :] + np.outer(p[:, 0] - junction[0], (1.0, 0.0, 0.0))
    far_x = junction[0] + reach * direction[0]  # where the strip's own wake ends
    inner = np.concatenate([p, (p[-1] + (far_x - p[-1, 0]) / direction[0] * direction)[None]])
    outer = np.concatenate([edge, (junction + reach * direction)[None]])
    # the strip's own panel is (start, downstream, downstream, end): the line takes the
    # start's place when the junction is the start, the end's otherwise
    a, b = (inner, outer) if line.at_start else (outer, inner)
    return np.stack([a[:-1], a[1:], b[1:], b[:-1]], axis=1)


def _reach_before_bodies(mesh: PanelMesh, direction: np.ndarray, detours: dict) -> np.ndarray:
    """How far (m) each wake strip runs before it would enter a body of the surface.

    A strip stops where it meets a body it does not bend round
    (:mod:`icecore.geometry.detour`): rays from 1/10, 1/2 and 9/10 of the way along its
    trailing-edge segment (a detour's, from the end of its path) are cast downstream, and
    the strip ends a little (1 % of the hit distance, at most 5 cm) before the first
    panel a ray enters through (its outward normal facing the ray), ignoring the
    surface the strip leaves from (hits within 1 mm).
    """
    te = mesh.trailing_edge

    def origins_of(s):
        a, b = (
            (detours[s].start[-1], detours[s].end[-1]) if s in detours else (te.start[s], te.end[s])
        )
        return a + ACROSS[:, None] * (b - a)

    out = np.full(te.n_strips, np.inf)
    for s, (hit, _) in enumerate(strip_hits(mesh, direction, origins_of)):
        if np.isfinite(hit):
            if s in detours:
                hit += float((detours[s].start[-1] - detours[s].start[0]) @ direction)
            out[s] = hit - min(0.05, 0.01 * hit)
    return out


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
