"""An ice study past the whole aircraft in the app: the Aircraft page's form (the shed
surface, a shed line with its distribution, by default the surface's whole leading edge,
or one station; N; the collection plane), its results (outcomes and ingestion per
engine with 95 % intervals, impact energies, along a shed line the risk map against
station and the leading edge coloured by risk in 3D, the 3D hit map), and the choice
between the sidebar's wing study and this one on the Footprint and Statistics pages.

The study takes the sidebar's flow, plate, sampling, time step and seed; it runs through
the same cache, budget and queue as every study (:mod:`pages._run`), and the flow it flies
through is the one the Aircraft page solved (:func:`pages._aircraft_flow.flow_key`).
"""

from __future__ import annotations

import streamlit as st

from icecore import plots
from icecore.specs import AircraftSpec, ShedLineSpec, ShedSpec, SpecError, StudySpec, loads_toml
from icecore.specs.study import default_shed_line

from . import _cache as cache
from . import _display as display

#: ``st.session_state`` key of the TOML of this session's last aircraft study.
LAST = "ac_study_toml"
WING_STUDY, AIRCRAFT_STUDY = "Wing (sidebar)", "Aircraft (Aircraft page)"
STATION, LINE = "Span station", "Shed line"
#: Default pieces of the page's study along the whole leading edge: 100 a tenth of the span
#: (a risk map of 10 bins reads a probability of 5 % to within about +-5 points), and on
#: ``aft_engine_jet()`` after Solve 39 s on a busy shared 2-core machine (set-up, first
#: fills and flights; 46-82 s click to idle in a real browser there), under the server's
#: default cap of 120 s.  The library's default is twice that (``AIRCRAFT_N_TRAJECTORIES``),
#: for intervals about 1.4 times narrower.
DEFAULT_N = 1000
#: Default longest flight of the page's study, s (a piece reaches the fan faces in a tenth).
DEFAULT_T_END = 0.5
#: Default station bins of the risk map.
DEFAULT_BINS = 10


def shed_names(ac: AircraftSpec) -> list[str]:
    """The names ``ShedSpec.surface`` takes for the aircraft's lifting surfaces (``_l``:
    the port copy or half of a mirrored one)."""
    out = []
    for c in ac.surfaces:
        if c.mirror:
            out += [f"{c.name}_r", f"{c.name}_l"]
        else:
            out += [c.name, f"{c.name}_l"] if c.wing.mirror else [c.name]
    return out


def default_plane_x(ac: AircraftSpec) -> float:
    """The fan faces of the most downstream engine, or 5 m behind the aircraft's first
    lifting surface's root leading edge without an engine."""
    fans = [n.position[0] + n.fan_depth for n in ac.nacelles]
    if fans:
        return float(round(max(fans), 3))
    return float(ac.surfaces[0].position[0] + 5.0) if ac.surfaces else 10.0


def form(ac: AircraftSpec, base: StudySpec) -> StudySpec | None:
    """The study form; the validated StudySpec, or None after showing why it is not valid."""
    names = shed_names(ac)
    if not names:
        st.info("This aircraft has no lifting surface to shed ice from.", icon=":material/info:")
        return None
    c = st.columns(4)
    surface = c[0].selectbox("Shed from", names, key="ac_st_surface")
    span = ac.component(surface).wing.span
    how = c[1].radio(
        "Release",
        [LINE, STATION],
        horizontal=True,
        key="ac_st_how",
        help="Shed line: pieces all along the leading edge, by default the whole of it "
        "(root, outside the fuselage, to tip), with a risk map against station; span "
        "station: every piece from one station.",
    )
    n = c[2].number_input("Pieces N", 1, 10_000, DEFAULT_N, key="ac_st_n")
    plane_x = c[3].number_input(
        "Plane x (m)",
        value=default_plane_x(ac),
        step=0.1,
        key="ac_st_plane",
        help="The collection plane: pieces that pass every body cross it.",
    )
    c = st.columns(4)
    sampling = base.sampling
    try:
        if how == STATION:
            y = c[0].number_input(
                "Span station (m)",
                0.0,
                float(span),
                round(0.4 * span, 3),
                key="ac_st_y",
                help="Along the surface's own span, root to tip.",
            )
            shed = ShedSpec(surface=surface, span_y=float(y), offset=base.shed.offset)
        else:
            lo, hi = whole_edge(ac, surface)
            start = c[0].number_input(
                "Line from (m)",
                0.0,
                float(span),
                lo,
                key="ac_st_y0",
                help="Span station along the surface, root to tip (default: where its "
                "leading edge leaves the fuselage).",
            )
            end = c[1].number_input("Line to (m)", 0.0, float(span), hi, key="ac_st_y1")
            dist = c[2].selectbox(
                "Distribution along it",
                ["uniform", "normal", "triangular"],
                key="ac_st_dist",
                help="normal: truncated to the line, mean at its middle, sd a quarter of its "
                "length; triangular: peak at its middle.",
            )
            line = ShedLineSpec(start=float(start), end=float(end), distribution=dist)
            shed = ShedSpec(surface=surface, line=line, offset=base.shed.offset)
            sampling = sampling.replace(span_jitter=0.0)
        t_end = c[3].number_input("t_end (s)", 0.01, 100.0, DEFAULT_T_END, key="ac_st_tend")
        models = ["fast", "exact"]
        model = c[3].selectbox(
            "Velocity field",
            models,
            index=models.index(base.velocity_model),
            key="ac_st_model",
            help="fast: the tabulated field (built once per flow, plane and release line); "
            "exact: the panel sum at every step (slower per piece, nothing to build).",
        )
        return StudySpec(
            velocity_model=model,
            aircraft=ac,
            flow=base.flow,
            plate=base.plate,
            sampling=sampling,
            shed=shed,
            plane_x=float(plane_x),
            n_trajectories=int(n),
            seed=base.seed,
            dt=base.dt,
            t_end=float(t_end),
            contact_distance=base.contact_distance,
        )
    except SpecError as exc:
        st.error(str(exc), icon=":material/error:")
        return None


