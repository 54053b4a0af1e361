"""Trajectory figures: the paths of a batch of plates through the flow."""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go

from icecore.plots._common import (
    INLET_COLOR,
    OUTCOME_COLORS,
    OUTCOME_DASH,
    WING_COLOR,
    _add_wing_outline,
    _equal_axes,
    _equal_scene,
    _layout,
    _wing_mesh3d,
)


def _section_outline_xz(sol, y: float) -> tuple[np.ndarray, np.ndarray] | None:
    """x, z of the wing section (panel corners) at the strip nearest span station y."""
    info = sol.mesh.info
    if "strip_panels" not in info:
        return None
    strip_y = np.asarray(info["strip_y"], dtype=float)
    s = int(np.argmin(np.abs(strip_y - y)))
    idx = np.asarray(info["strip_panels"][s])
    pts = np.asarray(sol.mesh.corners)[
        idx, 0
    ]  # corner 0 of each panel: the strip's inboard section, in contour order
    pts = np.vstack([pts, pts[:1]])
    return pts[:, 0], pts[:, 2]


def trajectories_figure(
    sol, batch, view: str = "3d", max_paths: int = 50, *, plane_x: float | None = None
) -> go.Figure:
    """A sample of ice-piece trajectories around the wing (thesis figures 3.5-3.6).

    Parameters
    ----------
    sol : FlowSolution
        The flow the pieces flew through (the wing is drawn from its mesh).
    batch : BatchResult
        From ``simulate_batch(..., paths=True)``.
    view : {"3d", "xz", "yz"}
        3D view, side view (x downstream, z up; the wing section at the shed station) or
        front view (y spanwise, z up; the wing as a red line).
    max_paths : int
        Draw at most this many pieces (the first ones).
    plane_x : float, optional
        Draw the collection plane x = plane_x (m).

    Returns
    -------
    plotly.graph_objects.Figure
        One line per piece, coloured and dashed by outcome (:data:`OUTCOME_COLORS`, struck
        pieces dashed orange) with one legend entry per outcome, the wing, and a marker
        at each piece's end (a cross where it struck).
    """
    if view not in ("3d", "xz", "yz"):
        raise ValueError(f"view must be '3d', 'xz' or 'yz', got {view!r}")
    if getattr(batch, "paths", None) is None:
        raise ValueError("batch has no paths: run simulate_batch(..., paths=True)")
    names = list(batch.outcome_names)
    n = min(int(batch.n), int(max_paths))
    fig = go.Figure()
    start = batch.paths[0, 0, 1:4] if n else np.zeros(3)
    if view == "xz":  # the wing first, so that the paths and markers are drawn over it
        outline = _section_outline_xz(sol, float(start[1]))
        if outline is not None:
            fig.add_trace(
                go.Scatter(
                    x=outline[0],
                    y=outline[1],
                    mode="lines",
                    fill="toself",
                    fillcolor="rgba(214,39,40,0.25)",
                    line=dict(color=WING_COLOR, width=2),
                    name=f"wing section (y ≈ {start[1]:.3g} m)",
                    hoverinfo="name",
                    legendrank=10,
                )
            )
    elif view == "yz":
        _add_wing_outline(fig, sol)
    rank = {name: k + 1 for k, name in enumerate(OUTCOME_COLORS)}
    shown: set[str] = set()
    ends: dict[str, list[np.ndarray]] = {}
    for i in range(n):
        rows = batch.paths[i, : int(batch.path_length[i])]
        if rows.shape[0] == 0:
            continue
        name = str(names[i])
        color = OUTCOME_COLORS.get(name, "#444444")
        first = name not in shown
        shown.add(name)
        count = sum(1 for v in names[:n] if v == name)
        legend = f"{name} ({count})"
        line = dict(
            color=color, width=3 if view == "3d" else 1.8, dash=OUTCOME_DASH.get(name, "solid")
        )
        x, y, z = rows[:, 1], rows[:, 2], rows[:, 3]
        hover = f"piece {i}: {name}<extra></extra>"
        if view == "3d":
            fig.add_trace(
                go.Scatter3d(
                    x=x,
                    y=y,
                    z=z,
                    mode="lines",
                    line=line,
                    name=legend,
                    legendgroup=name,
                    showlegend=first,
                    hovertemplate=hover,
                    legendrank=rank.get(name, 9),
                )
            )
        else:
            h = x if view == "xz" else y
            fig.add_trace(
                go.Scatter(
                    x=h,
                    y=z,
                    mode="lines",
                    line=line,
                    name=legend,
                    legendgroup=name,
                    showlegend=first,
                    hovertemplate=hover,
                    opacity=0.8,
                    legendrank=rank.get(name, 9),
                )
            )
        ends.setdefault(name, []).append(rows[-1, 1:4])
    for name, pts in ends.items():
        p = np.asarray(pts)
        struck = name == "struck"
        marker = dict(
            color=OUTCOME_COLORS.get(name, "#444"),
            symbol="x" if struck else "circle",
            size=(6 if struck else 4) if view == "3d" else (10 if struck else 7),
            line=dict(width=0 if view == "3d" else 1, color="white"),
        )
        if view == "3d":
            fig.add_trace(
                go.Scatter3d(
                    x=p[:, 0],
                    y=p[:, 1],
                    z=p[:, 2],
                    mode="markers",
                    marker=marker,
                    legendgroup=name,
                    showlegend=False,
                    hoverinfo="skip",
                )
            )
        else:
            h = p[:, 0] if view == "xz" else p[:, 1]
            fig.add_trace(
                go.Scatter(
                    x=h,
                    y=p[:, 2],
                    mode="markers",
                    marker=marker,
                    legendgroup=name,
                    showlegend=False,
                    hoverinfo="skip",
                )
            )
    if view == "3d":
        fig.add_trace(_wing_mesh3d(sol, color="#9a9a9a", opacity=0.85))
        if plane_x is not None:
            yz = np.concatenate(
                [batch.paths[i, : int(batch.path_length[i]), 2:4] for i in range(n)]
                or [np.zeros((1, 2))]
            )
            y0, y1 = (
                min(yz[:, 0].min(), 0.0) - 0.5,
                max(yz[:, 0].max(), float(np.asarray(sol.mesh.vertices)[:, 1].max())) + 0.5,
            )
            z0, z1 = yz[:, 1].min() - 0.5, yz[:, 1].max() + 0.5
            fig.add_trace(
                go.Mesh3d(
                    x=[plane_x] * 4,
                    y=[y0, y1, y1, y0],
                    z=[z0, z0, z1, z1],
                    i=[0, 0],
                    j=[1, 2],
                    k=[2, 3],
                    color="#2ca02c",
                    opacity=0.12,
                    name=f"plane x = {plane_x:g} m",
                    hoverinfo="name",
                    showlegend=True,
                )
            )
        pts = [np.asarray(sol.mesh.vertices)] + [
            batch.paths[i, : int(batch.path_length[i]), 1:4] for i in range(n)
        ]
        scene = _equal_scene(np.concatenate(pts), min_frac=0.2)
        scene["camera"] = dict(eye=dict(x=-1.3, y=-1.5, z=0.9), up=dict(x=0, y=0, z=1))
        fig.update_layout(scene=scene)
        title = f"Trajectories of {n} pieces (3D)"
        _layout(fig, title, height=560)
        fig.update_layout(margin=dict(l=0, r=0, t=60, b=0))
        return fig
    if view == "xz":
        if plane_x is not None:
            fig.add_vline(
                x=plane_x,
                line=dict(color=INLET_COLOR, dash="dash", width=2),
                annotation_text=f"plane x = {plane_x:g} m",
                annotation_position="top left",
            )
        title, xt = f"Side view (XZ) of {n} trajectories", "x, downstream (m)"
    else:
        title, xt = f"Front view (YZ) of {n} trajectories", "y, spanwise (m)"
    _layout(fig, title, height=460)
    fig.update_xaxes(title=xt)
    fig.update_yaxes(title="z, up (m)")
    _equal_axes(fig)
    return fig
