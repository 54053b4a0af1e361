"""The machine probe every benchmark in ``bench/`` prints beside its timings.

The machine is shared, so a benchmark's wall times say as much about the other users as
about the code.  The probe is one fixed workload: ``sol.velocity`` at 20,000 fixed points
about the solved ``WingSpec.thesis_mesh()`` flow (the 18 x 5 thesis wing) on 2 threads,
the median of three calls, in M panel-point evaluations per second (panels x points /
time).  A quiet 2-core machine runs it at about :data:`REFERENCE_MEVALS_PER_S` (about
80 ms a call); the printed scale factor, this machine / reference, is what a timing
multiplies by to read as a quiet machine's (a run at scale 0.5 took twice as long as it
would there).

Every script runs its ``main()`` inside :func:`probed`, which prints the probe and the load
average (``os.getloadavg()``) at the start and at the end of the run::

    from _probe import probed

    if __name__ == "__main__":
        with probed():
            main()

(``python bench/<script>.py`` puts ``bench/`` first on ``sys.path``, so ``_probe`` imports
as a top-level module.)
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

#: M panel-point evaluations per second of the probe on a quiet 2-core machine
REFERENCE_MEVALS_PER_S = 32.0
#: number of field points of the probe
N_POINTS = 20_000

# the solved flow and the points, built once per process: a benchmark that probes beside
# every row (bench_solver.py) should not time a panel solve each time
_CASE: tuple | None = None


def _case():
    global _CASE
    if _CASE is None:
        import icecore as ic

        sol = ic.solve_flow(ic.WingSpec.thesis_mesh(), ic.FlowSpec())
        rng = np.random.default_rng(0)
        pts = np.column_stack(
            [
                rng.uniform(-2, 8, N_POINTS),
                rng.uniform(-1, 6, N_POINTS),
                rng.uniform(-2, 2, N_POINTS),
            ]
        )
        # a first call compiles (or loads) the kernel, so no JIT time is in the probe
        sol.velocity(pts[:100])
        _CASE = (sol, pts)
    return _CASE


def probe(threads: int = 2) -> dict:
    """Run the probe once.

    Parameters
    ----------
    threads : int
        Kernel threads for the probe (2: the reference machine's cores); the caller's
        thread setting is restored afterwards.

    Returns
    -------
    dict
        ``mevals_per_s`` (M panel-point evaluations per second), ``probe_s`` (seconds of
        one ``sol.velocity`` call, the median of three: one slow call from a neighbour's
        burst does not decide it, a steady load does), ``n_panels``, ``n_points``, ``scale`` (``mevals_per_s``
        / :data:`REFERENCE_MEVALS_PER_S`: below 1 the machine is slower or busier than the
        reference) and ``load`` (``os.getloadavg()`` just before the probe).
    """
    from icecore._jit import set_threads

    sol, pts = _case()
    load = os.getloadavg()
    before = set_threads(None)
    set_threads(threads)
    try:
        times = []
        for _ in range(3):
            t = time.perf_counter()
            sol.velocity(pts)
            times.append(time.perf_counter() - t)
        dt = float(np.median(times))
    finally:
        set_threads(before)
    rate = sol.panels.n * len(pts) / dt / 1e6
    return {
        "mevals_per_s": rate,
        "probe_s": dt,
        "n_panels": sol.panels.n,
        "n_points": len(pts),
        "scale": rate / REFERENCE_MEVALS_PER_S,
        "load": load,
    }


def describe(p: dict) -> str:
    """One line for a probe result: the rate, its scale against the reference, the load."""
    la = ", ".join(f"{x:.2f}" for x in p["load"])
    return (
        f"{p['mevals_per_s']:.1f} M panel-point evaluations/s ({p['n_panels']} panels x "
        f"{p['n_points']:,} points in {p['probe_s'] * 1e3:.0f} ms, 2 threads); "
        f"this machine / {REFERENCE_MEVALS_PER_S:.0f} M = {p['scale']:.2f}; "
        f"load average {la} (1, 5, 15 min); {os.cpu_count()} CPUs"
    )


@contextmanager
def probed() -> Iterator[dict]:
    """Print the probe before and after the enclosed run (also when it raises).

    Yields
    ------
    dict
        The probe taken at the start (see :func:`probe`).
    """
    p0 = probe()
    print(f"machine probe at the start: {describe(p0)}", flush=True)
    try:
        yield p0
    finally:
        print(f"machine probe at the end: {describe(probe())}", flush=True)


if __name__ == "__main__":
    print(describe(probe()))