def whole_edge(ac: AircraftSpec, surface: str) -> tuple[float, float]:
    """The stations of a lifting surface's whole leading edge outside every fuselage.

    Parameters
    ----------
    ac : AircraftSpec
    surface : str
        A name of :func:`shed_names` (a mirrored surface's halves share their stations).

    Returns
    -------
    (float, float)
        The first and last station, m, root to tip
        (:func:`icecore.specs.study.default_shed_line`), or 0.2-0.8 of the span when the
        whole edge lies inside a body.
    """
    name = surface[:-2] if surface.endswith(("_r", "_l")) else surface
    line = default_shed_line(ac, surface) or default_shed_line(ac, name)
    if line is not None:
        return float(line.start), float(line.end)
    span = ac.component(surface).wing.span
    return round(0.2 * span, 3), round(0.8 * span, 3)


def page_default(ac: AircraftSpec, base: StudySpec) -> StudySpec:
    """The study the page's form gives when nothing in it is changed.

    Parameters
    ----------
    ac : AircraftSpec
    base : StudySpec
        The sidebar's study: its flow, plate, sampling, velocity model, dt, seed and
        contact distance.

    Returns
    -------
    StudySpec
        :data:`DEFAULT_N` pieces uniformly along the first lifting surface's whole
        leading edge (:func:`whole_edge`), the plane at the aftmost fan face
        (:func:`default_plane_x`), ``t_end`` :data:`DEFAULT_T_END`.
    """
    surface = shed_names(ac)[0]
    lo, hi = whole_edge(ac, surface)
    return StudySpec(
        velocity_model=base.velocity_model,
        aircraft=ac,
        flow=base.flow,
        plate=base.plate,
        sampling=base.sampling.replace(span_jitter=0.0),
        shed=ShedSpec(
            surface=surface, line=ShedLineSpec(start=lo, end=hi), offset=base.shed.offset
        ),
        plane_x=default_plane_x(ac),
        n_trajectories=DEFAULT_N,
        seed=base.seed,
        dt=base.dt,
        t_end=DEFAULT_T_END,
        contact_distance=base.contact_distance,
    )


def remember(spec: StudySpec) -> None:
    """Offer this study on the Footprint and Statistics pages."""
    from icecore.specs import dumps_toml

    st.session_state[LAST] = dumps_toml(spec)


def chosen_spec(base: StudySpec, key: str) -> StudySpec:
    """On the Footprint and Statistics pages: the sidebar's wing study, or (once this
    session has run one on the Aircraft page) a choice of it or the aircraft study."""
    text = st.session_state.get(LAST)
    if not text:
        return base
    pick = st.radio("Study", [WING_STUDY, AIRCRAFT_STUDY], horizontal=True, key=f"study_pick_{key}")
    return loads_toml(text, StudySpec) if pick == AIRCRAFT_STUDY else base


def caption(spec: StudySpec) -> str:
    """One line saying what an aircraft study is."""
    from icecore.ui.display import case_line

    return case_line(spec)


