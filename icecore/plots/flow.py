"""Wing and flow figures: the wing, section Cp, CL against AOA (thesis chapter 3)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import plotly.graph_objects as go

from icecore.plots._common import (
    SERIES_COLORS,
    _edge_trace,
    _equal_scene,
    _layout,
    _series_color,
    _wing_mesh3d,
)


def wing_figure(
    sol, color: str | np.ndarray | None = "cp", *, edges: bool = True, shed_point=None
) -> go.Figure:
    """3D view of the panel mesh, coloured by Cp (thesis figure 2.10 / 3.1).

    Parameters
    ----------
    sol : FlowSolution
        A solved flow (``color="cp"``) or anything with a ``.mesh`` (then pass ``color``
        None, a colour name or per-panel values).
    color : "cp", None, str or (n_panels,) array
        ``"cp"``: the pressure coefficient (diverging scale centred on 0, suction blue).
        None or a colour name: a plain surface.  An array: per-panel values.
    edges : bool
        Draw each panel's edges (the mesh itself).
    shed_point : (3,) array, optional
        Mark where the ice is shed (m).

    Returns
    -------
    plotly.graph_objects.Figure
        A ``Mesh3d`` trace (``intensitymode="cell"``, two triangles per panel), the panel
        edges as one ``Scatter3d`` and optionally the shed point; equal aspect (x, y, z
        in m).
    """
    mesh = sol.mesh
    fig = go.Figure()
    fig.add_trace(_wing_mesh3d(sol, color))
    if edges:
        fig.add_trace(_edge_trace(mesh.corners, "rgba(30,30,30,0.55)", 2, showlegend=False))
    if shed_point is not None:
        p = np.asarray(shed_point, dtype=float).ravel()
        fig.add_trace(
            go.Scatter3d(
                x=[p[0]],
                y=[p[1]],
                z=[p[2]],
                mode="markers",
                marker=dict(size=6, color="black", symbol="diamond"),
                name="shed point",
            )
        )
    title = f"Panel mesh, {mesh.n_panels} panels"
    if isinstance(color, str) and color == "cp":
        title += f", coloured by Cp (AOA {sol.flow.aoa_deg:g}°)"
    _layout(fig, title, height=520)
    scene = _equal_scene(np.asarray(mesh.vertices), min_frac=0.15)
    scene["camera"] = dict(
        eye=dict(x=-0.62, y=-0.8, z=0.62),
        up=dict(x=0, y=0, z=1),
        center=dict(x=0.0, y=0.0, z=-0.08),
    )
    fig.update_layout(scene=scene, margin=dict(l=0, r=0, t=60, b=0))
    return fig


def section_cp_figure(sol, stations: Sequence[float]) -> go.Figure:
    """Chordwise Cp at span stations, Cp axis reversed (suction up), thesis figure 3.2.

    Parameters
    ----------
    sol : FlowSolution
        A solved wing (``sol.section_cp`` needs a wing mesh).
    stations : list of float
        Span stations y, m; each is drawn from the panel strip nearest to it (the legend
        gives that strip's centre).

    Returns
    -------
    plotly.graph_objects.Figure
        One line per station, x/c against Cp, each a closed loop from the trailing edge
        over the upper surface to the leading edge and back under the lower surface.
    """
    fig = go.Figure()
    strip_y = np.asarray(sol.mesh.info.get("strip_y", []), dtype=float)
    seen = set()
    for k, y in enumerate(stations):
        xc, cp = sol.section_cp(float(y))
        s = int(np.argmin(np.abs(strip_y - y))) if strip_y.size else k
        if s in seen:
            continue
        seen.add(s)
        label = f"y = {strip_y[s]:.3g} m" if strip_y.size else f"y = {y:.3g} m"
        fig.add_trace(
            go.Scatter(
                x=np.append(xc, xc[:1]),
                y=np.append(cp, cp[:1]),
                mode="lines+markers",
                name=label,
                line=dict(color=_series_color(len(seen) - 1), width=2),
                marker=dict(size=6),
                hovertemplate="x/c %{x:.3f}<br>Cp %{y:.3f}<extra>" + label + "</extra>",
            )
        )
    _layout(fig, f"Chordwise pressure coefficient (AOA {sol.flow.aoa_deg:g}°)", height=450)
    fig.update_xaxes(title="x/c (chord fraction from the leading edge)", range=[-0.03, 1.03])
    fig.update_yaxes(
        title="Cp (negative up)", autorange="reversed", zeroline=True, zerolinecolor="#999"
    )
    return fig


def cl_alpha_figure(alphas_deg: Sequence[float], cls: Sequence[float], reference=None) -> go.Figure:
    """Lift coefficient against angle of attack.

    Parameters
    ----------
    alphas_deg, cls : sequences of float
        Angles of attack (deg) and the panel method's CL at each.
    reference : optional
        ``(alphas_deg, cls)`` drawn dashed as "reference", or a mapping
        ``label -> (alphas_deg, cls)`` for several.

    Returns
    -------
    plotly.graph_objects.Figure
        The panel-method curve (markers and line, its least-squares slope per radian in
        the legend) and the references.
    """
    a = np.asarray(alphas_deg, dtype=float)
    c = np.asarray(cls, dtype=float)
    if a.shape != c.shape:
        raise ValueError(f"alphas_deg and cls differ in length ({a.size} and {c.size})")
    fig = go.Figure()
    refs: dict[str, Any] = {}
    if reference is not None:
        refs = dict(reference) if isinstance(reference, Mapping) else {"reference": reference}
    for k, (name, (ra, rc)) in enumerate(refs.items()):
        ra, rc = np.asarray(ra, float), np.asarray(rc, float)
        if ra.size >= 2 and np.ptp(ra) > 0:
            name += f" ({np.polyfit(np.radians(ra), rc, 1)[0]:.3f} /rad)"
        fig.add_trace(
            go.Scatter(
                x=ra,
                y=rc,
                mode="lines",
                name=name,
                line=dict(color=_series_color(k + 2), width=7, dash="dot"),
                opacity=0.55,
            )
        )
    label = "panel method"
    if a.size >= 2 and np.ptp(a) > 0:
        slope = np.polyfit(np.radians(a), c, 1)[0]
        label += f" (dCL/dα = {slope:.3f} /rad)"
    fig.add_trace(
        go.Scatter(
            x=a,
            y=c,
            mode="lines+markers",
            name=label,
            line=dict(color=SERIES_COLORS[0], width=2.5),
            marker=dict(size=8),
        )
    )
    _layout(fig, "Lift curve", height=420)
    fig.update_layout(legend=dict(orientation="v", x=0.01, y=0.99, xanchor="left", yanchor="top"))
    fig.update_xaxes(title="angle of attack α (deg)", zeroline=True, zerolinecolor="#999")
    fig.update_yaxes(title="CL", zeroline=True, zerolinecolor="#999")
    return fig
