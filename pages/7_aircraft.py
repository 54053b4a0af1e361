"""Aircraft: the panel flow about a whole aircraft (a preset, an uploaded AircraftSpec TOML or
an uploaded surface mesh) at the sidebar's flow, its Cp on every component in 3D and the
loads per component; then an ice study past it: outcomes and ingestion per engine with 95 %
intervals, the 3D hit map, and along a shed line the spanwise risk map."""

from __future__ import annotations

import hashlib
import time

import streamlit as st

from icecore import plots
from icecore.specs import dumps_toml
from icecore.ui.serve import format_duration
from pages import _aircraft_flow as aircraft
from pages import _aircraft_study as ac_study
from pages import _cache as cache
from pages import _display as display
from pages import _run as run
from pages import _session as session

SOURCE_PRESET, SOURCE_SPEC, SOURCE_MESH = "Preset", "Spec file (TOML)", "Mesh file"
SPEC_FILE = "icecore_aircraft.toml"
ss = st.session_state

st.title("Whole aircraft")
spec = session.current_spec()
flow = spec.flow
st.caption(
    f"Flow from the sidebar: {flow.speed:g} m/s, AOA {flow.aoa_deg:g}°, ρ {flow.density:g} kg/m³, "
    f"solver {flow.solver}. One panel solution over every component: lifting surfaces with their "
    "Kutta wakes, fuselage, through-flow nacelles (docs/aircraft.md)."
)

# ----------------------------------------------------------------------------- the body
source = st.radio(
    "Aircraft from", [SOURCE_PRESET, SOURCE_SPEC, SOURCE_MESH], horizontal=True, key="ac_source"
)
body = None
if source == SOURCE_PRESET:
    label = st.selectbox("Preset", list(aircraft.PRESETS), key="ac_preset")
    body = aircraft.preset_body(label)
elif source == SOURCE_SPEC:
    up = st.file_uploader(
        "Aircraft spec (TOML with an [AircraftSpec] table; download a preset's to start from)",
        type=["toml"],
        key="ac_spec_upload",
    )
    if up is None:
        st.info("Upload an aircraft spec to solve it.", icon=":material/upload_file:")
        st.stop()
    try:
        body = aircraft.spec_body(up.name, up.getvalue())
    except aircraft.USER_ERRORS as exc:
        st.error(f"{up.name}: {exc}", icon=":material/error:")
        st.stop()
else:
    c = st.columns(5)
    units = c[0].selectbox("Units of the file", ["m", "cm", "mm", "in", "ft"], key="ac_mesh_units")
    te = c[1].selectbox(
        "Trailing edges",
        ["auto", "detect", "marked", "none"],
        key="ac_mesh_te",
        help="auto: the file's marked trailing-edge lines, else detected from sharp edges "
        "pointing downstream; none: a non-lifting body (no wake).",
    )
    fix = c[2].checkbox(
        "Fix normals", key="ac_mesh_fix", help="Reorient inconsistent or inward panels."
    )
    area = c[3].number_input(
        "Reference area (m²)", min_value=1e-6, value=1.0, step=1.0, key="ac_mesh_area"
    )
    chord = c[4].number_input(
        "Reference chord (m)", min_value=1e-6, value=1.0, step=0.1, key="ac_mesh_chord"
    )
    up = st.file_uploader(
        f"Closed surface mesh ({', '.join(aircraft.MESH_TYPES)}; at most "
        f"{aircraft.MAX_MESH_BYTES / 1e6:g} MB and {aircraft.MAX_MESH_PANELS:,} panels; "
        "one component per region)",
        type=aircraft.MESH_TYPES,
        key="ac_mesh_upload",
    )
    if up is None:
        st.info("Upload a closed surface mesh to solve it.", icon=":material/upload_file:")
        st.stop()
    try:
        body = aircraft.mesh_body(
            up.name,
            up.getvalue(),
            units=units,
            trailing_edges=None if te == "none" else te,
            fix_normals=fix,
            area=float(area),
            chord=float(chord),
        )
    except aircraft.USER_ERRORS as exc:
        st.error(f"{up.name}: {exc}", icon=":material/error:")
        st.stop()

