"""The app under concurrent users: four sessions (AppTest instances, each in its own
thread, sharing this process's caches as sessions share a server) start four different
studies at the same moment.

AppTest is written for one session at a time: each run installs its own mock
``Runtime`` as the process-wide instance and removes it when it ends (which pulls it from
under a session still running), and toggles the ``global.appTest`` option.  The
``server`` fixture does what a real server does instead: one runtime for the whole
process, shared by every session, installed once.  Each gets its own correct result (bitwise the footprints of
``run_study`` for the same spec), nothing crashes, and memory stays bounded: the caches
are bounded in bytes (``pages/_cache.py``).  The peak resident memory of the process is
measured and written to ``artifacts/concurrent_sessions.json``.

The eight-session load test (:func:`test_eight_sessions_one_asks_for_the_largest_study`)
is the issue "The app as a shared server": seven sessions run the default study at once
while an eighth asks for the largest the form allows."""

from __future__ import annotations

import contextlib
import json
import resource
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

import icecore as ic
from icecore.specs import loads_toml

ROOT = Path(__file__).resolve().parents[2]
APP = str(ROOT / "streamlit_app.py")
TIMEOUT = 300  # per script run: four sessions share two cores
FOOTPRINT = "pages/3_footprint.py"
USERS = 4
N = 16


