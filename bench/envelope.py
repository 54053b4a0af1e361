"""An envelope on a Dask LocalCluster, and what 10^7 pieces would cost.

``run_envelope`` over angle of attack x speed x shed line x piece size, each case of N
pieces, on a LocalCluster of 2 workers x 1 thread (default: the default wing, 4 x 2 x 2 x
3 = 48 cases of 2,084 pieces, 100,032 in all).  It prints the wall time, the flights'
time and the cases' set-up (flow and field, on the client), the pieces per second per
worker, and from them the projected time of 10^7 pieces here and on 64 workers: the
set-up of the same cases plus 10^7 / (pieces per second per worker x workers).  The
machine probe (``_probe.py``) runs at the start and the end.

    python bench/envelope.py [N per case=2084] [aircraft|wing] [process]

With ``process`` the same envelope runs in this process (``in_process=True``), for
comparison: there every case's tables stay in the one process.
"""

from __future__ import annotations

import sys
import time

from _probe import probe, probed

import icecore as ic
from icecore.montecarlo.sweep import run_envelope


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 2084
    aircraft = len(sys.argv) > 2 and sys.argv[2] == "aircraft"
    here = len(sys.argv) > 3 and sys.argv[3] == "process"
    if aircraft:
        ac = ic.AircraftSpec.aft_engine_jet()
        base = ic.StudySpec(aircraft=ac, n_trajectories=n, seed=1)
        grid = dict(
            aoa_deg=[3.0, 6.0], speed=[113.0], lines=[(0.764, 2.2), (2.2, 7.29)], size=[1.0]
        )
    else:
        base = ic.StudySpec(n_trajectories=n, seed=1)
        grid = dict(
            aoa_deg=[0.0, 5.0, 10.0, 13.0],
            speed=[90.0, 113.0],
            lines=[(1.0, 3.0), (3.0, 5.0)],
            size=[0.5, 1.0, 2.0],
        )
    p0 = probe()["scale"]
    t = time.perf_counter()
    res, summary = run_envelope(base, **grid, n_workers=2, progress=False, in_process=here)
    wall = time.perf_counter() - t
    p1 = probe()["scale"]
    any_res = next(iter(res.values()))
    total = int(summary["n"].sum())
    if here:  # one process on both cores: solves and field set-ups apart from the flights
        setup = sum(r.timings["flow_s"] + r.timings["field_s"] for r in res.values())
        flights, workers = sum(r.timings["trajectories_s"] for r in res.values()), 1
    else:
        flights = any_res.timings["trajectories_s"]
        setup = sum(r.timings["flow_s"] for r in res.values())
        workers = any_res.timings["workers"]
    rate = total / flights / workers
    print(
        f"{'aft_engine_jet()' if aircraft else 'default wing'}: {len(res)} cases, {total:,} pieces"
    )
    print(
        f"wall {wall:.1f} s: set-up of the cases {setup:.1f} s, flights {flights:.1f} s on "
        f"{'this process (2 threads)' if here else f'{workers} workers x 1 thread'}: "
        f"{rate:.0f} pieces/s per {'process' if here else 'worker'}"
    )
    print(f"probe scale {p0:.2f} at the start, {p1:.2f} at the end")
    for w in (workers, 64):
        proj = setup + 1e7 / (rate * w)
        print(
            f"projected 10^7 pieces over the same cases on {w} workers: {proj:,.0f} s = {proj / 3600:.2f} h "
            f"(x probe {p0:.2f}: {proj * p0 / 3600:.2f} h on the reference machine)"
        )
    print(
        summary.drop(columns=["folder"]).to_string(index=False, float_format=lambda v: f"{v:.4g}")
    )


if __name__ == "__main__":
    with probed():
        main()