if body.spec is not None:
    st.download_button(
        f"This aircraft's spec ({SPEC_FILE})",
        data=dumps_toml(body.spec),
        file_name=SPEC_FILE,
        mime="application/toml",
        on_click="ignore",
        key="dl_ac_spec",
        icon=":material/download:",
    )

try:
    if aircraft.is_new_mesh(body):
        with st.spinner("Meshing the aircraft and uniting its components…", show_time=True):
            mesh = aircraft.mesh_of(body)
    else:
        mesh = aircraft.mesh_of(body)
except aircraft.USER_ERRORS as exc:
    st.error(f"{body.label}: {exc}", icon=":material/error:")
    st.stop()

names = list(mesh.component_names)
n_te = 0 if mesh.trailing_edge is None else len(mesh.trailing_edge.upper)
st.caption(
    f"**{body.label}**: {mesh.n_panels:,} panels, {len(names)} "
    f"component{'s' if len(names) != 1 else ''} "
    f"({', '.join(names)}), {n_te} trailing-edge segments."
)

# ----------------------------------------------------------------------------- the solve
key = aircraft.flow_key(body, flow)
budget = cache.run_budget_s()
solved = key in cache.FLOWS
# another angle of attack or speed of a geometry solved here combines from its basis
combined = not solved and aircraft.has_basis(body, flow)
proj = 0.0 if combined else cache.COST.panel_solve_s(mesh.n_panels, flow)
method = "iterative (GMRES)" if cache.COST.iterative(mesh.n_panels, flow) else "dense LU"
cols = st.columns([1, 3])
clicked = cols[0].button("Solve", type="primary", key="btn_ac_solve", icon=":material/play_arrow:")
cols[1].caption(
    (
        "Already solved on this server: it comes back at once"
        if solved
        else "Solved on this server at another flow: this one combines from it at once"
        if combined
        else f"Projected {format_duration(proj)} ({method}) at this server's measured pace"
    )
    + (
        " · single-user server: no run cap."
        if budget is None
        else f" · cap {format_duration(budget)} a run."
    )
)

if clicked and not solved:
    if budget is not None and proj > budget:
        st.warning(
            f"**Not started: this solve is projected to take about {format_duration(proj)} on this "
            f"server**, over its cap of {format_duration(budget)} a run. Solve it on your own "
            "machine (below), or coarsen the mesh. (`ICECORE_RUN_BUDGET_S`; "
            "`ICECORE_SINGLE_USER=1` lifts the cap on a server of your own.)",
            icon=":material/timer_off:",
        )
        st.code(aircraft.python_snippet(body, flow, SPEC_FILE), language="python")
        st.stop()
    flight = aircraft.start_solve(body, flow, mesh)
    t0 = time.perf_counter()
    bar = st.progress(0.0, text="Solving the panel flow: starting…")

    def update(f) -> None:
        el = time.perf_counter() - t0
        if f.queued:
            bar.progress(0.0, text=f"Solving the panel flow: {cache.queue_text(f)}")
        else:
            bar.progress(
                min(0.95, el / max(proj, 1e-3)),
                text=f"Solving the panel flow: {f.stage} ({el:.0f} s of ~{format_duration(proj)})",
            )

    try:
        sol = cache.wait(flight, update)
    except aircraft.USER_ERRORS as exc:
        bar.empty()
        st.error(f"{body.label}: {exc}", icon=":material/error:")
        st.stop()
    bar.empty()
    if sol is not None:
        if not flight.info.get("stored", key in cache.FLOWS):
            ss["ac_oversize"] = (key, sol)
        st.toast(f"Solved {mesh.n_panels:,} panels in {time.perf_counter() - t0:.1f} s")
if clicked:
    ss["ac_last"] = key


def _lookup(k):
    hit = cache.FLOWS.peek(k)
    if hit is not None:
        return cache.FLOWS.get(k)
    big = ss.get("ac_oversize")
    return big[1] if big and big[0] == k else None


