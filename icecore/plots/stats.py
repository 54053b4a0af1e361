"""Statistics figures: fitted PDFs, ECDFs with KS checks, convergence against N."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd
import plotly.graph_objects as go

from icecore.plots._common import FIT_COLOR, SERIES_COLORS, WING_COLOR, _layout, _series_color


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
        legend=dict(orientation="v", x=0.01, y=0.99, xanchor="left", yanchor="top"),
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