def results(res, sol) -> None:
    """Outcomes and ingestion per engine with their 95 % intervals, impact energies and
    the 3D hit map of a finished aircraft study (``sol``: the flow it flew through)."""
    counts = res.outcome_counts()
    n = len(res.footprints)
    m = st.columns(4)
    m[0].metric("Pieces", f"{n:,}")
    for col, name in zip(m[1:], ("crossed", "struck", "ingested")):
        col.metric(
            name.capitalize(),
            f"{counts.get(name, 0):,}",
            f"{100 * counts.get(name, 0) / max(n, 1):.1f} %",
            delta_color="off",
            delta_arrow="off",
        )
    risk = cache.RESULTS.get_or_compute(
        ("aircraft risk", cache.study_key(res.spec)), lambda: res.risk()
    )
    pct = {c: st.column_config.NumberColumn(c, format="percent") for c in ("p", "low", "high")}
    st.subheader("Ingestion per engine")
    st.caption(
        "k of n released pieces ingested (through the fan face or the inner lip), with the "
        "95 % Wilson interval (statsmodels)."
    )
    st.dataframe(risk.ingestion, hide_index=True, column_config=pct, key="ac_ingestion")
    st.subheader("Outcomes per component")
    st.dataframe(risk.outcomes, hide_index=True, column_config=pct, key="ac_outcomes")
    if len(risk.energy):
        st.caption("Impact energies (J), ½ m v² at the strike")
        st.dataframe(risk.energy, hide_index=True, key="ac_energy")
    if res.spec.shed.line is not None:
        along_line(res, sol)
    st.subheader("Hit map")
    by = st.radio(
        "Colour", ["energy", "count"], horizontal=True, key="ac_hit_colour",
        format_func=lambda v: "impact energy" if v == "energy" else "impacts per panel",
    )  # fmt: skip
    if sol is None:
        st.info("The flow of this study is no longer cached: press **Solve** to draw it.")
        return
    fig = cache.figure_of(res, f"hit map|{by}", lambda: plots.impact_figure(res, sol, color=by))
    display.show_figure(fig, key="fig_ac_hits", download_name="aircraft_hit_map")
    st.caption(
        "This study is also on the **Footprint** and **Statistics** pages: pick "
        f"“{AIRCRAFT_STUDY}” there."
    )


def _pair_label(pair: tuple[str, str]) -> str:
    q, c = pair
    return f"{q}, any component" if c == "all" else f"{q}: {c}"


def along_line(res, sol) -> None:
    """The risk map of a study shed along a line (probability against station with the
    95 % bands) and the leading edge coloured by risk on the aircraft in 3D."""
    spec = res.spec
    st.subheader("Risk along the shed line")
    c = st.columns([1, 3])
    bins = int(
        c[0].number_input(
            "Station bins",
            1,
            50,
            DEFAULT_BINS,
            key="ac_risk_bins",
            help="Equal bins along the shed line; each piece counts in the bin of its "
            "release station.",
        )
    )
    line = spec.shed.line
    per_bin = spec.n_trajectories / bins
    c[1].caption(
        f"{spec.n_trajectories:,} pieces along {line.start:g}-{line.end:g} m "
        f"({line.distribution}): about {per_bin:,.0f} a bin. Each bin's probability per "
        "piece shed there, with its 95 % Wilson interval (the band)."
    )
    key = cache.study_key(spec)
    table = cache.RESULTS.get_or_compute(
        ("station risk", key, bins), lambda: res.risk(by="station", bins=bins)
    )
    surface = spec.shed_surface_name
    fig = cache.figure_of(
        res,
        f"risk map|{bins}",
        lambda: plots.risk_map_figure(
            table,
            title=f"Risk along the leading edge of {surface}",
            station_label=f"span station on {surface}",
        ),
    )
    display.show_figure(fig, key="fig_ac_risk_map", download_name="aircraft_risk_map")
    st.download_button(
        "Risk by station (CSV)",
        data=table.to_csv(index=False),
        file_name="risk_by_station.csv",
        mime="text/csv",
        on_click="ignore",
        key="dl_ac_risk",
        icon=":material/download:",
    )
    pairs = list(dict.fromkeys(zip(table["quantity"], table["component"], strict=True)))
    first = ("ingested", "all") if ("ingested", "all") in pairs else pairs[0]
    pair = st.selectbox(
        "Colour the leading edge by",
        pairs,
        index=pairs.index(first),
        format_func=_pair_label,
        key="ac_edge_pair",
    )
    if sol is None:
        st.info("The flow of this study is no longer cached: press **Solve** to draw it in 3D.")
        return
    q, comp = pair
    with st.spinner("Drawing the leading edge…"):
        edge = cache.figure_of(
            res,
            f"edge risk|{bins}|{q}|{comp}",
            lambda: plots.leading_edge_risk_figure(
                res, q, None if comp == "all" else comp, flow=sol, table=table
            ),
        )
    display.show_figure(edge, key="fig_ac_edge_risk", download_name="aircraft_edge_risk")
