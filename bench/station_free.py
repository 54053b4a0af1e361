"""One fast field for every station of a lifting surface: what a new station costs.

On ``AircraftSpec.aft_engine_jet()`` (the plane at the fan faces, seed 1), in one process:

1. the flow solve;
2. N pieces at y = 3 m, the first study (the fast field's set-up and fills included);
3. the same again, everything cached;
4. N pieces at a new, inboard station (y = 1.5 m: the pieces pass the fuselage), flow
   cached: the field is the same object, so this costs only the cells its pieces reach
   first;
5. the same again, everything cached;
6. another new station, y = 5 m.

Every row prints the machine probe's scale just before and just after its step
(``_probe.py``: the machine's speed can change within a minute), the wall time times
their mean, and the cells filled and points evaluated during the step.  A station's first
row also prints a count that does not depend on the machine: the panel edges summed
exactly per point of 200 of its pieces' paths, at every step (``FastField.tiers``), which
is what a cached flight's time follows.

    python bench/station_free.py [N=5000]
"""

from __future__ import annotations

import sys
import time

import numpy as np
from _probe import probe, probed

import icecore as ic
from icecore.montecarlo.runner import flow_for, fly_pieces
from icecore.montecarlo.sampling import field_region


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 5000
    ic.warmup()
    ac = ic.AircraftSpec.aft_engine_jet()
    plane_x = round(max(c.position[0] + c.fan_depth for c in ac.nacelles), 3)

    def spec(y: float) -> ic.StudySpec:
        return ic.StudySpec(
            aircraft=ac, plane_x=plane_x, n_trajectories=n, seed=1, shed=ic.ShedSpec(span_y=y)
        )

    print(
        "| step | wall, s | probe scale before / after | wall x mean scale, s | fills "
        "| points evaluated | ingested | exact edges / point |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    p = probe()["scale"]
    t = time.perf_counter()
    flow = flow_for(spec(3.0))
    dt = time.perf_counter() - t
    q = probe()["scale"]
    print(
        f"| flow solve ({flow.mesh.n_panels} panels) | {dt:.1f} | {p:.2f} / {q:.2f} "
        f"| {dt * (p + q) / 2:.1f} | | | | |"
    )
    field = None
    # (label, station, whether the step is the station's first: its count is printed)
    for label, y, first in [
        ("y = 3 m, first study", 3.0, True),
        ("y = 3 m, cached", 3.0, False),
        ("y = 1.5 m, new station", 1.5, True),
        ("y = 1.5 m, cached", 1.5, False),
        ("y = 5 m, new station", 5.0, True),
    ]:
        s = spec(y)
        before = field.fill_stats if field is not None else {"fills": 0, "evaluated": 0}
        p = probe()["scale"]
        t = time.perf_counter()
        res = ic.run_study(s, False, flow=flow)
        dt = time.perf_counter() - t
        now = flow.fast_field(s.plane_x, **field_region(s))
        assert field is None or now is field, "a new station built a new fast field"
        field = now
        after = field.fill_stats
        q = probe()["scale"]
        edges = f"{exact_edges(s, flow, field):.1f}" if first else ""
        print(
            f"| {label} | {dt:.1f} | {p:.2f} / {q:.2f} | {dt * (p + q) / 2:.1f} "
            f"| {after['fills'] - before['fills']} | "
            f"{after['evaluated'] - before['evaluated']:,} | {res.outcome_counts()['ingested']} "
            f"| {edges} |",
            flush=True,
        )


def exact_edges(spec: ic.StudySpec, flow, field, n: int = 200) -> float:
    """The panel edges summed exactly per point of ``n`` pieces' paths, at every step."""
    _, b = fly_pieces(spec, 0, n, flow, paths=True, record_every=1)
    pts = np.concatenate([b.paths[i, : b.path_length[i], 1:4] for i in range(n)])
    return field.tiers(pts)["exact_edges_per_point"]


if __name__ == "__main__":
    with probed():
        main()
