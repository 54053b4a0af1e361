"""Plotly figure builders shared by the Streamlit app, the CLI and the report writer.

Every builder takes icecore objects (a :class:`~icecore.flow.solution.FlowSolution`, a
:class:`~icecore.particle.trajectory.BatchResult`, a
:class:`~icecore.montecarlo.runner.StudyResult`, arrays, statistics tables) and returns a
``plotly.graph_objects.Figure``; none of them runs a flow solve or a trajectory.  Figures
follow the thesis's chapter 3 (figure numbers in each docstring) and the same rules:

* axes are titled with their units (SI, angles in degrees);
* footprint plots use y across and z up at equal scale, with the wing drawn red at the
  plane (as the thesis draws it) and an engine inlet as a circle;
* outcomes always have the same colours (:data:`OUTCOME_COLORS`): crossed blue, struck
  orange (dashed paths), time-out grey, diverged purple, ingested (by an engine) green;
* series (several N, several AOA) cycle through :data:`SERIES_COLORS`, which holds no red.

:func:`save_figure` writes HTML (plotly.js shared once per folder) and, where the
``kaleido`` exporter works, PNG.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import plotly.graph_objects as go

__all__ = [
    "OUTCOME_COLORS",
    "SERIES_COLORS",
    "WING_COLOR",
    "INLET_COLOR",
    "wing_figure",
    "section_cp_figure",
    "cl_alpha_figure",
    "aircraft_cp_figure",
    "component_loads_figure",
    "impact_figure",
    "trajectories_figure",
    "footprint_figure",
    "density_figure",
    "pdf_figure",
    "ecdf_figure",
    "convergence_figure",
    "figure_html",
    "save_figure",
    "SavedFigures",
    "png_exporter",
    "PNG_START_S",
    "PNG_FIGURE_S",
]

#: Colour of each outcome, everywhere.
OUTCOME_COLORS = {
    "crossed": "#1f77b4",
    "struck": "#ff7f0e",
    "timeout": "#7f7f7f",
    "diverged": "#9467bd",
    "ingested": "#2ca02c",
}
#: Line style of each outcome's trajectories.
OUTCOME_DASH = {
    "crossed": "solid",
    "struck": "dash",
    "timeout": "dot",
    "diverged": "dashdot",
    "ingested": "longdash",
}
#: Series colours (no red: red is the wing).
SERIES_COLORS = [
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#17becf",
    "#bcbd22",
    "#7f7f7f",
]
#: The wing on footprint plots and its outline elsewhere (red, as in the thesis).
WING_COLOR = "#d62728"
#: The engine inlet disc.
INLET_COLOR = "#2ca02c"
FIT_COLOR = "#222222"

_FONT = dict(size=14)
_TEMPLATE = "plotly_white"


# --------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------
def _layout(fig: go.Figure, title: str, height: int = 500, **kwargs: Any) -> go.Figure:
    fig.update_layout(
        template=_TEMPLATE,
        title=dict(text=title, x=0.0, xanchor="left", font=dict(size=16)),
        font=_FONT,
        height=height,
        margin=dict(l=70, r=30, t=70, b=60),
        legend=dict(bgcolor="rgba(255,255,255,0.85)", bordercolor="#cccccc", borderwidth=1),
        **kwargs,
    )
    return fig


def _series_color(k: int) -> str:
    return SERIES_COLORS[k % len(SERIES_COLORS)]


def _mesh_triangles(mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Vertices (V, 3) and triangle index arrays i, j, k (two per quad, in panel order)."""
    q = np.asarray(mesh.quads)
    i = np.concatenate([q[:, 0], q[:, 0]])
    j = np.concatenate([q[:, 1], q[:, 2]])
    k = np.concatenate([q[:, 2], q[:, 3]])
    # interleave so that triangle 2p and 2p + 1 belong to panel p
    order = np.argsort(
        np.concatenate([np.arange(q.shape[0]) * 2, np.arange(q.shape[0]) * 2 + 1]), kind="stable"
    )
    return np.asarray(mesh.vertices), i[order], j[order], k[order]


def _edge_trace(corners: np.ndarray, color: str, width: float, **kw) -> go.Scatter3d:
    """The panels' edges (corners (N, 4, 3)) as one line trace named "panels"."""
    xs, ys, zs = _edge_lines(corners)
    return go.Scatter3d(
        x=xs,
        y=ys,
        z=zs,
        mode="lines",
        line=dict(color=color, width=width),
        name="panels",
        hoverinfo="skip",
        **kw,
    )


def _edge_lines(corners: np.ndarray) -> tuple[list, list, list]:
    """x, y, z lists (None-separated) tracing every panel's edges once per panel."""
    xs: list = []
    ys: list = []
    zs: list = []
    for quad in np.asarray(corners):
        loop = np.vstack([quad, quad[:1]])
        xs.extend(loop[:, 0].tolist() + [None])
        ys.extend(loop[:, 1].tolist() + [None])
        zs.extend(loop[:, 2].tolist() + [None])
    return xs, ys, zs


def _wing_mesh3d(
    sol, color: str | np.ndarray | None = "cp", opacity: float = 1.0, name: str = "wing"
) -> go.Mesh3d:
    vertices, i, j, k = _mesh_triangles(sol.mesh)
    common = dict(
        x=vertices[:, 0],
        y=vertices[:, 1],
        z=vertices[:, 2],
        i=i,
        j=j,
        k=k,
        name=name,
        flatshading=True,
        opacity=opacity,
        lighting=dict(ambient=0.6, diffuse=0.6, specular=0.1),
    )
    values = None
    title = "Cp"
    if isinstance(color, str) and color == "cp":
        values = np.asarray(sol.cp)
    elif color is not None and not isinstance(color, str):
        values = np.asarray(color, dtype=np.float64).ravel()
        title = ""
        if values.size != sol.mesh.n_panels:
            raise ValueError(
                f"color has {values.size} values; the mesh has {sol.mesh.n_panels} panels"
            )
    if values is None:
        return go.Mesh3d(
            color=color if isinstance(color, str) and color != "cp" else "#b0b0b0",
            hoverinfo="skip",
            **common,
        )
    cell = np.repeat(values, 2)
    span = float(np.max(np.abs(values))) if values.size else 1.0
    return go.Mesh3d(
        intensity=cell,
        intensitymode="cell",
        colorscale="RdBu_r",
        cmin=-span,
        cmax=span,
        colorbar=dict(title=dict(text=title), len=0.75),
        hovertemplate=f"{title} %{{intensity:.3f}}<extra></extra>",
        **common,
    )


