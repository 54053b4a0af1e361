"""Trajectories: a sample of the study's pieces flown with their paths kept, in 3D and in
the XZ and YZ views (thesis figures 3.5-3.6); struck pieces dashed orange."""

from __future__ import annotations

import streamlit as st

from icecore import plots
from pages import _cache as cache
from pages import _display as display
from pages import _run as run
from pages import _session as session
from pages import _spec_form as spec_form

st.title("Trajectories")
spec = session.current_spec()
st.caption(session.case_caption(spec))

n_max = min(100, spec.n_trajectories)
n = st.slider(
    "Pieces to draw (the study's first ones: the same initial conditions as its footprint)",
    1,
    max(2, n_max),
    min(30, n_max),
    key="traj_n",
    disabled=n_max < 2,
)
n = min(n, n_max)
try:
    batch = run.trajectory_sample(spec, n)
    if batch is None:  # over the run budget (the message is shown) or cancelled
        st.stop()
    sol = cache.flow_of(spec)
except spec_form.USER_ERRORS as exc:
    display.user_error(exc)
    st.stop()

names = list(batch.outcome_names)
cols = st.columns(4)
for col, outcome in zip(cols, ("crossed", "struck", "timeout", "diverged")):
    col.metric(
        outcome.capitalize() if outcome != "struck" else "Struck the wing", names.count(outcome)
    )

display.show_figure(
    plots.trajectories_figure(sol, batch, "3d", max_paths=n, plane_x=spec.plane_x),
    key="fig_traj_3d",
    download_name="trajectories_3d",
)
left, right = st.columns(2)
with left:
    display.show_figure(
        plots.trajectories_figure(sol, batch, "xz", max_paths=n, plane_x=spec.plane_x),
        key="fig_traj_xz",
        download_name="trajectories_xz",
    )
with right:
    display.show_figure(
        plots.trajectories_figure(sol, batch, "yz", max_paths=n),
        key="fig_traj_yz",
        download_name="trajectories_yz",
    )
st.caption(
    f"Paths recorded every {max(1, round(5e-4 / spec.dt)) * spec.dt * 1000:.2g} ms of flight; "
    "a cross marks where a piece struck the wing, a dot where it crossed the plane."
)
