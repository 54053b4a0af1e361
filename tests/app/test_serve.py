"""The app as a shared server (:mod:`icecore.ui.serve` and its use by the pages): projected
cost and the run budget, the run gate's queue, one flight per study however many ask,
Cancel between chunks with nothing cached, and caches bounded in bytes."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import icecore as ic
from icecore.ui.serve import ByteLRU, CostModel, Flights, RunGate, deep_nbytes, offline_commands

ROOT = Path(__file__).resolve().parents[2]
FOOTPRINT = "pages/3_footprint.py"


# ----------------------------------------------------------------------------- sizes
def test_deep_nbytes_counts_arrays_and_frames():
    a = np.zeros((1000, 3))
    df = pd.DataFrame({"x": np.arange(500.0), "o": pd.Categorical(["a", "b"] * 250)})
    assert deep_nbytes(a) == 24_000
    assert deep_nbytes(df) == int(df.memory_usage(deep=True).sum())
    both = deep_nbytes({"a": a, "b": [a, df]})  # one array referenced twice counts once
    assert 24_000 + df.memory_usage(deep=True).sum() <= both < 24_000 + 2 * 24_000


def test_flow_solution_size_includes_what_is_cached_on_it(kernels):
    sol = ic.solve_flow(ic.WingSpec.thesis_mesh(), ic.FlowSpec())
    arrays = sol.sigma.nbytes + sol.mu.nbytes + sol.mesh.corners.nbytes
    before = deep_nbytes(sol)
    assert before >= arrays
    sol.field_tables()  # cached on the solution, as the fast-field table is
    assert deep_nbytes(sol) > before


# ----------------------------------------------------------------------------- cache
def test_byte_lru_evicts_least_recently_used_and_refuses_oversize():
    c = ByteLRU("t", budget_bytes=10_000, sizeof=len)
    for k in "abcd":
        assert c.put(k, b"x" * 3000)
    assert c.keys() == ["b", "c", "d"] and c.nbytes == 9000  # "a" (oldest) evicted
    c.get("b")  # a use: "c" is now the least recently used
    c.put("e", b"x" * 3000)
    assert c.keys() == ["d", "b", "e"]
    assert not c.put("big", b"x" * 10_001) and "big" not in c  # larger than the budget
    assert c.nbytes <= c.budget_bytes and c.refused == 1


def test_byte_lru_refresh_evicts_an_entry_that_grew():
    c = ByteLRU("t", budget_bytes=100, sizeof=len)
    c.put("a", [0] * 40)
    c.put("b", [0] * 40)
    c.peek("b").extend([0] * 30)  # b grows in place (a flow gaining its field table)
    c.refresh("b")
    assert c.keys() == ["b"] and c.nbytes == 70


def test_byte_lru_computes_a_missing_key_once():
    c = ByteLRU("t", budget_bytes=1e6)
    calls = []

    def compute():
        calls.append(1)
        time.sleep(0.2)
        return np.zeros(10)

    threads = [threading.Thread(target=c.get_or_compute, args=("k", compute)) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(calls) == 1 and "k" in c


# ----------------------------------------------------------------------------- cost
def test_projection_of_the_largest_study_is_far_over_the_default_cap():
    cost = CostModel()
    big = ic.StudySpec(n_trajectories=ic.specs.MAX_TRAJECTORIES)
    p = cost.study(big)
    assert p.over(120.0) and p.total_s > 3600  # hours, not minutes
    small = cost.study(ic.StudySpec(), new_flow=False, new_field=False)
    assert not small.over(120.0) and small.flows == 0
    assert not p.over(None)  # single-user: no cap
    # a 10x smaller dt is 10x the steps
    fine = cost.study(ic.StudySpec(dt=2e-5), new_flow=False, new_field=False)
    assert fine.trajectories_s == pytest.approx(10 * small.trajectories_s)
    # a new flow adds its solve and (fast model) its table's set-up and first fills
    new = cost.study(ic.StudySpec())
    parts = cost.flow_s(ic.StudySpec()) + cost.field_s(ic.StudySpec()) + cost.fill_s(ic.StudySpec())
    assert new.total_s == pytest.approx(small.total_s + parts)
    assert new.flows == 1 and "panel solve" in new.describe()
    # a cached flow whose field is new: its set-up and fills, no solve; a tabulated
    # geometry (another AOA of a cached basis): its fills alone
    field = cost.study(ic.StudySpec(), new_flow=False, new_field=True)
    assert field.flows == 0 and field.flow_s == 0 and "panel solve" not in field.describe()
    assert field.total_s == pytest.approx(
        small.total_s + cost.field_s(ic.StudySpec()) + cost.fill_s(ic.StudySpec())
    )
    fills = cost.study(ic.StudySpec(), new_flow=False, new_field=True, tabulated=True)
    assert fills.total_s == pytest.approx(small.total_s + cost.fill_s(ic.StudySpec()))
    assert cost.solve(ic.StudySpec()).total_s == pytest.approx(cost.flow_s(ic.StudySpec()))
    # the exact model has no table
    exact = ic.StudySpec(velocity_model="exact")
    assert cost.field_s(exact) == cost.fill_s(exact) == 0.0


def test_cost_model_learns_the_servers_pace():
    cost = CostModel()
    spec = ic.StudySpec()
    cost.learn_study(spec, trajectories_s=10.0, steps_total=100_000, mean_t=0.03)
    assert cost.fast_step_s == pytest.approx(1e-4)
    assert cost.steps_per_piece(spec) == pytest.approx(0.03 / spec.dt, rel=1e-6)
    cost.learn_study(spec, trajectories_s=10.0, steps_total=10, mean_t=0.03)  # too small
    assert cost.fast_step_s == pytest.approx(1e-4)
    # the fills are not flights: a first run's fills are learned apart, per panel
    cost.learn_study(spec, 10.0, 100_000, 0.03, fill_s=4.0, new_field=True)
    assert cost.fast_step_s == pytest.approx(6e-5)
    assert cost.fill_s(spec) == pytest.approx(4.0)
    # an aircraft's paces are its own: learning one leaves the wing's as they were
    ac = ic.StudySpec(aircraft=ic.AircraftSpec.small_wing_body())
    before = cost.step_s(ac)
    cost.learn_study(ac, 20.0, 100_000, 0.03)
    assert cost.fast_step_s == pytest.approx(6e-5)
    assert cost.step_s(ac) == pytest.approx(2e-4) != before  # per step, per panel inside
    cost.learn_flow(ac, field_s=7.0)
    assert cost.field_s(ac) == pytest.approx(7.0) and cost.field_s(spec) != pytest.approx(7.0)


def test_offline_commands_name_the_spec_and_the_scheduler():
    cmds = dict(offline_commands("s.toml"))
    assert "icecore run s.toml --out results" in cmds.values()
    sweep = [c for _, c in offline_commands("s.toml", kind="sweep", aoa=[0, 5], n=500)]
    assert any(
        c.startswith("icecore sweep s.toml --aoa 0 5 -n 500 --scheduler tcp://") for c in sweep
    )
    sens = [
        c
        for _, c in offline_commands(
            "s.toml", kind="sensitivity", factors_file="f.toml", r=4, levels=4, pieces=200
        )
    ]
    assert sens[0].startswith("icecore sensitivity s.toml --factors f.toml --method morris -n 4")


# ----------------------------------------------------------------------------- sharing
def test_run_gate_queues_first_come_first_served_and_reports_positions():
    gate = RunGate(1)
    assert gate.acquire("a")
    positions = {"b": [], "c": []}
    order = []

    def wait(name):
        gate.acquire(name, on_position=positions[name].append, poll_s=0.02)
        order.append(name)
        time.sleep(0.05)
        gate.release()

    tb = threading.Thread(target=wait, args=("b",))
    tb.start()
    time.sleep(0.1)
    tc = threading.Thread(target=wait, args=("c",))
    tc.start()
    time.sleep(0.1)
    assert gate.waiting == 2 and positions["b"][-1] == 1 and positions["c"][-1] == 2
    gate.release()
    tb.join(5)
    tc.join(5)
    assert order == ["b", "c"] and gate.running == 0
    # cancelled while queued: leaves the queue without a slot
    assert gate.acquire("x")
    stop = threading.Event()
    stop.set()
    assert not gate.acquire("y", cancel=stop) and gate.waiting == 0
    gate.release()


def test_one_flight_per_key_and_cancel_when_the_last_watcher_leaves():
    flights = Flights(RunGate(1))
    calls = []
    go = threading.Event()

    def work(flight):
        calls.append(1)
        while not go.is_set():
            if flight.cancel.is_set():
                return None
            time.sleep(0.01)
        return "done"

    a = flights.start("k", work)
    b = flights.start("k", work)
    assert a is b and a.watchers == 2
    flights.leave(a)  # one session leaves: the other still waits, the run goes on
    assert not a.cancel.is_set()
    go.set()
    assert a.done.wait(5) and a.result == "done" and calls == [1]
    go.clear()
    c = flights.start("k", work)  # the finished flight is gone: a new one
    assert c is not a
    flights.leave(c)  # the only watcher leaves: cancelled
    assert c.done.wait(5) and c.cancelled and c.result is None
    assert flights.in_flight() == []


def test_cancel_stops_a_study_between_chunks_and_caches_nothing(kernels):
    from pages import _cache as cache

    spec = ic.StudySpec.model_validate(
        {
            "wing": {"n_chord": 18, "n_span": 5},
            "n_trajectories": 1280,  # 20 chunks of 64
            "dt": 1e-3,
            "seed": 777,
            "velocity_model": "exact",
        }
    )
    key = cache.study_key(spec)
    cache.STUDIES.pop(key)
    flight = cache.start_study(spec)
    deadline = time.monotonic() + 120
    while flight.progress[0] == 0 and time.monotonic() < deadline:  # first chunk done
        time.sleep(0.01)
    t0 = time.perf_counter()
    cache.FLIGHTS.leave(flight)
    assert flight.done.wait(60)
    stopped_s = time.perf_counter() - t0
    assert flight.cancelled and flight.result is None and flight.error is None
    assert flight.progress[0] < spec.n_trajectories  # stopped before the end
    assert key not in cache.STUDIES  # no partial result in the shared cache
    assert cache.GATE.running == 0
    print(f"stopped {stopped_s:.2f} s after Cancel, at {flight.progress[0]} pieces")


def test_what_every_session_draws_of_a_study_is_converted_once(kernels):
    """A cached study's figures and footprint table are converted once for all sessions:
    a figure's ``to_dict`` (what ``st.plotly_chart`` sends) is shared and equals a fresh
    figure's, the Arrow table holds the footprints exactly, both are counted in bytes, and
    a spec's study key is its TOML, computed once per spec object."""
    import gc

    import pyarrow as pa

    from icecore import plots
    from icecore.specs import dumps_toml
    from pages import _cache as cache

    spec = ic.StudySpec.model_validate(
        {"wing": {"n_chord": 18, "n_span": 5}, "n_trajectories": 12, "dt": 1e-3, "seed": 41}
    )
    res = ic.run_study(spec, progress=False)
    key = cache.study_key(spec)
    assert key == dumps_toml(spec) and cache.study_key(spec) is key  # memo, same text
    with_inlet = spec.replace(inlet={"y": 1.0, "z": 0.0, "radius": 0.3})
    assert cache.study_key(with_inlet) == key  # the inlet is post-processing only
    assert cache.study_key(spec.replace(seed=42)) != key
    cache.STUDIES.put(key, res)
    try:
        fig = cache.figure_of(res, "test-footprint", lambda: plots.footprint_figure(res))
        assert isinstance(fig, cache.SharedFigure)
        assert cache.figure_of(res, "test-footprint", lambda: None) is fig
        assert fig.to_dict() is fig.to_dict()  # one conversion, shared
        assert fig.to_dict() == plots.footprint_figure(res).to_dict()
        assert cache._result_nbytes(fig) == 2 * len(fig.to_json())

        table = cache.table_of(res)
        assert isinstance(table, pa.Table) and cache.table_of(res) is table
        pd.testing.assert_frame_equal(table.to_pandas(), res.footprints, check_exact=True)
        assert cache._result_nbytes(table) == table.nbytes > 0
    finally:
        cache.STUDIES.pop(key)
    # not cached: built afresh, nothing kept
    assert cache.table_of(res) is res.footprints
    n = len(cache._KEYS)
    cache.study_key(spec.replace(seed=43))  # its spec is gone at once: so is its entry
    gc.collect()
    assert len(cache._KEYS) <= n


