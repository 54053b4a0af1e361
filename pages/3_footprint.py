"""Footprint: where the pieces cross the plane, with the wing outline (thesis figures
3.8-3.9, 3.20-3.21), the density P(Y, Z) as a heat map and a surface (figure 3.11), and
the engine inlet with the ingestion probability."""

from __future__ import annotations

import streamlit as st

from icecore import plots
from icecore.specs import dumps_toml
from icecore.stats import ingestion_probability
from pages import _aircraft_study as ac_study
from pages import _cache as cache
from pages import _display as display
from pages import _run as run
from pages import _session as session

st.title("Footprint on the collection plane")
spec = ac_study.chosen_spec(session.current_spec(), "footprint")
on_aircraft = spec.aircraft is not None
st.caption(ac_study.caption(spec) if on_aircraft else session.case_caption(spec))

res = run.run_controls(spec, key="btn_run_footprint")
if res is None:
    st.stop()

counts = res.outcome_counts()
n = len(res.footprints)
cols = st.columns(5)
cols[0].metric("Pieces", f"{n:,}")
cols[1].metric(
    "Crossed the plane",
    f"{counts['crossed']:,}",
    f"{100 * counts['crossed'] / max(n, 1):.1f} %",
    delta_color="off",
    delta_arrow="off",
)
cols[2].metric(
    "Struck" if res.spec.aircraft is not None else "Struck the wing",
    f"{counts['struck']:,}",
    f"{100 * counts['struck'] / max(n, 1):.1f} %",
    delta_color="off",
    delta_arrow="off",
)
if res.spec.aircraft is not None:
    cols[3].metric(
        "Ingested / time-out",
        f"{counts.get('ingested', 0):,} / {counts['timeout']:,}",
        help="Ingested by an engine (its risk table with 95 % intervals is on the Aircraft page).",
    )
else:
    cols[3].metric("Time-out / diverged", f"{counts['timeout']:,} / {counts['diverged']:,}")
inlet = spec.inlet
if inlet is not None:
    y, z = res.plane_coordinates()
    ing = ingestion_probability(y, z, inlet.y, inlet.z, inlet.radius)
    cols[4].metric(
        "Ingestion probability",
        display.fmt_pct(ing.p),
        f"95 % {ing.method}: {100 * ing.low:.1f}–{100 * ing.high:.1f} %",
        delta_color="off",
        delta_arrow="off",
        help=f"{ing.k} of {ing.n} pieces cross the plane inside the inlet disc (pieces that struck the wing count as not ingested).",
    )
else:
    cols[4].metric(
        "Run time",
        f"{res.timings.get('total_s', 0.0):.1f} s",
        help="Flow solve, flow-field tabulation (first run of a wing, flow and plane) and trajectories, when the study ran.",
    )

# the wing's outline at the plane; an aircraft study draws none
outline = res.spec.wing if res.spec.aircraft is None else None
display.show_figure(
    cache.figure_of(
        res,
        f"footprint|{inlet.model_dump_json() if inlet is not None else ''}",
        lambda: plots.footprint_figure(
            res,
            wing=outline if outline is not None else False,
            inlet=inlet if inlet is not None else False,
        ),
    ),
    key="fig_footprint",
    download_name="footprint",
)

y, z = res.plane_coordinates()
crossed = display.finite(y).size
if crossed >= 3:
    left, right = st.columns(2)
    try:
        with left:
            display.show_figure(
                cache.figure_of(
                    res,
                    "density_heatmap",
                    lambda: plots.density_figure(y, z, "heatmap", wing=outline),
                ),
                key="fig_density_heat",
                download_name="density_heatmap",
            )
        with right:
            # a 3D surface takes the browser about as long to draw as the rest of the page
            # together, so it is drawn when asked for
            if st.toggle(
                "P(Y, Z) as a 3D surface",
                key="tog_density_surface",
                help="The same density as the heat map, drawn as a surface you can turn.",
            ):
                display.show_figure(
                    cache.figure_of(
                        res, "density_surface", lambda: plots.density_figure(y, z, "surface")
                    ),
                    key="fig_density_surface",
                    download_name="density_surface",
                )
    except ValueError as exc:
        display.user_error(exc)
else:
    st.info(f"Only {crossed} pieces crossed the plane: a density needs at least 3.")

st.subheader("Downloads")
d = st.columns(3)
body = "aircraft" if res.spec.aircraft is not None else f"sweep{res.spec.wing.sweep_deg:g}"
stem = f"footprints_aoa{res.spec.flow.aoa_deg:g}_{body}_n{n}"
d[0].download_button(
    "Footprints (CSV)",
    data=lambda: res.footprints.to_csv(index=False),
    file_name=f"{stem}.csv",
    mime="text/csv",
    on_click="ignore",
    key="dl_csv",
    icon=":material/table:",
)
d[1].download_button(
    "Footprints (Parquet)",
    data=lambda: display.parquet_bytes(res.footprints),
    file_name=f"{stem}.parquet",
    mime="application/vnd.apache.parquet",
    on_click="ignore",
    key="dl_parquet",
    icon=":material/database:",
)
d[2].download_button(
    "Study spec (TOML)",
    data=dumps_toml(res.spec if inlet is None else res.spec.replace(inlet=inlet.model_dump())),
    file_name=f"{stem}.toml",
    mime="application/toml",
    on_click="ignore",
    key="dl_study_toml",
    icon=":material/description:",
)
with st.expander("Footprint table (one row per piece)"):
    st.dataframe(cache.table_of(res), hide_index=True, height=300)
