"""Run control on a page: the "Run study" button with its progress bar, which result a
page shows (the current spec's, or this session's last one marked stale), and the sample
of trajectory paths of the trajectories page."""

from __future__ import annotations

import time
from dataclasses import fields as dc_fields
from dataclasses import replace

import numpy as np
import streamlit as st

from icecore.specs import StudySpec, dumps_toml
from icecore.ui.serve import Flight, format_bytes, format_duration, offline_commands

from . import _cache as cache
from ._cache import study_key

SPEC_FILE = "icecore_study.toml"


def budget_message(what: str, proj, budget_s: float) -> str:
    """Why a run does not start on the server (markdown)."""
    return (
        f"**Not started: {what} is projected to take about {format_duration(proj.total_s)} on this "
        f"server**, over its cap of {format_duration(budget_s)} a run ({proj.describe()}). "
        "The server is shared: run it on your own machine or on a Dask cluster with the spec below, "
        "or lower N, raise dt, or use the fast velocity model. "
        "(The cap is `ICECORE_RUN_BUDGET_S` or `run_budget_s` in `.streamlit/secrets.toml`; "
        "`ICECORE_SINGLE_USER=1` lifts it on a server of your own.)"
    )


def show_offline(
    spec: StudySpec, key: str, commands: list[tuple[str, str]], extra: dict | None = None
) -> None:
    """The offline commands and the spec (and any ``extra`` files) as downloads."""
    for what, cmd in commands:
        st.caption(what.capitalize() + ":")
        st.code(cmd, language="bash")
    cols = st.columns(1 + len(extra or {}))
    cols[0].download_button(
        f"Study spec ({SPEC_FILE})",
        data=dumps_toml(spec),
        file_name=SPEC_FILE,
        mime="application/toml",
        on_click="ignore",
        key=f"dl_offline_{key}",
        icon=":material/download:",
    )
    for col, (name, text) in zip(cols[1:], (extra or {}).items()):
        col.download_button(
            name,
            data=text,
            file_name=name,
            mime="application/toml",
            on_click="ignore",
            key=f"dl_offline_{key}_{name}",
            icon=":material/download:",
        )


def over_budget(
    spec: StudySpec, proj, key: str, what: str = "this study", commands=None, extra=None
) -> bool:
    """Show the budget message and the offline route when ``proj`` is over the server's
    cap; True if so (the caller then does not start the run)."""
    budget = cache.run_budget_s()
    if not proj.over(budget):
        return False
    st.warning(budget_message(what, proj, budget), icon=":material/timer_off:")
    show_offline(spec, key, commands or offline_commands(SPEC_FILE), extra)
    return True


def _mark_cancelled() -> None:
    st.session_state["run_cancelled"] = True


def cancelled_note() -> None:
    """Say so once when this session's last run was cancelled."""
    if st.session_state.pop("run_cancelled", False):
        st.info("Run cancelled: nothing of it was kept.", icon=":material/cancel:")


def follow(flight: Flight, label: str, cancel_key: str):
    """Show a flight's queue place and progress with a Cancel button until it ends;
    returns its result (None when cancelled)."""
    t0 = time.perf_counter()
    slot = st.empty()
    bar = st.progress(0.0, text=f"{label}: starting…")
    with slot:
        st.button(
            "Cancel",
            key=cancel_key,
            icon=":material/cancel:",
            help="Stop the run between chunks; nothing of it is kept.",
            on_click=_mark_cancelled,
        )

    def update(f: Flight) -> None:
        el = time.perf_counter() - t0
        if f.queued:
            bar.progress(0.0, text=f"{label}: {cache.queue_text(f)}")
        elif f.progress[1]:
            d, n = f.progress
            bar.progress(f.fraction(), text=f"{label}: {d:,} of {n:,} ({el:.1f} s)")
        else:
            bar.progress(0.0, text=f"{label}: {f.stage} ({el:.1f} s)")

    try:
        return cache.wait(flight, update)
    finally:
        bar.empty()
        slot.empty()


def run_with_bar(spec: StudySpec, label: str = "Flying ice pieces", cancel_key: str = "btn_cancel"):
    """Run (or fetch) a study with its queue place, progress bar and Cancel button;
    remembers it as this session's last.  None when it was cancelled."""
    t0 = time.perf_counter()
    key = study_key(spec)
    res = cache.cached_study(spec)
    hit = res is not None
    if not hit:
        flight = cache.start_study(spec)
        res = follow(flight, label, cancel_key)
        if res is None:
            return None
        if not flight.info.get("stored", key in cache.STUDIES):
            st.session_state["oversize_study"] = (key, res)
    st.session_state["last_study"] = key
    runs = st.session_state.setdefault("session_runs", [])
    if key not in runs:
        runs.append(key)
    st.session_state["last_run_s"] = (
        0.0 if hit else res.timings.get("total_s", time.perf_counter() - t0)
    )
    return res


def _lookup(key: str):
    try:
        return cache.study_by_key(key)
    except KeyError:
        big = st.session_state.get("oversize_study")
        if big and big[0] == key:
            return big[1]
        raise