sol = _lookup(key)
current = sol is not None
if sol is None and ss.get("ac_last"):
    sol = _lookup(ss["ac_last"])
if sol is None:
    st.info("Press **Solve** to solve the panel flow about this aircraft.", icon=":material/info:")
    st.stop()
if not current:
    st.warning(
        "The results below are for the previous aircraft or flow: press **Solve** to update them.",
        icon=":material/history:",
    )

# ----------------------------------------------------------------------------- results
shown_key = key if current else ss["ac_last"]
loads = sol.component_loads()
m = st.columns(5)
m[0].metric(
    "CL (Kutta–Joukowski)",
    f"{sol.cl_kutta_joukowski:.4f}",
    help="Lift from the circulation of every wake, on the reference area.",
)
m[1].metric(
    "CDi (Trefftz plane)",
    f"{sol.cdi_trefftz:.5f}",
    help="Induced drag from the far wake of every lifting surface.",
)
m[2].metric(
    "CL (pressure)",
    f"{loads.loc['total', 'CL']:.4f}",
    help="Integrated wall pressures of every component.",
)
m[3].metric(
    "CM (pressure)", f"{loads.loc['total', 'CM']:.4f}", help="About the moment reference point."
)
m[4].metric("Panels", f"{sol.mesh.n_panels:,}")
st.caption(
    f"Reference: area {loads.attrs.get('area', 1.0):g} m², chord {loads.attrs.get('chord', 1.0):g} m, "
    f"moment about {tuple(round(v, 4) for v in loads.attrs.get('moment_ref', (0, 0, 0)))} m · "
    f"solved in {sum(sol.timings.values()):.1f} s · {cache.FLOWS.summary()}"
)

sol_names = list(sol.mesh.component_names)
tag = hashlib.sha1(repr(shown_key).encode()).hexdigest()[:10]
chosen = st.multiselect(
    "Components to draw (or click them in the legend)",
    sol_names,
    default=sol_names,
    key=f"ac_components_{tag}",
)
if chosen:
    fig = cache.RESULTS.get_or_compute(
        ("aircraft figure", shown_key, tuple(chosen)),
        lambda: plots.aircraft_cp_figure(sol, components=chosen),
    )
    display.show_figure(fig, key="fig_aircraft_cp", download_name="aircraft_cp")
else:
    st.info("Pick at least one component to draw.")

st.subheader("Loads per component")
st.dataframe(
    loads,
    column_config={
        c: st.column_config.NumberColumn(c, format="%.5f") for c in ("CL", "CD", "CY", "CM")
    },
)
display.show_figure(
    plots.component_loads_figure(loads), key="fig_aircraft_loads", download_name="aircraft_loads"
)
st.download_button(
    "Loads (CSV)",
    data=loads.to_csv(),
    file_name="aircraft_loads.csv",
    mime="text/csv",
    on_click="ignore",
    key="dl_ac_loads",
    icon=":material/download:",
)

# ----------------------------------------------------------------------------- ice study
st.header("Ice past the aircraft")
if body.spec is None:
    st.info(
        "An ice study needs the aircraft as a spec (a preset or a spec file): a mesh file "
        "names no lifting surface to shed from.",
        icon=":material/info:",
    )
    st.stop()
st.caption(
    "Pieces shed from a lifting surface's leading edge fly through this flow and strike a "
    "component, are ingested by an engine, or cross the plane. The "
    "sidebar gives the plate, the random initial conditions, dt and the seed."
)
ac_spec = ac_study.form(body.spec, spec)
if ac_spec is None:
    st.stop()
ac_res = run.run_controls(ac_spec, key="btn_ac_study")
if ac_res is None:
    st.stop()
if ac_res.spec.aircraft is not None:
    ac_study.remember(ac_res.spec)
    ac_sol = cache.FLOWS.peek(cache.flow_key_of(ac_res.spec))
    st.caption(ac_study.caption(ac_res.spec))
    ac_study.results(ac_res, ac_sol)
