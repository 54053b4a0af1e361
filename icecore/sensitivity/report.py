"""Figures and the written report of a sensitivity analysis (Plotly; HTML and PNG)."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from icecore.sensitivity.design import SensitivityResult

__all__ = [
    "indices_figure",
    "scatter_figure",
    "write_report",
    "report_figure_count",
    "indices_table",
]

OUTPUT_LABELS = {
    "crossed_fraction": "crossed fraction",
    "struck_fraction": "struck fraction",
    "y_mean": "mean y (m)",
    "y_std": "std y (m)",
    "z_mean": "mean z (m)",
    "z_std": "std z (m)",
    "below_fraction": "fraction below z = 0",
    "ingestion": "ingestion probability",
    "y_var": "var y (m²)",
    "z_mean_below": "mean z below (m)",
    "z_var_below": "var z below (m²)",
    "z_mean_above": "mean z above (m)",
    "z_var_above": "var z above (m²)",
}


def _grid(n: int, ncols: int) -> tuple[int, int]:
    ncols = max(1, min(ncols, n))
    return math.ceil(n / ncols), ncols


def _output_std(result: SensitivityResult) -> dict[str, float]:
    return {
        c: float(np.nanstd(result.outputs[c].to_numpy(dtype=float))) for c in result.outputs.columns
    }


def indices_table(result: SensitivityResult) -> pd.DataFrame:
    """The indices, with Morris mu* also relative to each output's spread over the design
    (``mu_star_rel``: mu* / std of the output), for ranking across outputs."""
    idx = result.indices.copy()
    if result.design.method == "morris" and len(idx):
        sd = _output_std(result)
        s = idx["output"].map(sd)
        idx["mu_star_rel"] = idx["mu_star"] / s
        idx["mu_star_rel_conf"] = idx["mu_star_conf"] / s
    return idx


def indices_figure(
    result: SensitivityResult, outputs: list[str] | None = None, ncols: int = 3
) -> go.Figure:
    """A tornado chart per output: factors sorted by their index, with the bootstrap
    confidence half-width as error bars (Morris: mu* / std of the output; Sobol': S1 and ST)."""
    idx = indices_table(result)
    outs = [o for o in (outputs or list(dict.fromkeys(idx["output"])))]
    rows, cols = _grid(max(1, len(outs)), ncols)
    fig = make_subplots(
        rows=rows,
        cols=cols,
        subplot_titles=[OUTPUT_LABELS.get(o, o) for o in outs],
        horizontal_spacing=0.12,
        vertical_spacing=0.08,
    )
    morris = result.design.method == "morris"
    for k, out in enumerate(outs):
        r, c = k // cols + 1, k % cols + 1
        d = idx[idx["output"] == out]
        key = "mu_star_rel" if morris else "ST"
        d = d.sort_values(key)
        if morris:
            fig.add_trace(
                go.Bar(
                    x=d["mu_star_rel"],
                    y=d["factor"],
                    orientation="h",
                    name="mu* / std(output)",
                    marker_color="#1f77b4",
                    error_x=dict(type="data", array=d["mu_star_rel_conf"]),
                    showlegend=k == 0,
                ),
                row=r,
                col=c,
            )
        else:
            fig.add_trace(
                go.Bar(
                    x=d["S1"],
                    y=d["factor"],
                    orientation="h",
                    name="S1 (first order)",
                    marker_color="#1f77b4",
                    error_x=dict(type="data", array=d["S1_conf"]),
                    showlegend=k == 0,
                ),
                row=r,
                col=c,
            )
            fig.add_trace(
                go.Bar(
                    x=d["ST"],
                    y=d["factor"],
                    orientation="h",
                    name="ST (total)",
                    marker_color="#ff7f0e",
                    error_x=dict(type="data", array=d["ST_conf"]),
                    showlegend=k == 0,
                ),
                row=r,
                col=c,
            )
    title = (
        "Morris screening: mu* relative to the output's spread (95 % bootstrap CI)"
        if morris
        else "Sobol' indices, first order and total (95 % bootstrap CI)"
    )
    n_f = len(result.design.factors)
    fig.update_layout(
        title=title,
        barmode="group",
        height=max(350, rows * (120 + 22 * n_f)),
        width=1200,
        template="plotly_white",
        legend=dict(orientation="h", y=1.02, x=1, xanchor="right", yanchor="bottom"),
        margin=dict(l=10, r=10),
    )
    return fig


def scatter_figure(result: SensitivityResult, output: str, ncols: int = 5) -> go.Figure:
    """The output of every design run against each factor's value."""
    X = result.design.X
    names = result.design.factors.names
    y = result.outputs[output].to_numpy(dtype=float)
    rows, cols = _grid(len(names), ncols)
    fig = make_subplots(
        rows=rows,
        cols=cols,
        subplot_titles=names,
        shared_yaxes=True,
        horizontal_spacing=0.03,
        vertical_spacing=0.12,
    )
    for k, name in enumerate(names):
        r, c = k // cols + 1, k % cols + 1
        fig.add_trace(
            go.Scattergl(
                x=X[:, k],
                y=y,
                mode="markers",
                marker=dict(size=4, opacity=0.6, color="#1f77b4"),
                showlegend=False,
                hovertemplate=f"{name} = %{{x:.4g}}<br>{output} = %{{y:.4g}}<extra></extra>",
            ),
            row=r,
            col=c,
        )
    fig.update_yaxes(title_text=OUTPUT_LABELS.get(output, output), col=1)
    fig.update_layout(
        title=f"{OUTPUT_LABELS.get(output, output)} against each factor ({result.design.n_runs} runs)",
        height=260 * rows + 80,
        width=1200,
        template="plotly_white",
        margin=dict(l=10, r=10),
    )
    return fig


def _fmt(v: float, digits: int = 3) -> str:
    return "—" if v is None or not math.isfinite(v) else f"{v:.{digits}g}"


def markdown_indices(result: SensitivityResult) -> list[str]:
    idx = indices_table(result)
    morris = result.design.method == "morris"
    lines = []
    for out in dict.fromkeys(idx["output"]):
        d = idx[idx["output"] == out].sort_values("mu_star" if morris else "ST", ascending=False)
        lines += [f"### {OUTPUT_LABELS.get(out, out)} (`{out}`)", ""]
        if morris:
            lines += [
                "| factor | mu* | ± 95 % | mu | sigma | mu* / std(output) |",
                "|---|---:|---:|---:|---:|---:|",
            ]
            for _, row in d.iterrows():
                lines.append(
                    f"| {row.factor} | {_fmt(row.mu_star)} | {_fmt(row.mu_star_conf)} | {_fmt(row.mu)} | {_fmt(row.sigma)} | "
                    f"{_fmt(row.mu_star_rel, 2)} |"
                )
        else:
            lines += ["| factor | S1 | ± 95 % | ST | ± 95 % |", "|---|---:|---:|---:|---:|"]
            for _, row in d.iterrows():
                lines.append(
                    f"| {row.factor} | {_fmt(row.S1, 2)} | {_fmt(row.S1_conf, 2)} | {_fmt(row.ST, 2)} | {_fmt(row.ST_conf, 2)} |"
                )
        lines.append("")
    return lines


def report_figure_count(n_outputs: int) -> int:
    """Figures :func:`write_report` writes for ``n_outputs`` outputs: the indices chart and
    one scatter per output (each as HTML, and as PNG unless ``png=False``)."""
    return 1 + n_outputs


def write_report(
    result: SensitivityResult,
    out: str | Path,
    png: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> Path:
    """Write ``report.md`` and the figures (``figures/indices.html`` + ``.png``,
    ``figures/scatter_<output>.html`` + ``.png``) into ``out``; returns the report's path.

    All PNGs share one exporter (:func:`icecore.plots.png_exporter`: one browser start, not
    one per figure); ``progress(done, total)`` is called after each figure."""
    from icecore import plots
    from icecore.store import atomic_write_bytes

    out = Path(out)
    figs = out / "figures"
    outs = list(dict.fromkeys(result.indices["output"]))
    todo = [("indices", lambda: indices_figure(result))] + [
        (f"scatter_{o}", lambda o=o: scatter_figure(result, o)) for o in outs
    ]
    skipped = None
    with plots.png_exporter():
        for k, (stem, make) in enumerate(todo, 1):
            saved = plots.save_figure(make(), figs / f"{stem}.html", png=png)
            skipped = skipped or saved.png_skipped
            if progress is not None:
                progress(k, len(todo))
    notes = [f"PNG skipped: {skipped}"] if png and skipped else []
    d = result.design
    info = result.info
    lines = [
        f"# icecore sensitivity: {d.method}",
        "",
        f"{d.n_runs} studies ({'r' if d.method == 'morris' else 'base N'} = {d.n}{f', {d.levels} levels' if d.method == 'morris' else ''}), "
        f"{info.get('pieces', '?')} pieces each, common random numbers (seed {info.get('seed', '?')}); "
        f"wall time {info.get('wall_s', float('nan')):.0f} s.",
        "",
        "Factors:",
        "",
        "| factor | spec field | low | high | base |",
        "|---|---|---:|---:|---:|",
    ]
    base = info.get("base_values", {})
    for f in d.factors:
        lines.append(
            f"| {f.name} | `{f.path}` | {f.low:g} | {f.high:g} | {_fmt(base.get(f.name, math.nan), 4)} |"
        )
    lines += [""]
    dummy = [f.name for f in d.factors if f.is_dummy]
    if dummy and len(result.indices):
        key = "mu_star_rel" if d.method == "morris" else "ST"
        idx = indices_table(result)
        floor = idx[idx["factor"].isin(dummy)]
        lines += [
            f"Noise floor: the dummy factor's {key} is at most {_fmt(float(floor[key].abs().max()), 2)} over the outputs "
            "(it enters nothing; with common random numbers it is exactly 0).",
            "",
        ]
    res = info.get("mc_resolution") or {}
    if res:
        lines += [
            "Monte-Carlo resolution (median standard error of the output within one study / its standard deviation over "
            "the design; the indices are those of this piece sample, and another seed moves them by about this much): "
            + ", ".join(f"{o} {_fmt(v, 2)}" for o, v in res.items())
            + ".",
            "",
        ]
    lines += ["## Indices", ""] + markdown_indices(result)
    lines += [
        "## Files",
        "",
        "samples.parquet (factor values and every output with its standard error, one row per study), "
        "indices.parquet / indices.csv, figures/indices.html (tornado charts), figures/scatter_*.html (output against "
        "each factor); PNG copies beside them.",
    ] + notes
    path = out / "report.md"
    atomic_write_bytes(path, ("\n".join(lines) + "\n").encode())
    return path
