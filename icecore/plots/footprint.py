"""Footprint figures: where the plates cross the plane, and their density."""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go

from icecore.plots._common import (
    OUTCOME_COLORS,
    _add_inlet,
    _add_wing_outline,
    _counts,
    _equal_axes,
    _footprints,
    _layout,
    _plane_x,
    _results_mapping,
    _series_color,
    _wing_plane_outline,
    _wing_spec_of,
)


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
        fig.update_layout(legend=dict(orientation="v", x=0.01, y=0.99))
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