def _equal_scene(points: np.ndarray, pad: float = 0.04, min_frac: float = 0.25) -> dict:
    """Scene axes at one scale (m) around ``points`` (n, 3): explicit ranges, each at least
    ``min_frac`` of the largest (a flat wing still gets a box to sit in), and an aspect ratio
    proportional to them with the largest axis 1 (Plotly's "data" mode normalises
    differently and puts the camera inside a 5:1 wing's box)."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    p = p[np.all(np.isfinite(p), axis=1)]
    lo, hi = p.min(axis=0), p.max(axis=0)
    size = hi - lo
    big = float(size.max()) if size.size and size.max() > 0 else 1.0
    want = np.maximum(size, min_frac * big) * (1.0 + 2.0 * pad)
    mid = 0.5 * (lo + hi)
    ranges = [[float(m - 0.5 * w), float(m + 0.5 * w)] for m, w in zip(mid, want)]
    ratio = want / want.max()
    return dict(
        aspectmode="manual",
        aspectratio=dict(x=float(ratio[0]), y=float(ratio[1]), z=float(ratio[2])),
        xaxis=dict(range=ranges[0], title=dict(text="x, downstream (m)")),
        yaxis=dict(range=ranges[1], title=dict(text="y, spanwise (m)")),
        zaxis=dict(range=ranges[2], title=dict(text="z, up (m)")),
    )


def _wing_spec_of(obj: Any):
    """A WingSpec from a WingSpec, a FlowSolution, a StudyResult or a StudySpec (or None)."""
    from icecore.specs import StudySpec, WingSpec

    if obj is None or obj is False:
        return None
    if isinstance(obj, WingSpec):
        return obj
    if isinstance(obj, StudySpec):
        # an aircraft study has no one wing to outline (its default wing is not flown)
        return obj.wing if obj.aircraft is None else None
    for attr in ("wing", "spec"):
        inner = getattr(obj, attr, None)
        if isinstance(inner, WingSpec):
            return inner
        if isinstance(inner, StudySpec):
            return inner.wing if inner.aircraft is None else None
    return None


def _wing_plane_outline(wing: Any) -> tuple[np.ndarray, np.ndarray] | None:
    """(y, z) of the wing seen along x: the leading-edge line from root (or left tip) to tip."""
    spec = _wing_spec_of(wing)
    if spec is not None:
        y = np.array([-spec.span if spec.mirror else 0.0, 0.0, spec.span])
        z = np.abs(y) * math.tan(math.radians(spec.dihedral_deg))
        return y, z
    mesh = getattr(wing, "mesh", None)
    if mesh is not None:
        v = np.asarray(mesh.vertices)
        return np.array([v[:, 1].min(), v[:, 1].max()]), np.zeros(2)
    return None


def _add_wing_outline(fig: go.Figure, wing: Any, row=None, col=None) -> None:
    outline = _wing_plane_outline(wing)
    if outline is None:
        return
    y, z = outline
    fig.add_trace(
        go.Scatter(
            x=y,
            y=z,
            mode="lines",
            line=dict(color=WING_COLOR, width=5),
            name=f"wing (y {y.min():g} to {y.max():g} m)",
            hoverinfo="name",
        ),
        row=row,
        col=col,
    )


def _add_inlet(fig: go.Figure, disc: tuple[float, float, float], label: str) -> None:
    cy, cz, r = disc
    th = np.linspace(0.0, 2.0 * np.pi, 121)
    fig.add_trace(
        go.Scatter(
            x=cy + r * np.cos(th),
            y=cz + r * np.sin(th),
            mode="lines",
            fill="toself",
            fillcolor="rgba(44,160,44,0.12)",
            line=dict(color=INLET_COLOR, width=3),
            name=label,
            hoverinfo="name",
        )
    )


def _equal_axes(fig: go.Figure) -> None:
    fig.update_yaxes(scaleanchor="x", scaleratio=1.0)


def _results_mapping(results: Any) -> dict[str, Any]:
    if isinstance(results, Mapping):
        return dict(results)
    return {"": results}


def _footprints(result: Any) -> pd.DataFrame:
    f = getattr(result, "footprints", result)
    if not isinstance(f, pd.DataFrame):
        raise TypeError(
            f"expected a StudyResult (or its footprints DataFrame), got {type(result).__name__}"
        )
    return f


def _counts(f: pd.DataFrame) -> dict[str, int]:
    vc = f["outcome"].astype(str).value_counts()
    return {k: int(vc.get(k, 0)) for k in OUTCOME_COLORS}


def _plane_x(results: Mapping[str, Any]) -> float | None:
    xs = {float(r.spec.plane_x) for r in results.values() if getattr(r, "spec", None) is not None}
    return xs.pop() if len(xs) == 1 else None


# --------------------------------------------------------------------------------------
# wing and flow
# --------------------------------------------------------------------------------------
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
    fig.update_layout(legend=dict(x=0.01, y=0.99, xanchor="left", yanchor="top"))
    fig.update_xaxes(title="angle of attack α (deg)", zeroline=True, zerolinecolor="#999")
    fig.update_yaxes(title="CL", zeroline=True, zerolinecolor="#999")
    return fig


# --------------------------------------------------------------------------------------
# trajectories
# --------------------------------------------------------------------------------------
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


# --------------------------------------------------------------------------------------
# footprints
# --------------------------------------------------------------------------------------
def footprint_figure(results, wing=None, inlet=None) -> go.Figure:
    """Footprints on the collection plane (thesis figures 3.8-3.9, 3.20-3.21).

    Parameters
    ----------
    results : StudyResult or mapping label -> StudyResult
        One study, or several overlaid (an AOA or sweep series).
    wing : WingSpec, FlowSolution, None or False
        Wing drawn at the plane as a red line (its y extent at the leading-edge height).
        None: the wing of the (first) study's spec; False: no wing.
    inlet : InletSpec, (y, z, radius), mapping, None or False
        Engine inlet drawn as a circle; for a single study the legend gives the
        ingestion probability with its 95 % Wilson interval.  None: the study spec's inlet
        (if any); False: none.

    Returns
    -------
    plotly.graph_objects.Figure
        One marker trace per study (crossed pieces only, y across, z up, equal scale), the
        wing and the inlet.  The title counts the pieces that crossed and struck.
    """
    res = _results_mapping(results)
    if not res:
        raise ValueError("footprint_figure needs at least one study")
    first = next(iter(res.values()))
    if wing is None:
        wing = _wing_spec_of(first)
    if inlet is None:
        inlet = getattr(getattr(first, "spec", None), "inlet", None)
    fig = go.Figure()
    _add_wing_outline(fig, wing)
    single = len(res) == 1
    totals = {k: 0 for k in OUTCOME_COLORS}
    n_all = 0
    for k, (label, r) in enumerate(res.items()):
        f = _footprints(r)
        counts = _counts(f)
        for key in totals:
            totals[key] += counts[key]
        n_all += len(f)
        c = f[f["outcome"].astype(str) == "crossed"]
        color = OUTCOME_COLORS["crossed"] if single else _series_color(k)
        name = f"{label + ': ' if label else ''}crossed ({len(c)} of {len(f)})"
        fig.add_trace(
            go.Scatter(
                x=c["y"].to_numpy(),
                y=c["z"].to_numpy(),
                mode="markers",
                name=name,
                marker=dict(
                    color=color,
                    size=7 if len(c) < 2000 else 4,
                    opacity=0.75,
                    line=dict(color="white", width=0.5),
                ),
                customdata=c["piece"].to_numpy() if "piece" in c else None,
                hovertemplate="piece %{customdata}<br>y %{x:.3f} m<br>z %{y:.3f} m<extra>"
                + (label or "crossed")
                + "</extra>",
            )
        )
    from icecore.stats import inlet_disc

    disc = None if inlet is None or inlet is False else inlet_disc(inlet)
    if disc is not None:
        label = f"inlet (r = {disc[2]:g} m)"
        if single:
            from icecore.stats import ingestion_probability

            f = _footprints(first)
            hit = (f["outcome"].astype(str) == "crossed").to_numpy()
            y = np.where(hit, f["y"].to_numpy(), np.nan)
            z = np.where(hit, f["z"].to_numpy(), np.nan)
            if y.size:
                ing = ingestion_probability(y, z, *disc)
                label += f": P = {100 * ing.p:.1f} % [{100 * ing.low:.1f}, {100 * ing.high:.1f}]"
        _add_inlet(fig, disc, label)
    px = _plane_x(res)
    where = f" at x = {px:g} m" if px is not None else ""
    if single:
        title = f"Footprint{where}: {totals['crossed']} of {n_all} pieces crossed"
        others = [f"{v} {k}" for k, v in totals.items() if k != "crossed" and v]
        if others:
            title += " (" + ", ".join(o.replace("struck", "struck the wing") for o in others) + ")"
    else:
        title = f"Footprints{where}, {len(res)} studies"
    _layout(fig, title, height=560)
    fig.update_xaxes(title="Y, spanwise (m)", zeroline=False)
    fig.update_yaxes(title="Z, vertical (m)", zeroline=True, zerolinecolor="#bbbbbb")
    _equal_axes(fig)
    return fig


def density_figure(
    y, z, kind: str = "heatmap", *, wing=None, grid_shape: tuple[int, int] = (80, 80)
) -> go.Figure:
    """The footprint density P(Y, Z) by a 2D Gaussian KDE (thesis figure 3.11).

    Parameters
    ----------
    y, z : array_like
        Crossing coordinates, m; NaN entries (pieces that did not cross) are dropped.
    kind : {"heatmap", "surface"}
        A heat map (y across, z up, equal scale) or a 3D surface.
    wing : WingSpec or FlowSolution, optional
        Draw the wing at the plane on the heat map.
    grid_shape : (int, int)
        KDE grid points along y and z (:func:`icecore.stats.kde_2d`).

    Returns
    -------
    plotly.graph_objects.Figure
        A ``Heatmap`` or ``Surface`` trace of the density in 1/m².

    Raises
    ------
    ValueError
        Fewer than 3 crossings, or crossings on a line.
    """
    from icecore.stats import kde_2d

    if kind not in ("heatmap", "surface"):
        raise ValueError(f"kind must be 'heatmap' or 'surface', got {kind!r}")
    yy = np.asarray(y, dtype=float).ravel()
    zz = np.asarray(z, dtype=float).ravel()
    ok = np.isfinite(yy) & np.isfinite(zz)
    Y, Z, D = kde_2d(yy[ok], zz[ok], grid_shape=grid_shape)
    title = f"Density P(Y, Z) of {int(ok.sum())} crossings"
    cbar = dict(title=dict(text="P(Y, Z)<br>(1/m²)"), len=0.8)
    if kind == "heatmap":
        fig = go.Figure(
            go.Heatmap(
                x=Y[0],
                y=Z[:, 0],
                z=D,
                colorscale="Viridis",
                colorbar=cbar,
                hovertemplate="y %{x:.2f} m<br>z %{y:.2f} m<br>P %{z:.3f} /m²<extra></extra>",
            )
        )
        if wing is not None:
            _add_wing_outline(fig, wing)
        _layout(fig, title, height=520)
        fig.update_xaxes(title="Y, spanwise (m)")
        fig.update_yaxes(title="Z, vertical (m)")
        fig.update_layout(legend=dict(x=0.01, y=0.99))
        _equal_axes(fig)
        # shrink the plot area rather than pad the ranges: no blank bands around the map
        outline = _wing_plane_outline(wing) if wing is not None else None
        y_lo, y_hi = float(Y.min()), float(Y.max())
        if outline is not None:
            y_lo, y_hi = min(y_lo, float(outline[0].min())), max(y_hi, float(outline[0].max()))
        fig.update_xaxes(constrain="domain", range=[y_lo, y_hi])
        fig.update_yaxes(constrain="domain", range=[float(Z.min()), float(Z.max())])
        return fig
    fig = go.Figure(
        go.Surface(
            x=Y,
            y=Z,
            z=D,
            colorscale="Viridis",
            colorbar=cbar,
            hovertemplate="y %{x:.2f} m<br>z %{y:.2f} m<br>P %{z:.3f} /m²<extra></extra>",
        )
    )
    _layout(fig, title, height=520)
    axis = dict(nticks=6, tickfont=dict(size=12, color="#333"))
    fig.update_layout(
        scene=dict(
            xaxis=dict(title=dict(text="Y (m)"), **axis),
            yaxis=dict(title=dict(text="Z (m)"), **axis),
            zaxis=dict(title=dict(text="P (1/m²)"), **axis),
            aspectmode="manual",
            aspectratio=dict(x=1.0, y=1.0, z=0.6),
            camera=dict(eye=dict(x=-1.35, y=-1.55, z=0.9), center=dict(x=0, y=0, z=-0.12)),
        ),
        margin=dict(l=0, r=0, t=60, b=0),
    )
    return fig


# --------------------------------------------------------------------------------------
# statistics
# --------------------------------------------------------------------------------------
def _as_samples(samples: Any) -> dict[str, np.ndarray]:
    from icecore.stats import finite_values

    if isinstance(samples, Mapping):
        return {str(k): finite_values(v) for k, v in samples.items()}
    return {"": finite_values(samples)}


def pdf_figure(
    samples, axis: str = "y", fit: bool = True, *, bandwidth: str | float = "matlab"
) -> go.Figure:
    """P(Y) or P(Z): a KDE per sample and the fit of the largest (thesis figures 3.12, 3.16).

    Parameters
    ----------
    samples : mapping label -> array_like, or one array_like
        Crossing coordinates, m (NaN entries are dropped), e.g. ``{"N = 50": y[:50],
        "N = 500": y}`` or one study per AOA.
    axis : {"y", "z"}
        Which coordinate: Y gets a normal fit, Z the thesis's split binormal (function 1
        below z = 0, function 2 above).
    fit : bool
        Draw the fit of the largest sample (dashed black).
    bandwidth : {"matlab", "scott", "silverman"} or float
        KDE bandwidth (:func:`icecore.stats.kde_1d`); "matlab" is ``ksdensity``'s rule,
        which the thesis used.

    Returns
    -------
    plotly.graph_objects.Figure
        One KDE line per sample with at least 2 distinct values (the legend gives n),
        plus the fit.  A sample that is too small is listed in a note instead.
    """
    from icecore.stats import fit_binormal, fit_normal, kde_1d

    if axis not in ("y", "z"):
        raise ValueError(f"axis must be 'y' or 'z', got {axis!r}")
    data = _as_samples(samples)
    fig = go.Figure()
    skipped = []
    for k, (label, x) in enumerate(data.items()):
        if x.size < 2 or np.ptp(x) == 0:
            skipped.append(label or "sample")
            continue
        g, d = kde_1d(x, bandwidth=bandwidth)
        name = f"{label} (n = {x.size})" if label else f"KDE (n = {x.size})"
        fig.add_trace(
            go.Scatter(
                x=g, y=d, mode="lines", name=name, line=dict(color=_series_color(k), width=2.5)
            )
        )
    usable = {k: v for k, v in data.items() if v.size >= 2 and np.ptp(v) > 0}
    if fit and usable:
        label, x = max(usable.items(), key=lambda kv: kv[1].size)
        lo, hi = float(x.min()), float(x.max())
        pad = 0.25 * (hi - lo)
        g = np.linspace(lo - pad, hi + pad, 400)
        who = f" to {label}" if label and len(usable) > 1 else ""
        try:
            if axis == "y":
                f = fit_normal(x)
                fig.add_trace(
                    go.Scatter(
                        x=g,
                        y=f.pdf(g),
                        mode="lines",
                        line=dict(color=FIT_COLOR, width=2, dash="dash"),
                        name=f"normal fit{who}: μ = {f.mean:.3f} m, σ = {f.std:.3f} m",
                    )
                )
            else:
                f = fit_binormal(x)
                parts = []
                for nm, comp, w in (("f1", f.function1, f.weight1), ("f2", f.function2, f.weight2)):
                    if comp is not None:
                        parts.append(f"{nm}: μ = {comp.mean:.2f}, σ = {comp.std:.2f} (w {w:.2f})")
                fig.add_trace(
                    go.Scatter(
                        x=g,
                        y=f.pdf(g),
                        mode="lines",
                        line=dict(color=FIT_COLOR, width=2, dash="dash"),
                        name=f"binormal fit{who}<br>" + "<br>".join(parts),
                    )
                )
        except ValueError as exc:
            skipped.append(f"fit: {exc}")
    coord = axis.upper()
    _layout(
        fig,
        f"P({coord})"
        + (", KDE and " + ("normal" if axis == "y" else "binormal") + " fit" if fit else ", KDE"),
        height=460,
    )
    fig.update_xaxes(title=f"{coord}, {'spanwise' if axis == 'y' else 'vertical'} (m)")
    fig.update_xaxes(nticks=10)
    fig.update_yaxes(title="probability density (1/m)", rangemode="tozero")
    if skipped:
        fig.add_annotation(
            text="too few crossings: " + ", ".join(skipped),
            xref="paper",
            yref="paper",
            x=0,
            y=1.02,
            showarrow=False,
            xanchor="left",
            yanchor="bottom",
            font=dict(size=12, color="#a33"),
        )
    return fig


def _ks_lines(ks_result: Any) -> list[str]:
    if ks_result is None:
        return []
    items = ks_result.items() if isinstance(ks_result, Mapping) else [("", ks_result)]
    lines = []
    for label, r in items:
        name = str(label).replace("function", "function ") if label else "KS"
        if r is None:
            lines.append(f"{name}: no test (too few samples)")
            continue
        verdict = "passed" if r.passed else "rejected"
        sign = "<" if r.passed else "≥"
        lines.append(
            f"{name}: D = {r.statistic:.4f} {sign} d<sub>0.05</sub> = {r.critical:.4f} (n = {r.n}, {verdict})"
        )
    return lines


def ecdf_figure(samples, cdf_fit, ks_result=None, axis_label: str = "Y (m)") -> go.Figure:
    """Empirical CDF against the fitted CDF, with the KS result (thesis figures 3.13, 3.17).

    Parameters
    ----------
    samples : array_like
        Crossing coordinates, m (NaN entries are dropped).
    cdf_fit : callable or object with ``.cdf``
        The fitted distribution (a NormalFit, BinormalFit, MixtureFit or a function).
    ks_result : KSResult, mapping label -> KSResult or None, optional
        Written in the title area (statistic D, critical value d_0.05, verdict); a
        mapping for the binormal's function 1 and function 2.
    axis_label : str
        Title of the x axis, with its unit.

    Returns
    -------
    plotly.graph_objects.Figure
        The ECDF as a step line, the fitted CDF, and a segment marking where they differ
        most.
    """
    from icecore.stats import finite_values

    x = np.sort(finite_values(samples))
    if x.size == 0:
        raise ValueError("ecdf_figure needs at least one finite sample")
    cdf = cdf_fit.cdf if hasattr(cdf_fit, "cdf") else cdf_fit
    n = x.size
    ecdf_hi = np.arange(1, n + 1) / n
    ecdf_lo = np.arange(0, n) / n
    pad = 0.1 * (x[-1] - x[0] if n > 1 else 1.0)
    fig = go.Figure()
    fig.add_trace(
        go.Scatter(
            x=np.concatenate([[x[0] - pad], x, [x[-1] + pad]]),
            y=np.concatenate([[0.0], ecdf_hi, [1.0]]),
            mode="lines",
            line=dict(shape="hv", color=SERIES_COLORS[0], width=2.5),
            name=f"empirical CDF (n = {n})",
        )
    )
    g = np.linspace(x[0] - pad, x[-1] + pad, 400)
    fig.add_trace(
        go.Scatter(
            x=g,
            y=np.asarray(cdf(g), dtype=float),
            mode="lines",
            line=dict(color=FIT_COLOR, width=2, dash="dash"),
            name="fitted CDF",
        )
    )
    f = np.asarray(cdf(x), dtype=float)
    dev = np.maximum(np.abs(ecdf_hi - f), np.abs(f - ecdf_lo))
    i = int(np.argmax(dev))
    top = ecdf_hi[i] if abs(ecdf_hi[i] - f[i]) >= abs(f[i] - ecdf_lo[i]) else ecdf_lo[i]
    fig.add_trace(
        go.Scatter(
            x=[x[i], x[i]],
            y=[f[i], top],
            mode="lines+markers",
            line=dict(color=WING_COLOR, width=3),
            marker=dict(size=6),
            name=f"largest difference {dev[i]:.4f}",
        )
    )
    lines = _ks_lines(ks_result)
    title = "ECDF and fitted CDF"
    if lines:
        title += "<br><span style='font-size:13px'>" + "<br>".join(lines) + "</span>"
    _layout(fig, title, height=460 + 18 * max(0, len(lines) - 1))
    fig.update_layout(
        margin=dict(t=70 + 20 * len(lines)),
        legend=dict(x=0.01, y=0.99, xanchor="left", yanchor="top"),
    )
    fig.update_xaxes(title=axis_label, nticks=10)
    fig.update_yaxes(title="cumulative probability", range=[-0.02, 1.02])
    return fig


def convergence_figure(
    table: pd.DataFrame, quantity: str = "mean", *, coordinate: str = ""
) -> go.Figure:
    """Mean or variance against the number of pieces with 95 % bands (thesis figures
    3.14-3.15, 3.18-3.19).

    Parameters
    ----------
    table : pandas.DataFrame
        From :func:`icecore.stats.convergence_table` or
        :func:`icecore.stats.component_convergence` (columns ``component, N, n, mean, var,
        hw_mean, hw_var``); one trace per component.
    quantity : {"mean", "var"}
        Which estimate.
    coordinate : str, optional
        Name of the coordinate for the titles ("Y", "Z").

    Returns
    -------
    plotly.graph_objects.Figure
        Per component: the estimate against N (markers and line) and its confidence band
        (estimate ± half-width, shaded); N on a log axis when it spans a decade or more.
    """
    if quantity not in ("mean", "var"):
        raise ValueError(f"quantity must be 'mean' or 'var', got {quantity!r}")
    need = {"component", "N", quantity, f"hw_{quantity}"}
    missing = need - set(table.columns)
    if missing:
        raise ValueError(
            f"table lacks columns {sorted(missing)} (use icecore.stats.convergence_table)"
        )
    fig = go.Figure()
    unit = "m" if quantity == "mean" else "m²"
    word = "mean" if quantity == "mean" else "variance"
    comps = list(dict.fromkeys(table["component"].astype(str)))
    for k, comp in enumerate(comps):
        t = table[table["component"].astype(str) == comp].sort_values("N")
        t = t[np.isfinite(t[quantity].to_numpy(dtype=float))]
        if t.empty:
            continue
        N = t["N"].to_numpy()
        v = t[quantity].to_numpy(dtype=float)
        hw = t[f"hw_{quantity}"].to_numpy(dtype=float)
        color = _series_color(k)
        rgb = tuple(int(color[i : i + 2], 16) for i in (1, 3, 5))
        label = comp if comp != "all" else (coordinate or "all")
        fig.add_trace(
            go.Scatter(
                x=np.concatenate([N, N[::-1]]),
                y=np.concatenate([v + hw, (v - hw)[::-1]]),
                fill="toself",
                fillcolor=f"rgba({rgb[0]},{rgb[1]},{rgb[2]},0.18)",
                line=dict(width=0),
                hoverinfo="skip",
                name=f"{label}: 95 % band",
                legendgroup=comp,
            )
        )
        fig.add_trace(
            go.Scatter(
                x=N,
                y=v,
                mode="lines+markers",
                line=dict(color=color, width=2.5),
                marker=dict(size=6),
                name=f"{label}: {word}",
                legendgroup=comp,
                customdata=np.column_stack([t["n"].to_numpy(), hw]),
                hovertemplate="N %{x}<br>"
                + word
                + " %{y:.4f} "
                + unit
                + "<br>± %{customdata[1]:.4f} (n = %{customdata[0]})<extra></extra>",
            )
        )
    of = f" of {coordinate}" if coordinate else ""
    _layout(fig, f"Convergence of the {word}{of}", height=430)
    ns = table["N"].to_numpy()
    log = bool(ns.size and ns.min() > 0 and ns.max() / ns.min() >= 10)
    ticks = None
    if log:
        nice = np.array([a * 10**e for e in range(0, 8) for a in (1, 2, 5)])
        ticks = nice[(nice >= ns.min()) & (nice <= ns.max())]
    fig.update_xaxes(
        title="N, pieces simulated",
        type="log" if log else "linear",
        tickvals=ticks if ticks is not None and ticks.size >= 2 else None,
    )
    fig.update_yaxes(title=f"{word}{of} ({unit})")
    return fig


# --------------------------------------------------------------------------------------
# output
# --------------------------------------------------------------------------------------
class SavedFigures(list):
    """The paths :func:`save_figure` wrote (a list of Path), with ``png_skipped``: why no
    PNG was written (None when one was, or none was asked for)."""

    png_skipped: str | None = None


def figure_html(fig: go.Figure, offline: bool = True) -> str:
    """A figure as a standalone HTML page: plotly.js inlined (``offline``, ~3.5 MB) or
    loaded from the CDN."""
    return fig.to_html(include_plotlyjs=True if offline else "cdn", full_html=True)


#: Seconds to start the PNG exporter (kaleido's headless Chromium) once, and to render one
#: figure with it, measured on a busy 2-core machine: 4-8 s to start, 0.7 s
#: for a small scatter and 2.5-3 s for a sensitivity report's many-panel figures
#: (``docs/performance.md``); the CLI's time projections add them for the PNGs a command
#: writes.
PNG_START_S = 5.0
PNG_FIGURE_S = 2.5


class _PngExporter:
    """One kaleido exporter (one headless browser) on its own event-loop thread.

    kaleido >= 1 starts a browser for every ``fig.to_image`` (seconds each); this keeps one
    open for many figures.  Not kaleido's ``start_sync_server``: when its browser fails to
    start, the server's thread dies and the next export waits on its queue forever, where
    here the start is awaited (with a timeout) and its failure becomes ``skipped``.
    """

    def __init__(self, timeout_s: float = 90.0):
        import asyncio

        self.skipped: str | None = None
        self._timeout_s = timeout_s
        self._kaleido = None
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(
            target=self._loop.run_forever, name="icecore-png-exporter", daemon=True
        )
        self._thread.start()
        try:
            self._kaleido = self._call(self._open(), timeout_s)
        except Exception as exc:  # noqa: BLE001 - no browser, no kaleido, a crash: no PNGs, said why
            self.skipped = _png_failure(exc)
            self.close()

    @staticmethod
    async def _open():
        import kaleido

        # built inside the loop: kaleido's queues and the browser's pipes belong to it
        k = kaleido.Kaleido(n=1, timeout=90)
        await k.open()
        return k

    def _call(self, coro, timeout_s: float):
        import asyncio

        return asyncio.run_coroutine_threadsafe(coro, self._loop).result(timeout_s)

    def to_png(self, fig: go.Figure, width: int, height: int, scale: float) -> bytes:
        """The figure as PNG bytes; raises when the exporter is not running or fails."""
        if self._kaleido is None:
            raise RuntimeError(self.skipped or "the PNG exporter is closed")
        opts = {"format": "png", "width": width, "height": height, "scale": scale}
        return self._call(self._kaleido.calc_fig(fig.to_dict(), opts=opts), self._timeout_s)

    def close(self) -> None:
        """Close the browser and stop the loop thread (idempotent)."""
        k, self._kaleido = self._kaleido, None
        if k is not None:
            try:
                self._call(k.close(), 30.0)
            except Exception:  # noqa: BLE001, S110 - a browser that will not close is left to exit with us
                pass
        if self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(10.0)
        if not self._thread.is_alive() and not self._loop.is_closed():
            self._loop.close()


def _png_failure(exc: BaseException) -> str:
    return f"kaleido failed: {type(exc).__name__}: {exc}"[:300]


def _start_png_exporter() -> _PngExporter:
    """Start one exporter (the only place a browser is started; tests count the calls)."""
    return _PngExporter()


class _Exporters(threading.local):
    # per thread: two server sessions writing reports at once must not share (or close)
    # one another's exporter
    def __init__(self) -> None:
        self.stack: list[_PngExporter | None] = []


_EXPORTERS = _Exporters()


@contextmanager
def png_exporter() -> Iterator[None]:
    """Keep one PNG exporter running for every ``save_figure(..., png=True)`` inside.

    A command that writes several PNGs wraps them in one block, so the browser starts once
    (about :data:`PNG_START_S`) instead of once per figure.  Nested blocks share the outer
    exporter.  It starts on the first PNG asked for (a block that writes none starts
    nothing); when kaleido or a browser is missing it is not retried for every figure:
    each PNG is skipped with the same reason.
    """
    if _EXPORTERS.stack:
        yield
        return
    _EXPORTERS.stack.append(None)  # started by the first PNG asked for
    try:
        yield
    finally:
        ex = _EXPORTERS.stack.pop()
        if ex is not None:
            ex.close()


def _figure_png(fig: go.Figure) -> tuple[bytes | None, str | None]:
    """(PNG bytes, None), or (None, why not): never raises."""
    import importlib.util

    if importlib.util.find_spec("kaleido") is None:
        return None, "kaleido is not installed"
    width, height, scale = 1100, int(fig.layout.height or 600), 2
    if _EXPORTERS.stack:
        if _EXPORTERS.stack[-1] is None:
            _EXPORTERS.stack[-1] = _start_png_exporter()
        ex = _EXPORTERS.stack[-1]
        if ex.skipped:
            return None, ex.skipped
        try:
            return ex.to_png(fig, width, height, scale), None
        except Exception as exc:  # noqa: BLE001 - any exporter failure means "no PNG", not a failed save
            return None, _png_failure(exc)
    # a lone figure: an exporter of its own, closed again
    ex = _start_png_exporter()
    try:
        if ex.skipped:
            return None, ex.skipped
        try:
            return ex.to_png(fig, width, height, scale), None
        except Exception as exc:  # noqa: BLE001 - any exporter failure means "no PNG", not a failed save
            return None, _png_failure(exc)
    finally:
        ex.close()


def save_figure(
    fig: go.Figure, path_html: Path, png: bool = False, *, plotlyjs: str | bool = "directory"
) -> SavedFigures:
    """Write a figure as HTML, and as PNG when a static exporter works.

    Parameters
    ----------
    fig : plotly.graph_objects.Figure
    path_html : Path
        The HTML file; its folder is created.  The PNG goes beside it (same stem).
    png : bool
        Also write a PNG (1100 px x the figure's height, scale 2) with kaleido.  Skipped
        (not an error) when kaleido or its browser is missing or fails; the reason is in
        the result's ``png_skipped``.  Inside a :func:`png_exporter` block every PNG uses
        that block's one exporter; outside, each call starts (and closes) its own.
    plotlyjs : "directory", True or "cdn"
        "directory" (default): the page loads ``plotly.min.js`` from its own folder,
        written there once and shared by every figure saved into that folder (offline,
        3.5 MB per folder).  True: inlined in each file.  "cdn": loaded from the web.

    Returns
    -------
    SavedFigures
        The paths written (HTML first), a ``list`` of Path with ``png_skipped``.
    """
    from icecore.store import atomic_write_bytes

    path = Path(path_html)
    path.parent.mkdir(parents=True, exist_ok=True)
    out = SavedFigures()
    html = fig.to_html(include_plotlyjs=plotlyjs, full_html=True)
    atomic_write_bytes(path, html.encode("utf-8"))
    out.append(path)
    if plotlyjs == "directory":
        bundle = path.parent / "plotly.min.js"
        if not bundle.exists():
            from plotly.offline import get_plotlyjs

            atomic_write_bytes(bundle, get_plotlyjs().encode("utf-8"))
    if png:
        target = path.with_suffix(".png")
        data, out.png_skipped = _figure_png(fig)
        if data is not None:
            atomic_write_bytes(target, data)
            out.append(target)
    return out


# --------------------------------------------------------------------------------------
# whole aircraft (issue "The whole aircraft in one flow")
# --------------------------------------------------------------------------------------
def _panel_triangles(quads: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Triangles (T, 3) of quads (N, 4), two per quad, without the degenerate one of a
    triangle stored as a quad with a repeated corner, and the panel each came from."""
    q = np.asarray(quads, dtype=np.int64).reshape(-1, 4)
    tri = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
    owner = np.concatenate([np.arange(q.shape[0]), np.arange(q.shape[0])])
    ok = (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])
    tri, owner = tri[ok], owner[ok]
    order = np.argsort(owner, kind="stable")
    return tri[order], owner[order]