# ----------------------------------------------------------------------------- pages
def _footprint(app):
    at = app()
    at.switch_page(FOOTPRINT).run()
    return at


def test_largest_study_returns_at_once_with_the_budget_message(app, monkeypatch):
    from pages import _cache as cache

    monkeypatch.delenv("ICECORE_SINGLE_USER", raising=False)
    monkeypatch.delenv("ICECORE_RUN_BUDGET_S", raising=False)
    at = _footprint(app)
    at.number_input(key="in_study_n_trajectories").set_value(ic.specs.MAX_TRAJECTORIES).run()
    t0 = time.perf_counter()
    at.button(key="btn_run_footprint").click().run()
    click_s = time.perf_counter() - t0
    assert not at.exception and not at.error
    warn = [w.value for w in at.warning if "Not started" in w.value]
    assert warn and "over its cap of 2 min" in warn[0] and "10,000,000 pieces" in warn[0]
    codes = [c.value for c in at.code]
    assert "icecore run icecore_study.toml --out results" in codes
    assert any("--scheduler tcp://" in c for c in codes)
    assert any(
        b.label.startswith("Study spec (icecore_study.toml)") for b in at.get("download_button")
    )
    assert cache.study_key(at.session_state["spec"]) not in cache.STUDIES
    assert not [f for f in cache.FLIGHTS.in_flight() if "10000000" in f.label.replace(",", "")]
    assert click_s < 10, click_s  # at once: nothing ran