def study_to_show(spec: StudySpec):
    """(result, is_current): the study of the current spec if this session has run it,
    else this session's last study (stale), else (None, False)."""
    ss = st.session_state
    key = study_key(spec)
    for k in ([key] if key in ss.get("session_runs", ()) else []) + (
        [ss["last_study"]] if ss.get("last_study") else []
    ):
        try:
            return _lookup(k), k == key
        except KeyError:
            continue
    return None, False


def run_controls(spec: StudySpec, key: str):
    """The "Run study" button with its projected cost, the budget check, the queue and
    progress, and the result to show (or None)."""
    proj = cache.projection(spec)
    budget = cache.run_budget_s()
    cols = st.columns([1, 3])
    with cols[0]:
        clicked = st.button("Run study", type="primary", key=key, icon=":material/play_arrow:")
    with cols[1]:
        cached = study_key(spec) in cache.STUDIES
        est = (
            "already run on this server: it comes back at once"
            if cached
            else f"projected {format_duration(proj.total_s)} at this server's measured pace"
            + (
                " (with the new flow's solve and its fast-field table)"
                if proj.flows
                else " (with its new fast-field table)"
                if proj.tables
                else ""
            )
        )
        cap = (
            " · single-user server: no run cap"
            if budget is None
            else f" · cap {format_duration(budget)} a run"
        )
        st.caption(f"Releases {spec.n_trajectories:,} pieces: {est}{cap}.")
    cancelled_note()
    if clicked:
        if over_budget(spec, proj, key):
            return None
        res = run_with_bar(spec, cancel_key=f"{key}_cancel")
        if res is not None:
            secs = st.session_state.get("last_run_s", 0.0)
            st.toast(
                f"{res.spec.n_trajectories:,} pieces "
                + (f"in {secs:.1f} s" if secs else "from the cache"),
                icon=":material/check:",
            )
    res, current = study_to_show(spec)
    if res is None:
        st.info(
            "Press **Run study** to release the pieces and collect their footprints on the plane.",
            icon=":material/info:",
        )
    elif not current:
        st.warning(
            "The results below are for the previous parameters: press **Run study** to update them.",
            icon=":material/history:",
        )
    big = st.session_state.get("oversize_study")
    if res is not None and big and big[1] is res:
        st.warning(
            f"This study's footprints ({format_bytes(res.footprints.memory_usage(deep=True).sum())}) are larger than "
            f"the server's whole study cache ({format_bytes(cache.STUDIES.budget_bytes)}): they are shown to you "
            "only, not kept on the server. Download them (Parquet or CSV, below) to keep them.",
            icon=":material/database:",
        )
    return res


# --------------------------------------------------------------------------------------
# trajectory samples
# --------------------------------------------------------------------------------------
def _concat_batches(parts: list):
    """One BatchResult from chunks (paths padded to the longest)."""
    from icecore.particle.trajectory import BatchResult

    m = max(int(p.paths.shape[1]) for p in parts)
    out = {}
    for f in dc_fields(BatchResult):
        vals = [getattr(p, f.name) for p in parts]
        if f.name == "paths":
            vals = [
                np.pad(v, ((0, 0), (0, m - v.shape[1]), (0, 0)), constant_values=np.nan)
                for v in vals
            ]
        out[f.name] = np.concatenate(vals, axis=0)
    return BatchResult(**out)


def trajectory_sample(spec: StudySpec, n_paths: int, chunk: int = 10):
    """Paths of the study's first ``n_paths`` pieces (the same initial conditions as the
    study), every ~0.5 ms, with a progress bar; cached on the spec and n_paths.  Runs
    through the server's run gate; None when over the run budget (the message is shown)
    or cancelled."""
    every = max(1, int(round(5e-4 / spec.dt)))
    key = (
        study_key(
            spec.replace(n_trajectories=max(1, int(n_paths)))
            if spec.n_trajectories != n_paths
            else spec
        )
        + f"#paths{every}"
    )
    try:
        return cache.RESULTS.get(key)
    except KeyError:
        pass
    proj = cache.COST.study(
        spec,
        new_flow=cache.is_new_flow(spec),
        new_field=cache.is_new_field(spec),
        tabulated=cache.is_tabulated(spec),
        pieces=n_paths,
        paths=True,
    )
    if over_budget(spec, proj, "paths", what=f"this sample of {n_paths} paths"):
        return None

    def work(flight: Flight):
        from icecore.montecarlo.runner import fly_pieces

        flight.stage = "solving the flow"
        sol = cache.flow_of(spec, spinner=False)
        cache.prepare_field(spec, sol, note=lambda text: setattr(flight, "stage", text))
        parts = []
        for start in range(0, n_paths, chunk):
            if flight.cancel.is_set():
                return None
            stop = min(n_paths, start + chunk)
            _, b = fly_pieces(spec, start, stop, sol, paths=True, record_every=every)
            used = int(b.path_length.max()) if b.n else 0
            parts.append(replace(b, paths=np.ascontiguousarray(b.paths[:, :used])))
            flight.report(stop, n_paths)
        batch = _concat_batches(parts)
        cache.RESULTS.put(key, batch)
        return batch

    cancelled_note()
    flight = cache.FLIGHTS.start(key, work, label=f"paths n={n_paths}")
    return follow(flight, "Flying the sample of trajectories", cancel_key="btn_cancel_paths")
