"""icecore.cache.ByteLRU: the one byte-bounded cache every icecore cache is."""

import threading

import numpy as np

from icecore.cache import ByteLRU, deep_nbytes, env_budget


def test_least_recently_used_is_evicted_first_and_a_hit_is_a_use():
    c = ByteLRU("t", budget_bytes=30, sizeof=len)
    c.put("a", "x" * 10)
    c.put("b", "x" * 10)
    c.put("c", "x" * 10)
    c.get("a")
    c.put("d", "x" * 10)
    assert c.keys() == ["c", "a", "d"]


def test_too_large_is_refused_unless_the_newest_is_kept():
    c = ByteLRU("t", budget_bytes=5, sizeof=len)
    assert not c.put("a", "x" * 10) and len(c) == 0
    k = ByteLRU("t", budget_bytes=5, sizeof=len, keep_newest=True)
    k.put("a", "x" * 2)
    assert k.put("b", "x" * 10) and k.keys() == ["b"]


def test_max_entries_and_a_budget_read_from_the_environment(monkeypatch):
    c = ByteLRU("t", max_entries=2, sizeof=lambda _: 0)
    for key in "abc":
        c.put(key, key)
    assert c.keys() == ["b", "c"]
    monkeypatch.setenv("ICECORE_TEST_CACHE_MB", "0.00002")
    e = ByteLRU("t", env_budget("ICECORE_TEST_CACHE_MB", 1), sizeof=len)
    assert e.budget_bytes == 20
    monkeypatch.setenv("ICECORE_TEST_CACHE_MB", "nonsense")
    assert e.budget_bytes == 1_000_000


def test_one_computation_per_key_however_many_threads_ask():
    c = ByteLRU("t", budget_bytes=1e6)
    calls = []

    def compute():
        calls.append(1)
        return np.zeros(10)

    threads = [threading.Thread(target=c.get_or_compute, args=("k", compute)) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(calls) == 1


def test_arrays_only_counts_the_arrays_of_containers():
    a, b = np.zeros(10), np.zeros(3)
    assert deep_nbytes({"a": a, "b": [b, a], "s": "text"}, arrays_only=True) == 104
    assert deep_nbytes({"a": a, "b": [b, a], "s": "text"}) > 104
