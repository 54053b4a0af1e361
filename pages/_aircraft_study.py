"""An ice study past the whole aircraft (issue 17) in the app: the Aircraft page's form (the
shed surface, a station or a shed line with its distribution, N, the collection plane),
its results (outcomes and ingestion per engine with 95 % intervals, impact energies, the
3D hit map), and the choice between the sidebar's wing study and this one on the
Footprint and Statistics pages.

The study takes the sidebar's flow, plate, sampling, time step and seed; it runs through
the same cache, budget and queue as every study (:mod:`pages._run`), and the flow it flies
through is the one the Aircraft page solved (:func:`pages._aircraft_flow.flow_key`).
"""

from __future__ import annotations

import streamlit as st

from icecore import plots
from icecore.specs import AircraftSpec, ShedLineSpec, ShedSpec, SpecError, StudySpec, loads_toml

from . import _cache as cache
from . import _display as display

#: ``st.session_state`` key of the TOML of this session's last aircraft study.
LAST = "ac_study_toml"
WING_STUDY, AIRCRAFT_STUDY = "Wing (sidebar)", "Aircraft (Aircraft page)"
STATION, LINE = "Span station", "Shed line"
#: Default pieces of an aircraft study (a first look; each piece flies past every body).
DEFAULT_N = 20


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
    how = c[1].radio("Release", [STATION, LINE], horizontal=True, key="ac_st_how")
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
            start = c[0].number_input(
                "Line from (m)", 0.0, float(span), round(0.2 * span, 3), key="ac_st_y0"
            )
            end = c[1].number_input(
                "Line to (m)", 0.0, float(span), round(0.8 * span, 3), key="ac_st_y1"
            )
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
        t_end = c[3].number_input("t_end (s)", 0.01, 100.0, 0.5, key="ac_st_tend")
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
