"""Whole-aircraft figures: Cp on every component, loads per component, impacts."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import plotly.graph_objects as go

from icecore.plots._common import _edge_trace, _equal_scene, _footprints, _layout, _series_color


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