def rss_mb() -> float:
    """Current resident set size of this process, MB (from /proc)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


class PeakRSS(threading.Thread):
    """Samples the resident set size every 20 ms until stopped; ``peak`` in MB."""

    def __init__(self):
        super().__init__(daemon=True)
        self.peak = rss_mb()
        self.halt = threading.Event()

    def run(self):
        while not self.halt.wait(0.02):
            self.peak = max(self.peak, rss_mb())


@pytest.fixture
def server(monkeypatch):
    """One Runtime shared by all sessions, as in ``streamlit run`` (see the docstring)."""
    from unittest.mock import MagicMock

    from streamlit.components.v2.component_manager import BidiComponentManager
    from streamlit.runtime import Runtime
    from streamlit.runtime.caching.storage.dummy_cache_storage import MemoryCacheStorageManager
    from streamlit.runtime.dataframe_source_manager import DataframeSourceManager
    from streamlit.runtime.media_file_manager import MediaFileManager
    from streamlit.runtime.memory_media_file_storage import MemoryMediaFileStorage
    from streamlit.testing.v1 import app_test
    from streamlit.testing.v1.util import patch_config_options

    runtime = MagicMock(spec=Runtime)
    runtime.media_file_mgr = MediaFileManager(MemoryMediaFileStorage("/mock/media"))
    runtime.dataframe_source_mgr = DataframeSourceManager()
    runtime.cache_storage_manager = MemoryCacheStorageManager()
    runtime.uptime_seconds = None
    registry = BidiComponentManager()
    registry.discover_and_register_components(start_file_watching=False)
    runtime.bidi_component_registry = registry

    class SessionsRuntime(Runtime):
        """What AppTest installs and removes per run lands here, not on Runtime."""

    monkeypatch.setattr(Runtime, "_instance", runtime)
    monkeypatch.setattr(app_test, "Runtime", SessionsRuntime)
    # as .streamlit/config.toml: no magic, whose concurrent ast.parse fails on CPython 3.11
    with patch_config_options({"global.appTest": True, "runner.magicEnabled": False}):
        monkeypatch.setattr(
            app_test, "patch_config_options", lambda options: contextlib.nullcontext()
        )
        yield runtime


def session(k: int, barrier: threading.Barrier, out: dict, spans: dict) -> None:
    from streamlit.testing.v1 import AppTest

    try:
        at = AppTest.from_file(APP, default_timeout=TIMEOUT)
        at.run()
        at.switch_page(FOOTPRINT).run()
        at.number_input(key="in_wing_n_chord").set_value(18)  # the thesis's small mesh, explicitly
        at.number_input(key="in_wing_n_span").set_value(5)
        at.number_input(key="in_study_n_trajectories").set_value(N)
        at.number_input(key="in_study_dt").set_value(1e-3)
        at.number_input(key="in_study_seed").set_value(1000 + k)  # a different study per user
        at.selectbox(key="in_study_velocity_model").set_value("exact")
        at.run()
        barrier.wait(timeout=TIMEOUT)  # everyone presses "Run study" at once
        t0 = time.perf_counter()
        at.button(key="btn_run_footprint").click().run()
        spans[k] = (t0, time.perf_counter())
        out[k] = at
    except BaseException as exc:  # reported by the test, not lost in the thread
        out[k] = exc


@pytest.mark.slow
def test_four_users_run_different_studies_at_once(kernels, server):
    from pages import _cache as cache

    base_rss = rss_mb()
    peak = PeakRSS()
    peak.start()
    barrier = threading.Barrier(USERS)
    out: dict[int, object] = {}
    spans: dict[int, tuple[float, float]] = {}
    threads = [
        threading.Thread(target=session, args=(k, barrier, out, spans)) for k in range(USERS)
    ]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=4 * TIMEOUT)
    wall = time.perf_counter() - t0
    peak.halt.set()
    peak.join()

    assert sorted(out) == list(range(USERS)), out
    seeds = set()
    for k, at in out.items():
        assert not isinstance(at, BaseException), f"user {k}: {at!r}"
        assert not at.exception, [e.value for e in at.exception]
        assert not [e.value for e in at.error], [e.value for e in at.error]
        spec = at.session_state["spec"]
        assert (
            spec.seed == 1000 + k
            and spec.n_trajectories == N
            and (spec.wing.n_chord, spec.wing.n_span) == (18, 5)
        )
        key = at.session_state["last_study"]
        assert loads_toml(key, ic.StudySpec) == spec.replace(inlet=None)  # this user's own study
        mine = cache.study_by_key(key)
        ref = ic.run_study(spec.replace(inlet=None), threads=1)
        pd.testing.assert_frame_equal(mine.footprints, ref.footprints, check_exact=True)
        metrics = {m.label: m.value for m in at.metric}
        assert metrics["Pieces"] == str(N)
        assert (
            int(metrics["Crossed the plane"]) == ref.outcome_counts()["crossed"]
        )  # what the user sees
        seeds.add(spec.seed)
    assert len(seeds) == USERS
    assert max(a for a, _ in spans.values()) < min(
        b for _, b in spans.values()
    )  # all four runs were in flight together

    record = {
        "users": USERS,
        "pieces_each": N,
        "mesh": "18 x 5",
        "velocity_model": "exact",
        "wall_s": round(wall, 2),
        "rss_before_mb": round(base_rss, 1),
        "peak_rss_mb": round(peak.peak, 1),
        "peak_rss_process_lifetime_mb": round(
            resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1
        ),
        "study_cache_bytes": cache.STUDIES.budget_bytes,
        "flow_cache_bytes": cache.FLOWS.budget_bytes,
    }
    (ROOT / "artifacts").mkdir(exist_ok=True)
    (ROOT / "artifacts" / "concurrent_sessions.json").write_text(json.dumps(record, indent=1))
    print(record)
    assert peak.peak - base_rss < 1500, record  # four small studies: far under 1.5 GB more


def test_study_cache_is_bounded_in_bytes():
    """More studies than the byte budget holds: the least recently used are evicted, the
    newest kept, and the cache never holds more bytes than its budget."""
    from pages import _cache as cache

    res = ic.run_study(
        ic.StudySpec.model_validate(
            {
                "wing": {"n_chord": 18, "n_span": 5},
                "n_trajectories": 20,
                "dt": 1e-3,
                "velocity_model": "exact",
            }
        ),
        progress=False,
    )
    one = cache.STUDIES.sizeof(res)
    assert one >= res.footprints.memory_usage(deep=True).sum()
    old = cache.STUDIES.budget_bytes
    try:
        cache.STUDIES.clear()
        cache.STUDIES.budget_bytes = int(3.5 * one)
        keys = [f"test-bounded-{k}" for k in range(6)]
        for key in keys:
            assert cache.STUDIES.put(key, res)
            assert cache.STUDIES.nbytes <= cache.STUDIES.budget_bytes
        assert cache.STUDIES.keys() == keys[-3:]
        with pytest.raises(KeyError):
            cache.study_by_key(keys[0])
    finally:
        cache.STUDIES.clear()
        cache.STUDIES.budget_bytes = old


# ------------------------------------------------------------------------------------
# the load test: eight sessions, one asks for the largest study the form allows
# ------------------------------------------------------------------------------------
LOAD_SESSIONS = 8  # session 0 asks for the largest study; 1..7 run the default one
LOAD_TIMEOUT = 240
ROUNDS = 3  # rounds of the eight sessions (see the test's docstring)


def probe_s() -> float:
    """The fixed probe workload printed beside the timings: ``sol.velocity`` at 20,000
    points about the thesis's 18 x 5 wing (best of three)."""
    import numpy as np

    sol = ic.solve_flow(ic.WingSpec.thesis_mesh(), ic.FlowSpec())
    pts = np.random.default_rng(0).uniform([-1, 0, -1], [7, 5, 1], (20_000, 3))
    sol.velocity(pts)
    best = float("inf")
    for _ in range(3):
        t = time.perf_counter()
        sol.velocity(pts)
        best = min(best, time.perf_counter() - t)
    return best


