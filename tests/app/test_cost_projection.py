"""The app's cost projection against the measured time of the same run, in one test each
for a wing and an aircraft study: the server's cost model first learns from one study
of its kind (a flow solve, a new fast field's set-up and first fills, the flights), as
it does from every run it serves; then a study on a new geometry is projected, run
through the app's own run path (:func:`pages._cache.start_study`) and timed.  The
projection must lie within 1.5 x of the measured time either way.

The first study of each kind warms the process (its first fast field of that kind took
2-3 x as long as the next ones here), as a server warms once.  The cases are small (a
few hundred panels and pieces, seconds each) and run back to back in one process, so the
machine's load is about the same for the learning and the measured run.
"""

from __future__ import annotations

import time

import pytest

import icecore as ic
from icecore.specs import AircraftSpec, ShedLineSpec, ShedSpec
from icecore.ui.serve import CostModel
from pages import _cache as cache

WITHIN = 1.5


@pytest.fixture
def fresh_cost(kernels, monkeypatch):
    """A cost model at its priors, and caches that hold nothing of these tests' bodies."""
    cost = CostModel()
    monkeypatch.setattr(cache, "COST", cost)
    return cost


def _run(spec):
    """(wall time (s) of ``spec`` through the app's flight, the flow solve included where
    it is not cached; the study's timings)."""
    t0 = time.perf_counter()
    flight = cache.start_study(spec)
    res = cache.wait(flight, lambda f: None, poll_s=0.02)
    assert res is not None and len(res.footprints) == spec.n_trajectories
    return time.perf_counter() - t0, res.timings


def _check(proj, measured) -> None:
    wall, timings = measured
    ratio = proj.total_s / wall
    print(f"projected {proj.total_s:.2f} s, measured {wall:.2f} s, ratio {ratio:.2f}")
    assert 1 / WITHIN <= ratio <= WITHIN, (
        f"projected {proj.total_s:.2f} s ({proj.describe()}), measured {wall:.2f} s "
        f"({', '.join(f'{k} {v:.2f}' for k, v in timings.items())}): ratio {ratio:.2f}"
    )


def test_projection_of_a_new_wing_study_is_within_1_5x_of_its_time(fresh_cost):
    def study(n_span: int, seed: int):
        return ic.StudySpec(
            wing=ic.WingSpec(n_chord=64, n_span=n_span), n_trajectories=400, seed=seed
        )

    _run(study(5, 10))  # a warm-up: the process's first field
    learn = study(6, 11)
    assert cache.is_new_flow(learn)
    _run(learn)  # the model learns this server's pace from it
    spec = study(7, 12)  # a new geometry: solve, set-up, first fills and flights
    assert cache.is_new_flow(spec) and cache.is_new_field(spec)
    proj = cache.projection(spec)
    assert proj.flows == 1 and proj.field_s > 0 and proj.fill_s > 0
    _check(proj, _run(spec))


def test_projection_of_an_aircraft_study_after_solve_is_within_1_5x_of_its_time(fresh_cost):
    """As on the Aircraft page: the flow is solved first (Solve), then the study along
    the wing's leading edge is projected (set-up, first fills and flights: no solve) and
    run."""

    def study(span: float, seed: int):
        ac = AircraftSpec.small_wing_body()
        if span != ac.component("wing").wing.span:
            comps = [
                c.replace(wing=c.wing.replace(span=span)) if c.name == "wing" else c
                for c in ac.components
            ]
            ac = ac.replace(components=comps)
        line = ShedLineSpec(start=2.0, end=span)
        return ic.StudySpec(
            aircraft=ac, shed=ShedSpec(line=line), n_trajectories=200, seed=seed, t_end=0.5
        )

    # the process's first aircraft field is slower than the next ones: a warm-up, as a
    # server has once; the model then learns from the next study
    _run(study(5.0, 20))
    _run(study(5.2, 21))
    spec = study(5.4, 22)
    assert cache.is_new_flow(spec)
    cache.flow_of(spec, spinner=False)  # "Solve"
    proj = cache.projection(spec)
    assert proj.flows == 0 and proj.flow_s == 0.0  # a solved flow is not solved again
    assert proj.field_s > 0 and proj.fill_s > 0
    assert "panel solve" not in proj.describe()
    _check(proj, _run(spec))
