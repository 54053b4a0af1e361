"""Compile (or load from numba's cache) every kernel once, before any hot path needs it.

The app calls it behind a spinner on its first page load, the CLI before a run, and each
Dask worker once (``client.run(icecore.warmup)``), so processes never compile in a task or
race on the cache.
"""

from __future__ import annotations

import time


def warmup() -> float:
    """Compile the flow and trajectory kernels on tiny cases (a panel flow and a uniform
    free stream); returns the seconds it took.  The one warm-up: ``icecore.warmup`` and
    ``icecore.particle.warmup`` are this function.

    Returns
    -------
    float
        Wall time of the warm-up, s (small once numba's on-disk cache holds the kernels).
    """
    t0 = time.perf_counter()
    import numpy as np

    from icecore.flow.solver import solve_flow
    from icecore.particle.trajectory import simulate_batch
    from icecore.specs import FlowSpec, PlateSpec, WingSpec

    sol = solve_flow(WingSpec(n_chord=4, n_span=1), FlowSpec())
    sol.velocity(np.zeros((1, 3)))
    simulate_batch(
        sol,
        PlateSpec(),
        np.array([[-0.5, 0.5, 0.0]]),
        np.zeros((1, 3)),
        np.zeros((1, 3)),
        np.zeros((1, 3)),
        dt=1e-3,
        t_end=2e-3,
        plane_x=1.0,
    )
    simulate_batch(  # a uniform free stream (no panel field) flies through other kernels
        FlowSpec(),
        PlateSpec(),
        np.zeros((1, 3)),
        np.zeros((1, 3)),
        np.zeros((1, 3)),
        np.zeros((1, 3)),
        dt=1e-3,
        t_end=2e-3,
        plane_x=1.0,
    )
    return time.perf_counter() - t0


__all__ = ["warmup"]
