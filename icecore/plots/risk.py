"""The risk along a shed line: probability against station with its interval
(:func:`risk_map_figure`), and the shed line drawn in 3D on the aircraft, coloured by
that probability (:func:`leading_edge_risk_figure`)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import plotly.graph_objects as go

from icecore.plots._common import OUTCOME_COLORS, _equal_scene, _layout, _series_color

__all__ = ["risk_map_figure", "leading_edge_risk_figure"]

#: Points drawn along each station bin of :func:`leading_edge_risk_figure`.
EDGE_POINTS_PER_BIN = 9

_NEED = ("station_lo", "station_hi", "station_mid", "quantity", "component", "p", "low", "high")


def _rgba(color: str, alpha: float) -> str:
    c = color.lstrip("#")
    r, g, b = (int(c[i : i + 2], 16) for i in (0, 2, 4))
    return f"rgba({r},{g},{b},{alpha})"


def risk_map_figure(
    table: pd.DataFrame,
    *,
    quantities=None,
    drop_zero: bool = True,
    title: str = "Risk along the shed line",
    level: float = 0.95,
    station_label: str = "station along the shed line",
) -> go.Figure:
    """Probability against station along a shed line, the interval as a shaded band.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`icecore.stats.risk.station_risk` (``StudyResult.risk(by="station")``).
    quantities : sequence of (str, str), optional
        The (quantity, component) pairs to draw, e.g. ``[("ingested", "nacelle_r")]``
        (default: every pair of the table; the ``"all"`` row of a quantity only where
        more than one of its components is drawn, or none).
    drop_zero : bool, default True
        Leave out a pair whose probability is zero in every bin (named in the title's
        note), so the map shows what the pieces did.
    title : str
    level : float, default 0.95
        The intervals' confidence level (for the legend; the table's own).
    station_label : str
        The x axis's title (before its unit, m).

    Returns
    -------
    plotly.graph_objects.Figure
        Per (quantity, component) a band (the interval, ``low`` to ``high``, unlisted in
        the legend) and a line with markers at each bin's middle (``p``; hover: the bin,
        ``k / n`` and the interval), the x axis in m, the y axis the probability from 0 to just above the highest band,
        the legend below the plot.

    Raises
    ------
    ValueError
        A table without the columns, or a pair not in it.
    """
    missing = [c for c in _NEED if c not in table.columns]
    if missing:
        raise ValueError(f"table lacks the columns {missing} (icecore.stats.risk.station_risk)")
    pairs = list(dict.fromkeys(zip(table["quantity"], table["component"], strict=True)))
    if quantities is None:
        nonzero = set(
            zip(table["quantity"][table["p"] > 0], table["component"][table["p"] > 0], strict=True)
        )
        chosen = []
        for q in dict.fromkeys(table["quantity"]):
            own = [p for p in pairs if p[0] == q and p[1] != "all"]
            live = [p for p in own if p in nonzero or not drop_zero]
            # one component (left) is the "all" row itself: draw it alone
            chosen += live if len(live) == 1 else [p for p in pairs if p[0] == q]
    else:
        chosen = [tuple(p) for p in quantities]
        unknown = [p for p in chosen if p not in pairs]
        if unknown:
            raise ValueError(f"(quantity, component) {unknown} not in the table; it has {pairs}")
    fig = go.Figure()
    dropped = []
    top = 0.0
    k = 0
    for q, c in chosen:
        t = table[(table["quantity"] == q) & (table["component"] == c)].sort_values("station_mid")
        if drop_zero and quantities is None and not (t["p"] > 0).any():
            continue
        top = max(top, float(t["high"].max()))
        color = OUTCOME_COLORS.get(q) if c == "all" else None
        color = color or _series_color(k)
        k += 1
        name = q if c == "all" else f"{q}: {c}"
        x = t["station_mid"].tolist()
        fig.add_trace(
            go.Scatter(
                x=x + x[::-1],
                y=t["high"].tolist() + t["low"].tolist()[::-1],
                fill="toself",
                fillcolor=_rgba(color, 0.18),
                line=dict(width=0),
                hoverinfo="skip",
                showlegend=False,
                legendgroup=name,
                name=f"{name} ({int(round(100 * level))}% interval)",
            )
        )
        custom = t[["station_lo", "station_hi", "low", "high"]].to_numpy()
        counts = (
            [f"{a}/{b}" for a, b in zip(t["k"], t["n"], strict=True)]
            if {"k", "n"} <= set(t.columns)
            else [""] * len(t)
        )
        fig.add_trace(
            go.Scatter(
                x=x,
                y=t["p"].tolist(),
                mode="lines+markers",
                line=dict(color=color, width=2),
                marker=dict(size=7),
                name=name,
                legendgroup=name,
                customdata=[[*r, s] for r, s in zip(custom.tolist(), counts, strict=True)],
                hovertemplate=(
                    f"{name}<br>station %{{customdata[0]:.3g}} - %{{customdata[1]:.3g}} m"
                    "<br>p = %{y:.4f} (%{customdata[4]})"
                    "<br>interval %{customdata[2]:.4f} - %{customdata[3]:.4f}<extra></extra>"
                ),
            )
        )
    if drop_zero and quantities is None:
        dropped = [f"{q} {c}" for q, c in pairs if (q, c) not in nonzero and c != "all"]
    if dropped:
        title += f"<br><sup>zero in every bin: {', '.join(dropped)}</sup>"
    _layout(fig, title, height=520)
    fig.update_layout(margin=dict(l=70, r=30, t=90, b=60))
    edges = sorted(set(table["station_lo"]) | set(table["station_hi"]))
    fig.update_xaxes(title_text=f"{station_label}, m", range=[edges[0], edges[-1]])
    fig.update_yaxes(
        title_text=f"probability per piece shed (band: {int(round(100 * level))}% interval)",
        range=[0.0, min(1.0, 1.05 * top) if top > 0.0 else 1.0],
    )
    return fig


def _bin_points(spec, lo: float, hi: float) -> np.ndarray:
    """(k, 3) m: the release points of ``spec`` along its shed line from station ``lo``
    to ``hi`` (the line's own geometry: sweep, dihedral, twist, a fuselage's section)."""
    from icecore.montecarlo.sampling import release_points

    line = spec.shed.line.replace(start=float(lo), end=float(hi), distribution="uniform")
    part = spec.model_copy(update={"shed": spec.shed.replace(line=line)})
    pts = release_points(part)
    idx = np.linspace(0, len(pts) - 1, EDGE_POINTS_PER_BIN).round().astype(int)
    return pts[idx]


def leading_edge_risk_figure(
    result,
    quantity: str = "ingested",
    component: str | None = None,
    bins=10,
    *,
    flow=None,
    table: pd.DataFrame | None = None,
    energy_threshold: float | None = None,
    colorscale: str = "YlOrRd",
) -> go.Figure:
    """The shed line drawn on the aircraft in 3D as a thick line, each station bin
    coloured by its probability (``result.risk(by="station")``), the aircraft's surface
    translucent grey around it.

    Parameters
    ----------
    result : StudyResult
        A study shed along a line (``spec.shed.line``: a lifting surface's leading edge or
        a fuselage line).
    quantity : str, default "ingested"
        The table's quantity: ``"ingested"``, ``"struck"`` or ``"energy>X J"`` (with
        ``energy_threshold``).
    component : str, optional
        The engine or component of that quantity (default ``"all"``: any of them).
    bins : int or sequence of float, default 10
        The station bins (equal bins over the line, or their edges, m), when ``table``
        is not given.
    flow : FlowSolution, optional
        The flow the pieces flew through; its mesh is drawn (default: ``result.flow``;
        without either only the line is drawn).
    table : pandas.DataFrame, optional
        ``result.risk(by="station", ...)`` already computed (its bins are drawn).
    energy_threshold : float, optional
        J: for a quantity ``"energy>X J"`` when ``table`` is not given.
    colorscale : str, default "YlOrRd"
        Plotly colour scale of the probability, 0 at its low end.

    Returns
    -------
    plotly.graph_objects.Figure
        A grey ``Mesh3d`` of the surface (when a flow is known), one ``Scatter3d`` line
        along the shed line coloured by each bin's probability per piece shed there (a
        colour bar titled with the quantity, in probability), and one ``Scatter3d`` of
        markers at the bins' middles whose hover gives the bin (m), ``k / n``, ``p`` and
        its 95 % interval.  Equal aspect in x, y, z (m).

    Raises
    ------
    ValueError
        A study without a shed line, or a (quantity, component) not in the table (the
        message lists those it has).
    """
    spec = result.spec
    if spec.shed.line is None:
        raise ValueError(
            "leading_edge_risk_figure needs a study shed along a line (spec.shed.line); "
            "this one sheds every piece from one station"
        )
    if table is None:
        table = result.risk(by="station", bins=bins, energy_threshold=energy_threshold)
    comp = "all" if component is None else str(component)
    t = table[(table["quantity"] == quantity) & (table["component"] == comp)]
    if t.empty:
        pairs = list(dict.fromkeys(zip(table["quantity"], table["component"], strict=True)))
        raise ValueError(
            f"(quantity, component) = ({quantity!r}, {comp!r}) is not in the risk table; "
            f"it has {pairs}"
        )
    t = t.sort_values("station_mid")
    p = t["p"].to_numpy(dtype=float)
    top = float(p.max()) if p.size and p.max() > 0 else 1e-3
    label = quantity if comp == "all" else f"{quantity}: {comp}"

    xyz, value, mids = [], [], []
    for (lo, hi), pb in zip(t[["station_lo", "station_hi"]].to_numpy(), p, strict=True):
        pts = _bin_points(spec, lo, hi)
        xyz.append(pts)
        value += [pb] * len(pts)  # a bin's colour is constant along it
        mids.append(pts[len(pts) // 2])
    line_pts = np.concatenate(xyz)
    mids = np.array(mids)

    fig = go.Figure()
    sol = flow if flow is not None else getattr(result, "flow", None)
    scene_pts = line_pts
    if sol is not None:
        from icecore.plots.aircraft import _panel_triangles

        mesh = sol.mesh
        v = np.asarray(mesh.vertices, dtype=float)
        tri, _ = _panel_triangles(np.asarray(mesh.quads, dtype=np.int64))
        fig.add_trace(
            go.Mesh3d(
                x=v[:, 0],
                y=v[:, 1],
                z=v[:, 2],
                i=tri[:, 0],
                j=tri[:, 1],
                k=tri[:, 2],
                name="aircraft",
                color="#c8c8c8",
                opacity=0.3,
                flatshading=True,
                hoverinfo="skip",
            )
        )
        scene_pts = v
    colorbar = dict(
        title=dict(text=f"P({label})<br>per piece shed", side="right"),
        tickformat=".1%" if top < 0.2 else ".0%",
        len=0.75,
    )
    fig.add_trace(
        go.Scatter3d(
            x=line_pts[:, 0],
            y=line_pts[:, 1],
            z=line_pts[:, 2],
            mode="lines",
            line=dict(
                color=value,
                colorscale=colorscale,
                cmin=0.0,
                cmax=top,
                width=14,
                colorbar=colorbar,
            ),
            name=f"shed line, coloured by P({label})",
            hoverinfo="skip",
        )
    )
    custom = np.column_stack(
        [
            t["station_lo"].to_numpy(),
            t["station_hi"].to_numpy(),
            t["k"].to_numpy(),
            t["n"].to_numpy(),
            t["low"].to_numpy(),
            t["high"].to_numpy(),
        ]
    )
    fig.add_trace(
        go.Scatter3d(
            x=mids[:, 0],
            y=mids[:, 1],
            z=mids[:, 2],
            mode="markers",
            marker=dict(size=3, color="black"),
            name="bin middles (hover: p and its 95% interval)",
            customdata=custom,
            text=[f"{v:.4f}" for v in p],
            hovertemplate=(
                f"{label}<br>station %{{customdata[0]:.3g}} - %{{customdata[1]:.3g}} m"
                "<br>p = %{text} (%{customdata[2]:.0f}/%{customdata[3]:.0f})"
                "<br>95% interval %{customdata[4]:.4f} - %{customdata[5]:.4f}<extra></extra>"
            ),
        )
    )
    n = int(t["n"].sum())
    _layout(
        fig,
        f"Shed line coloured by P({label}): {len(t)} bins, {n:,} pieces",
        height=620,
    )
    fig.update_layout(
        scene=_equal_scene(scene_pts, min_frac=0.1), margin=dict(l=0, r=0, t=60, b=40)
    )
    return fig
