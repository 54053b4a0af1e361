"""Sweep: a series of studies in angle of attack or sweep angle, their footprints and PDFs
overlaid (thesis figures 3.8, 3.20), shown case by case as they finish."""

from __future__ import annotations

import re

import pandas as pd
import streamlit as st

from icecore import plots
from icecore.specs import StudySpec
from icecore.stats import fit_binormal, fit_normal
from icecore.ui.serve import format_duration, offline_commands
from pages import _cache as cache
from pages import _display as display
from pages import _run as runner
from pages import _session as session
from pages import _spec_form as spec_form

PARAMS = {
    "Angle of attack": ("flow", "aoa_deg", "AOA", "0, 5, 10, 13"),
    "Leading-edge sweep": ("wing", "sweep_deg", "sweep", "0, 15, 30, 45"),
}

st.title("Parameter sweep")
spec = session.current_spec()
st.caption("Base case: " + session.case_caption(spec))

c = st.columns([2, 3, 2])
param = c[0].radio("Vary", list(PARAMS), key="sweep_param", horizontal=True)
section, field, short, default_values = PARAMS[param]
text = c[1].text_input(
    f"Values of {param.lower()} (deg, comma separated)",
    value=default_values,
    key=f"sweep_values_{field}",
)
n_case = c[2].number_input(
    "Trajectories per case", value=int(spec.n_trajectories), step=100, key="sweep_n"
)


def parse_values(text: str) -> list[float]:
    parts = [p for p in re.split(r"[,\s;]+", text.strip()) if p]
    if not parts:
        raise ValueError("Enter at least one value, e.g. 0, 5, 10.")
    out = []
    for p in parts:
        try:
            out.append(float(p))
        except ValueError:
            raise ValueError(f"{p!r} is not a number.") from None
    if len(out) > 12:
        raise ValueError(f"{len(out)} values: a sweep takes at most 12.")
    return list(dict.fromkeys(out))


def case_spec(value: float) -> StudySpec:
    data = spec.model_dump()
    data[section][field] = value
    data["n_trajectories"] = int(n_case)
    return StudySpec(**{**data, "inlet": None})


try:
    values = parse_values(text)
except ValueError as exc:
    display.user_error(exc)
    st.stop()

cases: dict[str, StudySpec] = {}
for v in values:
    try:
        cases[f"{short} {v:g}°"] = case_spec(v)
    except spec_form.USER_ERRORS as exc:
        st.error(f"{short} {v:g}°: {exc}", icon=":material/error:")

todo = [cs for cs in cases.values() if cache.study_key(cs) not in cache.STUDIES]
proj = cache.COST.many(
    todo,
    is_new_flow=lambda s: cache.is_new_flow(s) or cache.is_new_field(s),
    is_tabulated=cache.is_tabulated,
)
budget = cache.run_budget_s()
st.caption(
    f"{len(cases)} cases, {len(todo)} not run yet on this server: projected {format_duration(proj.total_s)} "
    f"at this server's measured pace"
    + ("" if budget is None else f" · cap {format_duration(budget)} a run")
    + "."
)
run = st.button(
    "Run sweep",
    type="primary",
    key="btn_run_sweep",
    icon=":material/play_arrow:",
    disabled=not cases,
)
runner.cancelled_note()
if (
    run
    and cases
    and runner.over_budget(
        spec.replace(n_trajectories=int(n_case), inlet=None),
        proj,
        "sweep",
        what=f"this sweep of {len(cases)} cases",
        commands=offline_commands(
            runner.SPEC_FILE,
            kind="sweep",
            n=int(n_case),
            **{("aoa" if field == "aoa_deg" else "sweep"): values},
        ),
    )
):
    run = False
