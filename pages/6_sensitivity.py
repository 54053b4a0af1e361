"""Sensitivity: a Morris screening of the sidebar's study over chosen uncertain factors
(icecore's documented default set, ranges editable), with progress, the indices as tornado
charts and each output against each factor.  Every sample is a study with the same piece
seed (common random numbers); the dummy factor, which enters nothing, marks the noise floor."""

from __future__ import annotations

import time

import pandas as pd
import streamlit as st

from icecore.sensitivity import (
    default_factors,
    loads_factors,
    n_runs,
    run_sensitivity,
    sensitivity_outputs,
)
from icecore.sensitivity.design import make_design
from icecore.sensitivity.report import OUTPUT_LABELS, indices_figure, indices_table, scatter_figure
from icecore.sensitivity.studies import sample_specs
from icecore.specs import dumps_toml
from icecore.ui.serve import format_duration, offline_commands
from pages import _cache as cache
from pages import _display as display
from pages import _run as runner
from pages import _session as session
from pages import _spec_form as spec_form

#: Factors ticked at first: the model constants and the release (one flow for all samples).
START = [
    "k_dm",
    "cn_scale",
    "cp_offset",
    "contact_distance",
    "shed_offset",
    "angle_range",
    "speed_range",
    "dummy",
]
FACTORS_FILE = "icecore_factors.toml"

st.title("Sensitivity (Morris screening)")
spec = session.current_spec()
st.caption("Base case: " + session.case_caption(spec))

try:
    defaults = default_factors()
except (
    spec_form.USER_ERRORS
) as exc:  # a sidebar spec the shipped ranges do not fit is checked below
    display.user_error(exc)
    st.stop()

table = pd.DataFrame(
    [
        {
            "use": f.name in START,
            "factor": f.name,
            "spec field": f.path,
            "low": f.low,
            "high": f.high,
            "what": f.description,
        }
        for f in defaults
    ]
)
st.markdown(
    "Factors and ranges (uniform). AOA and speed change the flow: each of their levels solves and tabulates a new flow."
)
edited = st.data_editor(
    table,
    key="sa_factors",
    hide_index=True,
    disabled=["factor", "spec field", "what"],
    column_config={
        "use": st.column_config.CheckboxColumn("use"),
        "low": st.column_config.NumberColumn(format="%.4g"),
        "high": st.column_config.NumberColumn(format="%.4g"),
    },
)
c = st.columns(3)
r = int(
    c[0].number_input(
        "Morris trajectories r", min_value=2, max_value=50, value=4, step=1, key="sa_r"
    )
)
levels = int(c[1].selectbox("Grid levels", [4, 6, 8], index=0, key="sa_levels"))
pieces = int(
    c[2].number_input(
        "Pieces per study",
        min_value=10,
        max_value=int(max(10, spec.n_trajectories)),
        value=int(min(200, spec.n_trajectories)),
        step=50,
        key="sa_pieces",
    )
)

chosen = edited[edited["use"]]
factors = None
text = ""
try:
    base = spec.replace(n_trajectories=pieces)
    if len(chosen) < 2:
        raise ValueError("Tick at least two factors.")
    text = "".join(
        f'[factors.{row.factor}]\npath = "{row["spec field"]}"\nlow = {float(row.low)!r}\nhigh = {float(row.high)!r}\n\n'
        for _, row in chosen.iterrows()
    )
    factors = loads_factors(text, base)
except spec_form.USER_ERRORS as exc:
    display.user_error(exc)

runs = n_runs("morris", r, len(chosen))
proj = None
if factors is not None:
    try:
        design = make_design(factors, "morris", r, levels=levels)
        proj = cache.COST.many(
            sample_specs(base, factors, design.X),
            is_new_flow=lambda s: cache.is_new_flow(s) or cache.is_new_field(s),
            is_tabulated=cache.is_tabulated,
        )
    except spec_form.USER_ERRORS as exc:
        display.user_error(exc)
        factors = None
