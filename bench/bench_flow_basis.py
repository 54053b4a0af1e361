"""A new angle of attack from the flow basis against a fresh panel solve (issue 19).

Command::

    python bench/bench_flow_basis.py            # the Table 3.2 wing, then aft_engine_jet
    python bench/bench_flow_basis.py wing       # the wing only (seconds)

For each case: one fresh solve of a single flow (``solve_flow(..., basis=False)``), the
build of the flow basis (unit free streams and face flux, ``FlowBasis.build``), and the
mean time of a new-AOA ``FlowSolution`` combined from it (no solve), with the ratio of the
two and the agreement of the strengths.  The kernels are warmed up first.  The default
aircraft's solve takes tens of seconds to minutes on the shared machine.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from _probe import probed

import icecore as ic
from icecore.flow.basis import FlowBasis


def _load() -> str:
    return " ".join(open("/proc/loadavg").read().split()[:3])


def case(name: str, body, n_new: int = 20) -> None:
    flow = ic.FlowSpec()
    print(f"== {name}  (load {_load()})", flush=True)
    t = time.perf_counter()
    one = ic.solve_flow(body, flow, basis=False)
    t_one = time.perf_counter() - t
    print(
        f"fresh solve of one flow: {t_one:.2f} s, {one.mesh.n_panels} panels, "
        f"{one.solver_info['method']} (assemble {one.timings['assemble_s']:.2f} s, "
        f"solve {one.timings['solve_s']:.2f} s)  load {_load()}",
        flush=True,
    )
    t = time.perf_counter()
    basis = FlowBasis.build(body, flow)
    t_basis = time.perf_counter() - t
    print(
        f"basis build ({', '.join(basis.keys)}): {t_basis:.2f} s (assemble "
        f"{basis.timings['assemble_s']:.2f} s, solve {basis.timings['solve_s']:.2f} s, "
        f"GMRES iterations {basis.solver_info['iterations']}), {basis.nbytes / 1e6:.1f} MB  "
        f"load {_load()}",
        flush=True,
    )
    aoas = np.linspace(-5.0, 13.0, n_new)
    t = time.perf_counter()
    sols = [basis.solution(ic.FlowSpec(aoa_deg=float(a))) for a in aoas]
    t_new = (time.perf_counter() - t) / n_new
    same = basis.solution(flow)
    err = np.max(np.abs(same.mu - one.mu)) / np.max(np.abs(one.mu))
    t = time.perf_counter()
    cl = sols[-1].cl
    t_cl = time.perf_counter() - t
    print(
        f"new-AOA FlowSolution from the basis: {t_new * 1e3:.3f} ms (mean of {n_new}), "
        f"{t_one / t_new:.0f} x faster than the fresh solve; its first CL (surface "
        f"gradient, not a solve) {t_cl * 1e3:.0f} ms, CL(13 deg) = {cl:.4f}; "
        f"max |mu_basis - mu_solve| / max |mu| = {err:.1e}  load {_load()}",
        flush=True,
    )


def main() -> None:
    which = sys.argv[1:] or ["wing", "aircraft"]
    t = time.perf_counter()
    ic.warmup()
    small = ic.WingSpec(n_chord=16, n_span=4)
    ic.solve_flow(small, ic.FlowSpec(solver="iterative"), basis=False)
    FlowBasis.build(small, ic.FlowSpec(solver="iterative"))
    ic.solve_flow(small, ic.FlowSpec(), basis=False)
    print(f"warm-up: {time.perf_counter() - t:.1f} s", flush=True)
    if "wing" in which:
        case("Table 3.2 wing, default mesh (WingSpec())", ic.WingSpec())
    if "aircraft" in which:
        case(
            "default aircraft (AircraftSpec.aft_engine_jet())", ic.AircraftSpec.aft_engine_jet(), 10
        )


if __name__ == "__main__":
    with probed():
        main()