if run and cases:
    done: dict[str, object] = {}
    total = len(cases)
    bar = st.progress(0.0, text="Sweep: starting…")
    status = st.status(f"Running {total} cases of {int(n_case):,} pieces…", expanded=True)
    live = st.empty()
    cancel_slot = st.empty()
    cancel_slot.button(
        "Cancel",
        key="btn_cancel_sweep",
        icon=":material/cancel:",
        help="Stop between chunks; the cases already finished stay cached, the one running is dropped.",
        on_click=runner._mark_cancelled,
    )
    for k, (label, cs) in enumerate(cases.items()):

        def cb(d: int, n: int, k=k, label=label) -> None:
            bar.progress(
                min(1.0, (k + (d / n if n else 1.0)) / total),
                text=f"Sweep: {label}, {d:,} of {n:,} pieces (case {k + 1} of {total})",
            )

        try:
            res, hit = cache.run_study(
                cs,
                cb,
                note=lambda text, k=k, label=label: bar.progress(
                    k / total, text=f"Sweep: {label}: {text}"
                ),
            )
        except spec_form.USER_ERRORS as exc:
            status.error(f"{label}: {exc}")
            continue
        if res is None:  # cancelled
            break
        done[label] = res
        cnt = res.outcome_counts()
        status.write(
            f"**{label}**: {cnt['crossed']} crossed, {cnt['struck']} struck"
            + (" (from the cache)" if hit else f" in {res.timings.get('total_s', 0):.1f} s")
        )
        if len(done) < total:
            live.plotly_chart(plots.footprint_figure(done, wing=cs.wing), key=f"fig_sweep_live_{k}")
    status.update(
        label=f"Sweep finished: {len(done)} of {total} cases", state="complete", expanded=False
    )
    bar.empty()
    live.empty()
    cancel_slot.empty()
    st.session_state["sweep"] = {
        "param": param,
        "cases": {lbl: cache.study_key(cases[lbl]) for lbl in done},
    }

sweep = st.session_state.get("sweep")
if not sweep:
    st.info(
        "Press **Run sweep** to run one study per value; each case is cached, so re-running a value is instant."
    )
    st.stop()

results = {}
for label, key in sweep["cases"].items():
    try:
        results[label] = cache.study_by_key(key)
    except KeyError:
        pass
if not results:
    st.warning("The sweep's studies have left the cache: run it again.")
    st.stop()
if sweep["param"] != param:
    st.caption(f"Showing the last sweep ({sweep['param'].lower()}).")

first = next(iter(results.values()))
display.show_figure(
    plots.footprint_figure(results, wing=first.spec.wing),
    key="fig_sweep_footprints",
    download_name="sweep_footprints",
)
left, right = st.columns(2)
with left:
    display.show_figure(
        plots.pdf_figure(
            {k: r.plane_coordinates()[0] for k, r in results.items()}, axis="y", fit=False
        ),
        key="fig_sweep_pdf_y",
        download_name="sweep_pdf_y",
    )
with right:
    display.show_figure(
        plots.pdf_figure(
            {k: r.plane_coordinates()[1] for k, r in results.items()}, axis="z", fit=False
        ),
        key="fig_sweep_pdf_z",
        download_name="sweep_pdf_z",
    )

rows = []
for label, r in results.items():
    y, z = (display.finite(a) for a in r.plane_coordinates())
    cnt = r.outcome_counts()
    row = {
        "case": label,
        "pieces": len(r.footprints),
        "crossed": cnt["crossed"],
        "struck": cnt["struck"],
    }
    try:
        f = fit_normal(y)
        row.update({"Y mean (m)": f.mean, "Y std (m)": f.std})
    except ValueError:
        pass
    try:
        b = fit_binormal(z)
        if b.function1 is not None:
            row.update({"Z fn 1 mean (m)": b.function1.mean, "Z fn 1 std (m)": b.function1.std})
        if b.function2 is not None:
            row.update({"Z fn 2 mean (m)": b.function2.mean, "Z fn 2 std (m)": b.function2.std})
    except ValueError:
        pass
    rows.append(row)
table = pd.DataFrame(rows)
st.dataframe(
    table,
    hide_index=True,
    column_config={
        c: st.column_config.NumberColumn(format="%.3f") for c in table.columns if "(m)" in c
    },
)
st.download_button(
    "Sweep table (CSV)",
    data=table.to_csv(index=False),
    file_name="sweep.csv",
    mime="text/csv",
    on_click="ignore",
    key="dl_sweep_csv",
    icon=":material/table:",
)