def test_budget_from_the_environment_and_single_user_mode(app, monkeypatch):
    monkeypatch.setenv("ICECORE_RUN_BUDGET_S", "0.001")
    at = _footprint(app)
    at.number_input(key="in_study_seed").set_value(90_001).run()  # a study not run before
    at.button(key="btn_run_footprint").click().run()
    assert any("Not started" in w.value and "cap of 0.0 s" in w.value for w in at.warning)
    monkeypatch.setenv("ICECORE_SINGLE_USER", "1")
    at.number_input(key="in_study_n_trajectories").set_value(ic.specs.MAX_TRAJECTORIES).run()
    assert any("single-user server: no run cap" in c.value for c in at.caption)
    from pages import _cache as cache

    assert cache.run_budget_s() is None


def test_a_study_too_large_for_the_cache_is_shown_and_offered_not_cached(app, monkeypatch):
    from pages import _cache as cache

    monkeypatch.setattr(cache.STUDIES, "budget_bytes", 5_000)  # < 40 pieces x ~260 bytes
    at = _footprint(app)
    at.number_input(key="in_wing_n_chord").set_value(18)
    at.number_input(key="in_wing_n_span").set_value(5)
    at.number_input(key="in_study_n_trajectories").set_value(40)
    at.number_input(key="in_study_dt").set_value(5e-4)
    at.number_input(key="in_study_seed").set_value(4242)
    at.selectbox(key="in_study_velocity_model").set_value("exact")
    at.run()
    at.button(key="btn_run_footprint").click().run()
    assert not at.exception and not at.error, [e.value for e in at.error]
    spec = at.session_state["spec"]
    assert cache.study_key(spec) not in cache.STUDIES
    assert any("larger than the server's whole study cache" in w.value for w in at.warning)
    assert {m.label: m.value for m in at.metric}["Pieces"] == "40"
    labels = [b.label for b in at.get("download_button")]
    assert "Footprints (Parquet)" in labels and "Footprints (CSV)" in labels
    at.switch_page("pages/4_statistics.py").run()  # other pages still show it, uncached
    assert not at.exception and len(at.get("plotly_chart")) >= 4