def footprint_session(large: bool):
    from streamlit.testing.v1 import AppTest

    at = AppTest.from_file(APP, default_timeout=LOAD_TIMEOUT)
    at.run()
    at.switch_page(FOOTPRINT).run()
    if large:  # the largest study the form allows
        at.number_input(key="in_study_n_trajectories").set_value(ic.specs.MAX_TRAJECTORIES).run()
    return at


def click_run(at) -> float:
    t0 = time.perf_counter()
    at.button(key="btn_run_footprint").click().run()
    return time.perf_counter() - t0


def load_session(k, barrier, out, spans):
    try:
        at = footprint_session(large=k == 0)
        barrier.wait(timeout=LOAD_TIMEOUT)  # everyone presses "Run study" at once
        t0 = time.perf_counter()
        secs = click_run(at)
        spans[k] = (t0, t0 + secs)
        out[k] = at
    except BaseException as exc:  # reported by the test, not lost in the thread
        out[k] = exc


@pytest.mark.slow
def test_eight_sessions_one_asks_for_the_largest_study(kernels, server, monkeypatch):
    """Seven sessions run the default 500-piece study at once while an eighth asks for the
    largest one the form allows: the seven finish within twice the time one session takes
    alone, plus the page runs that one interpreter must make one after another; each has
    the footprints of ``run_study`` bit for bit, one computation serves all seven; the
    large one gets the budget message at once; no error; peak RSS under the documented
    bound.  Numbers go to ``artifacts/load_test.json`` (the README's "Running a shared
    server").

    Why the page runs: the issue's "within 2x alone" was set when the default study took
    ~6 s.  It now runs in ~0.3 s, and each session's page run (sidebar, form, results:
    ~0.03 s, measured here as a click on the cached study) holds the GIL, so the seven
    add ~6 page runs that no scheduling can overlap.  The bound is 2x alone + 6 page runs
    (the slowest of seven waits for the six others'), which a second computation (~0.3 s
    more) or a queue behind the large request (seconds) still breaks.  Short spans vary
    by 2x on a shared machine, so the test runs :data:`ROUNDS` rounds and compares
    medians; the record has every sample and the plain ratio."""
    import os
    import statistics

    from pages import _cache as cache

    monkeypatch.delenv("ICECORE_SINGLE_USER", raising=False)
    monkeypatch.delenv("ICECORE_RUN_BUDGET_S", raising=False)
    spec = ic.StudySpec()  # the default study: 500 pieces, fast field, 112 x 6 mesh
    key = cache.study_key(spec)
    probe = probe_s()
    load_before = os.getloadavg()
    t0 = time.perf_counter()
    sol = cache.flow_of(spec, spinner=False)  # what the server's first user pays, once
    cache.prepare_field(spec, sol)
    warm_s = time.perf_counter() - t0
    print(f"flow and table {warm_s:.1f} s", flush=True)
    ref = ic.run_study(spec, progress=False, flow=sol)  # the flow of ic.solve_flow(spec...)
    crossed = ref.outcome_counts()["crossed"]

    def alone_once() -> tuple[float, float, float]:
        """One session alone: the default study, flow and table warm, the study not
        cached; (its click-to-page time, the run's own time, and the page time of a
        click on the study once cached, in a new session)."""
        cache.STUDIES.pop(key)
        at = footprint_session(large=False)
        secs = click_run(at)
        assert not at.exception and not at.error, [e.value for e in at.error]
        pd.testing.assert_frame_equal(
            cache.study_by_key(key).footprints, ref.footprints, check_exact=True
        )
        run_s = cache.study_by_key(key).timings["total_s"]
        page_s = click_run(footprint_session(large=False))
        cache.STUDIES.pop(key)  # the next sessions find it not run yet
        return secs, run_s, page_s

    alone_s, alone_run_s, page_s, rounds = [], [], [], []
    base_rss = rss_mb()
    peak = PeakRSS()
    peak.start()
    t_all = time.perf_counter()
    for _ in range(ROUNDS):
        for acc, v in zip((alone_s, alone_run_s, page_s), alone_once()):
            acc.append(v)
        flights_before = cache.FLIGHTS.started
        barrier = threading.Barrier(LOAD_SESSIONS)
        out: dict[int, object] = {}
        spans: dict[int, tuple[float, float]] = {}
        threads = [
            threading.Thread(target=load_session, args=(k, barrier, out, spans))
            for k in range(LOAD_SESSIONS)
        ]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=2 * LOAD_TIMEOUT)

        assert sorted(out) == list(range(LOAD_SESSIONS)), out
        for k, at in out.items():
            assert not isinstance(at, BaseException), f"session {k}: {at!r}"
            assert not at.exception, (k, [e.value for e in at.exception])
            assert not at.error, (k, [e.value for e in at.error])
        times = {k: b - a for k, (a, b) in spans.items()}
        big = out[0]
        warn = [w.value for w in big.warning if w.value.startswith("**Not started")]
        assert warn and "10,000,000 pieces" in warn[0], [w.value for w in big.warning]
        assert "icecore run icecore_study.toml --out results" in [c.value for c in big.code]
        assert not big.get("plotly_chart")  # nothing ran for it
        assert cache.study_key(big.session_state["spec"]) not in cache.STUDIES
        for k in range(1, LOAD_SESSIONS):
            at = out[k]
            assert at.session_state["spec"] == spec and at.session_state["last_study"] == key
            metrics = {m.label: m.value for m in at.metric}
            assert metrics["Pieces"] == "500" and int(metrics["Crossed the plane"]) == crossed
        pd.testing.assert_frame_equal(
            cache.study_by_key(key).footprints, ref.footprints, check_exact=True
        )
        assert cache.FLIGHTS.started - flights_before == 1  # seven asks, one run
        rounds.append(
            {
                "default_sessions_s": [round(times[k], 3) for k in range(1, LOAD_SESSIONS)],
                "slowest_s": round(max(times[k] for k in range(1, LOAD_SESSIONS)), 3),
                "largest_request_s": round(times[0], 3),
                "shared_run_s": round(cache.study_by_key(key).timings["total_s"], 3),
            }
        )
    for acc, v in zip((alone_s, alone_run_s, page_s), alone_once()):  # the load drifts
        acc.append(v)
    wall = time.perf_counter() - t_all
    peak.halt.set()
    peak.join()
    load_after = os.getloadavg()
    probe_after = probe_s()

    from icecore.ui.serve import heavy_run_slots

    slots = cache.GATE.slots
    # the documented bound (README, "Running a shared server"): the caches' byte budgets
    # plus 1 GB of working set per heavy-run slot above the idle process
    bound_mb = (
        cache.STUDIES.budget_bytes + cache.FLOWS.budget_bytes + cache.RESULTS.budget_bytes
    ) / 1e6 + 1000 * slots
    slowest = statistics.median(r["slowest_s"] for r in rounds)
    alone = statistics.median(alone_s)
    page = statistics.median(page_s)
    bound_s = 2 * alone + (LOAD_SESSIONS - 2) * page
    record = {
        "sessions": LOAD_SESSIONS,
        "rounds": ROUNDS,
        "probe_velocity_20k_thesis_mesh_s": round(probe, 4),
        "probe_after_s": round(probe_after, 4),
        "load_average_before": [round(v, 2) for v in load_before],
        "load_average_after": [round(v, 2) for v in load_after],
        "cpu_count": os.cpu_count(),
        "heavy_run_slots": slots,
        "default_slots_for_cpus": heavy_run_slots(),
        "flow_and_table_warmup_s": round(warm_s, 2),
        "alone_s": [round(v, 3) for v in alone_s],
        "alone_run_s": [round(v, 3) for v in alone_run_s],
        "reference_run_study_s": round(ref.timings["total_s"], 3),
        "rounds_detail": rounds,
        "page_s": [round(v, 3) for v in page_s],
        "median_alone_s": round(alone, 3),
        "median_slowest_of_seven_s": round(slowest, 3),
        "median_page_s": round(page, 3),
        "bound_s": round(bound_s, 3),
        "ratio_slowest_to_alone": round(slowest / alone, 2),
        "largest_request_s": max(r["largest_request_s"] for r in rounds),
        "wall_s": round(wall, 2),
        "rss_before_mb": round(base_rss, 1),
        "peak_rss_mb": round(peak.peak, 1),
        "peak_rss_above_idle_mb": round(peak.peak - base_rss, 1),
        "documented_bound_above_idle_mb": round(bound_mb, 1),
        "cache_bytes_after": {
            "studies": cache.STUDIES.nbytes,
            "flows": cache.FLOWS.nbytes,
            "results": cache.RESULTS.nbytes,
        },
    }
    (ROOT / "artifacts").mkdir(exist_ok=True)
    (ROOT / "artifacts" / "load_test.json").write_text(json.dumps(record, indent=1))
    print(record)
    assert record["largest_request_s"] < 10, record  # the budget message comes back at once
    assert slowest <= bound_s, record
    assert peak.peak - base_rss < bound_mb, record
