"""The risk along a shed line: probability against station with its interval."""

from __future__ import annotations

import pandas as pd
import plotly.graph_objects as go

from icecore.plots._common import OUTCOME_COLORS, _layout, _series_color

__all__ = ["risk_map_figure"]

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