def test_sweep_and_sensitivity_pages_use_the_projected_time(app, monkeypatch):
    monkeypatch.delenv("ICECORE_SINGLE_USER", raising=False)
    # a cap both runs exceed at any pace this server may have learned from the tests
    # before (800,000 and 150,000 pieces): at 120 s the screening's 150,000 pieces came in
    # under the cap once the flight ran ~2,000 pieces a second
    monkeypatch.setenv("ICECORE_RUN_BUDGET_S", "20")
    at = app()
    at.switch_page("pages/5_sweep.py").run()
    at.number_input(key="sweep_n").set_value(200_000).run()
    at.button(key="btn_run_sweep").click().run()
    assert not at.exception
    assert any("Not started: this sweep of 4 cases" in w.value for w in at.warning)
    assert any(
        c.value.startswith("icecore sweep icecore_study.toml --aoa 0 5 10 13 -n 200000")
        and "--scheduler tcp://" in c.value
        for c in at.code
    )
    at.switch_page("pages/6_sensitivity.py").run()
    at.number_input(key="sa_r").set_value(50).run()
    assert any("projected" in c.value and "studies" in c.value for c in at.caption)
    at.button(key="btn_run_sensitivity").click().run()
    assert not at.exception
    codes = [c.value for c in at.code]
    assert any("Not started: this screening of" in w.value for w in at.warning), [
        w.value for w in at.warning
    ]
    assert any(
        c.startswith("icecore sensitivity icecore_study.toml --factors icecore_factors.toml")
        for c in codes
    )


