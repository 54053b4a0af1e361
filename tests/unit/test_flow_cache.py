"""The process's flow cache (montecarlo.runner.flow_for) is bounded in bytes."""

import numpy as np

import icecore as ic
from icecore.montecarlo import runner


def test_flow_nbytes_counts_its_arrays_and_tables():
    sol = ic.solve_flow(ic.WingSpec.thesis_mesh())
    before = sol.nbytes
    assert before >= sol.mesh.corners.nbytes + sol.mu.nbytes + sol.wake.corners.nbytes
    sol.velocity(np.zeros((1, 3)) + 2.0)  # builds and caches the field tables
    assert sol.nbytes > before


def test_flow_cache_evicts_the_oldest_beyond_its_byte_budget(monkeypatch):
    runner._FLOW_CACHE.clear()
    a = ic.StudySpec(wing=ic.WingSpec.thesis_mesh())
    b = a.replace(flow=a.flow.replace(aoa_deg=3.0))
    monkeypatch.setenv("ICECORE_PROCESS_FLOW_CACHE_MB", "1000")
    sa, sb = runner.flow_for(a), runner.flow_for(b)
    assert len(runner._FLOW_CACHE) == 2 and runner.flow_for(a) is sa
    # a budget below one flow keeps only the one just used
    monkeypatch.setenv("ICECORE_PROCESS_FLOW_CACHE_MB", str(0.5 * sa.nbytes / 1e6))
    assert runner.flow_for(b) is sb
    assert list(runner._FLOW_CACHE.values()) == [sb]