def _cp_limits(cp: np.ndarray) -> tuple[float, float]:
    """Colour limits of Cp: the 0.5th to 99.9th percentile of the panels (a few singular
    panels, e.g. a wake passing a nacelle lip, must not wash out the rest), widened to
    contain 0 so that suction is always blue and pressure red."""
    v = np.asarray(cp, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return -1.0, 1.0
    lo, hi = float(np.percentile(v, 0.5)), float(np.percentile(v, 99.9))
    lo, hi = min(lo, 0.0), max(hi, 0.0)
    if hi - lo < 1e-9:
        lo, hi = lo - 1.0, hi + 1.0
    return lo, hi


def _diverging_scale(lo: float, hi: float) -> list:
    """RdBu_r stretched so that white sits at 0 on a colour axis from ``lo`` < 0 to ``hi`` > 0
    (blue for suction, red for pressure, each side using its full range)."""
    import plotly.colors

    RdBu_r = list(plotly.colors.diverging.RdBu_r)

    z0 = min(max((0.0 - lo) / (hi - lo), 0.0), 1.0)
    half = len(RdBu_r) // 2  # RdBu_r has an odd number of colours, white in the middle
    blues, reds = RdBu_r[: half + 1], RdBu_r[half:]
    scale = [[z0 * k / half, c] for k, c in enumerate(blues)]
    scale += [[z0 + (1.0 - z0) * k / half, c] for k, c in enumerate(reds)][1:]
    scale[0][0], scale[-1][0] = 0.0, 1.0
    return scale


def aircraft_cp_figure(sol, components: Sequence[str] | None = None, *, edges: bool = False):
    """3D view of a whole aircraft's (or any multi-component mesh's) surface coloured by Cp.

    Parameters
    ----------
    sol : FlowSolution
        A solved flow whose mesh has component tags (``mesh.component``,
        ``mesh.component_names``), e.g. ``ic.solve_flow(ic.AircraftSpec.aft_engine_jet())``.
    components : sequence of str, optional
        The components to draw (default all), by their names in
        ``sol.mesh.component_names``; ``ValueError`` names the known ones otherwise.
    edges : bool
        Also draw every panel's edges (one ``Scatter3d``; heavy on a 6,000-panel aircraft).

    Returns
    -------
    plotly.graph_objects.Figure
        One ``Mesh3d`` per component (``intensitymode="cell"``, so the legend toggles each
        component), and one more per component that has through-flow faces (a nacelle's
        inlet and exhaust faces, ``mesh.info["vn_per_speed"] != 0``: planes in the stream,
        not walls), all on one shared colour axis (diverging, white at Cp = 0, suction
        blue; its limits are the panels' 0.5th to 99.9th percentile, hover shows each
        panel's own value with its component); equal aspect in x, y, z (m).
    """
    mesh = sol.mesh
    names = list(mesh.component_names)
    if components is None:
        chosen = names
    else:
        chosen = list(dict.fromkeys(components))
        unknown = [c for c in chosen if c not in names]
        if unknown:
            raise ValueError(f"unknown component(s) {unknown}; the mesh has {names}")
    cp = np.asarray(sol.cp, dtype=float)
    tag = np.asarray(mesh.component)
    vn = np.asarray(mesh.info.get("vn_per_speed", np.zeros(mesh.n_panels)), dtype=float)
    vn = np.broadcast_to(vn, (mesh.n_panels,))
    vertices = np.asarray(mesh.vertices, dtype=float)
    quads = np.asarray(mesh.quads, dtype=np.int64)
    drawn = np.isin(tag, [names.index(c) for c in chosen])
    lo, hi = _cp_limits(cp[drawn] if drawn.any() else cp)
    fig = go.Figure()
    for name in chosen:
        k = names.index(name)
        for faces in (False, True):
            sel = np.flatnonzero((tag == k) & ((vn != 0.0) == faces))
            if sel.size == 0:
                continue
            tri, owner = _panel_triangles(quads[sel])
            used, inverse = np.unique(tri, return_inverse=True)
            tri = inverse.reshape(tri.shape)
            v = vertices[used]
            label = f"{name}: inlet/exhaust faces" if faces else name
            fig.add_trace(
                go.Mesh3d(
                    x=v[:, 0],
                    y=v[:, 1],
                    z=v[:, 2],
                    i=tri[:, 0],
                    j=tri[:, 1],
                    k=tri[:, 2],
                    intensity=cp[sel][owner],
                    intensitymode="cell",
                    coloraxis="coloraxis",
                    name=label,
                    legendgroup=name,
                    showlegend=True,
                    flatshading=True,
                    opacity=0.55 if faces else 1.0,
                    lighting=dict(ambient=0.6, diffuse=0.6, specular=0.1),
                    hovertemplate=f"{label}<br>Cp %{{intensity:.3f}}<extra></extra>",
                )
            )
    if edges:
        fig.add_trace(_edge_trace(np.asarray(mesh.corners)[drawn], "rgba(30,30,30,0.45)", 1))
    n = int(drawn.sum())
    title = (
        f"Cp on {len(chosen)} of {len(names)} components, {n:,} panels "
        f"(AOA {sol.flow.aoa_deg:g}°, {sol.flow.speed:g} m/s)"
    )
    _layout(fig, title, height=620)
    pts = vertices[np.unique(quads[drawn])] if n else vertices
    scene = _equal_scene(pts, min_frac=0.1)
    scene["yaxis"]["title"] = dict(text="y, starboard (m)")
    scene["camera"] = dict(
        eye=dict(x=-0.7, y=-0.8, z=0.45), up=dict(x=0, y=0, z=1), center=dict(x=0, y=0, z=-0.1)
    )
    fig.update_layout(
        scene=scene,
        coloraxis=dict(
            colorscale=_diverging_scale(lo, hi),
            cmin=lo,
            cmax=hi,
            colorbar=dict(title=dict(text="Cp"), len=0.75),
        ),
        legend=dict(
            title=dict(text="components (click to hide):"),
            orientation="h",
            x=0.0,
            xanchor="left",
            y=0.0,
            yanchor="top",
        ),
        margin=dict(l=0, r=0, t=60, b=70),
    )
    return fig


def component_loads_figure(loads, coefficients: Sequence[str] = ("CL", "CD", "CM")):
    """Bar chart of the loads per component (the ``total`` row is in the title, not a bar).

    Parameters
    ----------
    loads : pandas.DataFrame
        :meth:`FlowSolution.component_loads`: one row per component and ``total``,
        columns CL, CD, CY, CM (on the reference area and chord in ``loads.attrs``).
    coefficients : sequence of str
        The columns to draw, one bar series each, grouped by component.

    Returns
    -------
    plotly.graph_objects.Figure
    """
    missing = [c for c in coefficients if c not in loads.columns]
    if missing:
        raise ValueError(f"loads has no column(s) {missing}; it has {list(loads.columns)}")
    parts = loads.drop(index="total", errors="ignore")
    fig = go.Figure()
    for k, c in enumerate(coefficients):
        fig.add_trace(
            go.Bar(
                x=[str(v) for v in parts.index],
                y=parts[c].to_numpy(dtype=float),
                name=c,
                marker_color=_series_color(k),
                hovertemplate=f"%{{x}}<br>{c} %{{y:.4f}}<extra></extra>",
            )
        )
    title = "Loads per component"
    if "total" in loads.index:
        tot = loads.loc["total"]
        title += " · total " + ", ".join(f"{c} {float(tot[c]):.4f}" for c in coefficients)
    _layout(fig, title, height=420, barmode="group")
    area = loads.attrs.get("area")
    ref = f" (on S = {area:g} m²)" if area else ""
    fig.update_xaxes(title_text="component")
    fig.update_yaxes(title_text="coefficient" + ref, zeroline=True, zerolinecolor="#888888")
    return fig


def impact_figure(result, flow=None, color: str = "energy"):
    """A 3D hit map: where the pieces of an aircraft study struck it or were ingested.

    Parameters
    ----------
    result : StudyResult
        A study whose footprints have the impact columns (``component``, ``panel``,
        ``impact_energy``); its ``flow`` draws the surface unless ``flow`` is given.
    flow : FlowSolution, optional
        The solved flow the pieces flew through (its mesh is drawn).
    color : {"energy", "count"}
        ``"energy"``: each impact a marker coloured by its kinetic energy (J), the surface
        grey; ``"count"``: the surface's panels coloured by the impacts on each, with the
        impacts as small black markers.

    Returns
    -------
    plotly.graph_objects.Figure
        One translucent ``Mesh3d`` of the surface, one ``Scatter3d`` of the ``struck``
        impacts (circles) and one of the ``ingested`` (diamonds); hover gives the piece,
        component, energy and normal speed.  Equal aspect in x, y, z (m).
    """
    if color not in ("energy", "count"):
        raise ValueError(f"color must be 'energy' or 'count', got {color!r}")
    sol = flow if flow is not None else getattr(result, "flow", None)
    if sol is None:
        raise ValueError("impact_figure needs the study's flow: pass flow= (the result has none)")
    f = _footprints(result)
    if "panel" not in f.columns:
        raise ValueError("the footprints have no impact columns (saved by an older icecore?)")
    mesh = sol.mesh
    hit = f[f["outcome"].astype(str).isin(["struck", "ingested"])]
    vertices = np.asarray(mesh.vertices, dtype=float)
    tri, owner = _panel_triangles(np.asarray(mesh.quads, dtype=np.int64))
    counts = np.bincount(hit["panel"].to_numpy(dtype=np.int64), minlength=mesh.n_panels)
    fig = go.Figure()
    surface = dict(
        x=vertices[:, 0],
        y=vertices[:, 1],
        z=vertices[:, 2],
        i=tri[:, 0],
        j=tri[:, 1],
        k=tri[:, 2],
        name="aircraft",
        flatshading=True,
        lighting=dict(ambient=0.7, diffuse=0.5, specular=0.05),
    )
    if color == "count":
        fig.add_trace(
            go.Mesh3d(
                **surface,
                intensity=counts[owner].astype(float),
                intensitymode="cell",
                colorscale="Reds",
                cmin=0.0,
                cmax=max(1.0, float(counts.max())),
                colorbar=dict(title=dict(text="impacts per panel"), len=0.75),
                opacity=0.9,
                hovertemplate="%{intensity:.0f} impacts<extra></extra>",
            )
        )
    else:
        fig.add_trace(go.Mesh3d(**surface, color="#c8c8c8", opacity=0.35, hoverinfo="skip"))
    e_max = float(hit["impact_energy"].max()) if len(hit) else 1.0
    for name, symbol in (("struck", "circle"), ("ingested", "diamond")):
        h = hit[hit["outcome"].astype(str) == name]
        if h.empty:
            continue
        marker = (
            dict(
                size=4,
                color=h["impact_energy"].to_numpy(),
                colorscale="Viridis",
                cmin=0.0,
                cmax=e_max,
                colorbar=dict(title=dict(text="energy (J)"), len=0.75, x=1.02),
                symbol=symbol,
            )
            if color == "energy"
            else dict(size=2.5, color="black", symbol=symbol)
        )
        fig.add_trace(
            go.Scatter3d(
                x=h["x"],
                y=h["y"],
                z=h["z"],
                mode="markers",
                marker=marker,
                name=f"{name} ({len(h)})",
                customdata=np.column_stack(
                    [h["piece"], h["component"], h["impact_energy"], h["impact_normal_speed"]]
                ),
                hovertemplate=(
                    "piece %{customdata[0]}<br>%{customdata[1]}<br>"
                    "%{customdata[2]:.3g} J, normal %{customdata[3]:.3g} m/s<extra></extra>"
                ),
            )
        )
    n_s = int((hit["outcome"].astype(str) == "struck").sum())
    _layout(
        fig,
        f"{n_s} struck and {len(hit) - n_s} ingested of {len(f)} pieces",
        height=620,
    )
    scene = _equal_scene(vertices, min_frac=0.1)
    fig.update_layout(scene=scene, margin=dict(l=0, r=0, t=60, b=40))
    return fig