def test_settings_come_from_the_environment_then_secrets(monkeypatch):
    from pages import _cache as cache

    secrets = {"run_budget_s": 30, "single_user": False}
    monkeypatch.setattr(cache, "_secret", secrets.get)
    monkeypatch.delenv("ICECORE_RUN_BUDGET_S", raising=False)
    monkeypatch.delenv("ICECORE_SINGLE_USER", raising=False)
    assert cache.run_budget_s() == 30.0  # .streamlit/secrets.toml
    monkeypatch.setenv("ICECORE_RUN_BUDGET_S", "45")
    assert cache.run_budget_s() == 45.0  # the environment wins
    secrets["single_user"] = True
    assert cache.run_budget_s() is None
    monkeypatch.setenv("ICECORE_SINGLE_USER", "0")
    assert cache.run_budget_s() == 45.0
    monkeypatch.setenv("ICECORE_RUN_BUDGET_S", "lots")
    assert cache.run_budget_s() == 120.0  # unreadable: the default, never no cap


def test_a_run_waits_in_the_queue_while_the_slots_are_taken(app):
    """With every run slot held, a click on Run study queues (its place is what the page's
    progress bar shows) and runs as soon as a slot frees."""
    from pages import _cache as cache

    at = _footprint(app)
    at.number_input(key="in_wing_n_chord").set_value(18)
    at.number_input(key="in_wing_n_span").set_value(5)
    at.number_input(key="in_study_n_trajectories").set_value(20)
    at.number_input(key="in_study_dt").set_value(1e-3)
    at.number_input(key="in_study_seed").set_value(31337)
    at.selectbox(key="in_study_velocity_model").set_value("exact")
    at.run()
    cache.STUDIES.pop(cache.study_key(at.session_state["spec"]))
    held = [object() for _ in range(cache.GATE.slots)]
    for h in held:
        assert cache.GATE.acquire(h)
    done = threading.Event()
    thread = threading.Thread(
        target=lambda: (at.button(key="btn_run_footprint").click().run(), done.set())
    )
    try:
        thread.start()
        deadline = time.monotonic() + 60
        queued = []
        while not queued and time.monotonic() < deadline:
            queued = [f for f in cache.FLIGHTS.in_flight() if f.position >= 1 and f.queued]
            time.sleep(0.05)
        assert queued, "the run did not queue"
        assert "1st in the queue" in cache.queue_text(queued[0])
        assert not done.wait(1.0)  # still waiting for a slot
    finally:
        for _ in held:
            cache.GATE.release()
    thread.join(120)
    assert done.is_set() and not at.exception and not at.error
    assert {m.label: m.value for m in at.metric}["Pieces"] == "20"
