"""Statistics: P(Y) and P(Z) for several N with their fits (thesis figures 3.12, 3.16),
ECDF against the fitted CDF with the KS test (3.13, 3.17), and the convergence of the mean
and variance with their confidence bands (3.14-3.15, 3.18-3.19)."""

from __future__ import annotations

import pandas as pd
import streamlit as st

from icecore import plots
from pages import _aircraft_study as ac_study
from pages import _cache as cache
from pages import _display as display
from pages import _run as run
from pages import _session as session

st.title("Statistics of the footprint")
spec = ac_study.chosen_spec(session.current_spec(), "statistics")
st.caption(ac_study.caption(spec) if spec.aircraft is not None else session.case_caption(spec))

res = run.run_controls(spec, key="btn_run_statistics")
if res is None:
    st.stop()

n = len(res.footprints)
s = cache.stats_of(res, cache.convergence_ns(n))

y, z = res.plane_coordinates()
choices = sorted({m for m in (50, 200, 500, 1000, 5000) if m <= n} | {n})
ns = st.multiselect(
    "Study sizes N to compare (the first N pieces)",
    choices,
    default=choices[-3:],
    key="stats_ns",
    format_func=lambda m: f"N = {m:,}",
)
ns = sorted(ns) or [n]
st.caption(
    f"{s['n_crossed']:,} of {s['n_pieces']:,} pieces crossed the plane; the fits use those. Function 1 of P(Z) is below "
    "the wing plane (z < 0), function 2 above it."
)

st.subheader("Probability densities")
left, right = st.columns(2)
with left:
    display.show_figure(
        plots.pdf_figure({f"N = {m:,}": y[:m] for m in ns}, axis="y"),
        key="fig_pdf_y",
        download_name="pdf_y",
    )
with right:
    display.show_figure(
        plots.pdf_figure({f"N = {m:,}": z[:m] for m in ns}, axis="z"),
        key="fig_pdf_z",
        download_name="pdf_z",
    )

st.subheader("Fitted distributions and Kolmogorov–Smirnov tests")
left, right = st.columns(2)
with left:
    if s["normal_y"] is not None:
        display.show_figure(
            plots.ecdf_figure(y, s["normal_y"], s["ks_y"], "Y, spanwise (m)"),
            key="fig_ecdf_y",
            download_name="ecdf_y",
        )
with right:
    if s["binormal_z"] is not None:
        display.show_figure(
            plots.ecdf_figure(z, s["binormal_z"], s["ks_z"], "Z, vertical (m)"),
            key="fig_ecdf_z",
            download_name="ecdf_z",
        )

rows = []
if s["normal_y"] is not None:
    f, k = s["normal_y"], s["ks_y"]
    rows.append(
        {
            "distribution": "P(Y): normal",
            "n": f.n,
            "weight": 1.0,
            "mean (m)": f.mean,
            "variance (m²)": f.var,
            "KS D": k.statistic if k else None,
            "d 0.05": k.critical if k else None,
            "KS": ("passed" if k.passed else "rejected") if k else "–",
        }
    )
b = s["binormal_z"]
if b is not None:
    for label, comp, w in (
        ("function1", b.function1, b.weight1),
        ("function2", b.function2, b.weight2),
    ):
        if comp is None:
            continue
        k = s["ks_z"].get(label)
        rows.append(
            {
                "distribution": f"P(Z): {label.replace('function', 'function ')}",
                "n": comp.n,
                "weight": w,
                "mean (m)": comp.mean,
                "variance (m²)": comp.var,
                "KS D": k.statistic if k else None,
                "d 0.05": k.critical if k else None,
                "KS": ("passed" if k.passed else "rejected") if k else "–",
            }
        )
if rows:
    st.dataframe(
        pd.DataFrame(rows),
        hide_index=True,
        column_config={
            "mean (m)": st.column_config.NumberColumn(format="%.4f"),
            "variance (m²)": st.column_config.NumberColumn(format="%.4f"),
            "weight": st.column_config.NumberColumn(format="%.3f"),
            "KS D": st.column_config.NumberColumn(format="%.4f"),
            "d 0.05": st.column_config.NumberColumn(format="%.4f"),
        },
    )

st.subheader("Convergence with N")
left, right = st.columns(2)
with left:
    display.show_figure(
        plots.convergence_figure(s["convergence_y"], "mean", coordinate="Y"),
        key="fig_conv_y_mean",
        download_name="convergence_y_mean",
    )
    display.show_figure(
        plots.convergence_figure(s["convergence_y"], "var", coordinate="Y"),
        key="fig_conv_y_var",
        download_name="convergence_y_var",
    )
with right:
    display.show_figure(
        plots.convergence_figure(s["convergence_z"], "mean", coordinate="Z"),
        key="fig_conv_z_mean",
        download_name="convergence_z_mean",
    )
    display.show_figure(
        plots.convergence_figure(s["convergence_z"], "var", coordinate="Z"),
        key="fig_conv_z_var",
        download_name="convergence_z_var",
    )

req = s["n_required"]
rrows = [
    {
        "quantity": name.replace("_", " "),
        "samples for ±0.01 (mean)": r.n_mean,
        "samples for ±0.01 (variance)": r.n_var,
        "std (m)": r.s,
    }
    for name, r in req.items()
    if r is not None
]
if rrows:
    st.markdown(
        "**Crossing samples needed** for 95 % half-widths below 0.01 m (mean) and 0.01 m² (variance), from this study's spread:"
    )
    st.dataframe(pd.DataFrame(rrows), hide_index=True)
for note in s["notes"]:
    st.caption(f"Note: {note}")