budget = cache.run_budget_s()
st.caption(
    f"{runs} studies of {pieces:,} pieces ({r} trajectories × {len(chosen) + 1} points), piece seed {spec.seed} in all"
    + (
        ""
        if proj is None
        else f": projected {format_duration(proj.total_s)} at this server's measured pace"
        + (f" ({proj.flows} distinct flows)" if proj.flows > 1 else "")
    )
    + ("" if budget is None else f" · cap {format_duration(budget)} a run")
    + "."
)
go = st.button(
    "Run screening",
    type="primary",
    key="btn_run_sensitivity",
    icon=":material/play_arrow:",
    disabled=factors is None,
)
runner.cancelled_note()
if (
    go
    and factors is not None
    and runner.over_budget(
        base,
        proj,
        "sensitivity",
        what=f"this screening of {runs} studies",
        commands=offline_commands(
            runner.SPEC_FILE,
            kind="sensitivity",
            factors_file=FACTORS_FILE,
            r=r,
            levels=levels,
            pieces=pieces,
        ),
        extra={FACTORS_FILE: text},
    )
):
    go = False


class _ServerFlows:
    """The screening's flows from the server's byte-bounded flow cache (each new flow's
    table built, and counted, there)."""

    def put(self, spec, sol) -> None:
        pass

    def get(self, spec):
        sol = cache.flow_of(spec, spinner=False)
        cache.prepare_field(spec, sol)
        return sol


if go and factors is not None:
    t0 = time.perf_counter()

    def work(flight):
        flight.stage = "solving the flow"
        _ServerFlows().get(base)
        flight.stage = "running the studies"
        try:
            return run_sensitivity(
                base,
                factors,
                "morris",
                r,
                levels=levels,
                progress=flight.report,
                cancel=flight.cancel,
                flow_cache=_ServerFlows(),
                report=False,
            )
        except RuntimeError:
            if flight.cancel.is_set():
                return None  # cancelled between studies
            raise

    flight = cache.FLIGHTS.start(
        "sensitivity:" + dumps_toml(base) + text + f"|r={r}|levels={levels}",
        work,
        label=f"screening of {runs} studies",
    )
    try:
        res = runner.follow(flight, "Screening (studies)", cancel_key="btn_cancel_sensitivity")
    except spec_form.USER_ERRORS as exc:
        display.user_error(exc)
        st.stop()
    if res is not None:
        st.session_state["sensitivity"] = res
        st.success(f"{runs} studies in {time.perf_counter() - t0:.0f} s.")

res = st.session_state.get("sensitivity")
if res is None:
    st.info("Press **Run screening** to run one study per design point and rank the factors.")
    st.stop()

outs = [o for o in sensitivity_outputs(spec) if o in set(res.indices["output"])]
display.show_figure(
    indices_figure(res, outputs=outs), key="fig_sa_indices", download_name="sensitivity_indices"
)
st.caption(
    "mu*: mean absolute elementary effect, here divided by the output's standard deviation over the design so that "
    "outputs compare; error bars: 95 % bootstrap interval. The dummy factor enters nothing: with common random numbers "
    "its index is exactly 0, so any index is the factor's own effect at this N."
)
idx = indices_table(res)
st.dataframe(idx, hide_index=True, key="sa_table")
st.download_button(
    "Indices (CSV)",
    data=idx.to_csv(index=False),
    file_name="sensitivity_indices.csv",
    mime="text/csv",
    on_click="ignore",
    key="dl_sa_csv",
    icon=":material/table:",
)
out = st.selectbox(
    "Output against each factor",
    outs,
    format_func=lambda o: OUTPUT_LABELS.get(o, o),
    key="sa_scatter_output",
)
display.show_figure(
    scatter_figure(res, out), key="fig_sa_scatter", download_name=f"sensitivity_{out}"
)
