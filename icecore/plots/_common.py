"""Colours, layout and the helpers the figure families share."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd
import plotly.graph_objects as go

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
        # below the plot, in rows: long entries wrap instead of squeezing a narrow plot
        legend=dict(
            orientation="h",
            x=0.0,
            xanchor="left",
            y=-0.2,
            yanchor="top",
            bgcolor="rgba(255,255,255,0.85)",
            bordercolor="#cccccc",
            borderwidth=1,
        ),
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
        xaxis=dict(range=ranges[0], title=dict(text="x (m)")),
        yaxis=dict(range=ranges[1], title=dict(text="y (m)")),
        zaxis=dict(range=ranges[2], title=dict(text="z (m)")),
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
