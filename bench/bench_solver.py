"""Direct (dense LU) vs iterative (GMRES, matrix-free operator) panel solve: wall time and
peak memory against panel count, with the machine probe beside every row.

    python bench/bench_solver.py                    # 2,000 / 5,000 / 10,000 / 20,000 panels
    python bench/bench_solver.py --sizes 2000,5000 --direct-max 5000

Each case runs in its own subprocess, so its peak resident set (``ru_maxrss``) is its own;
the table gives that peak and the part above the process's footprint before the solve
(Python, numpy, numba and the compiled kernels, warmed on a small case first, so no JIT
compile is timed).  The meshes are a mirrored wing (with its Kutta wake) beside a
fuselage-like spheroid below it: a lifting surface and a body, as in an aircraft.

The machine probe (``bench/_probe.py``, printed at the start, at the end and beside every
row): ``sol.velocity`` at 20,000 fixed points about the solved ``WingSpec.thesis_mesh()``
flow on 2 threads, in M panel-point evaluations per second, and the load average.  The
machine is shared: a low probe means someone else was busy and the row's time is
inflated by about the same factor (a quiet 2-core machine: about 32 M/s).
The issue's targets (a quiet 2-core machine): >= 5,000 panels in <= 20 s at <= 2 GB;
20,000 panels in <= 90 s at <= 4 GB.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from contextlib import nullcontext
from pathlib import Path

import numpy as np
from _probe import probe, probed

#: (n_chord, n_span) of the mirrored wing and (n_theta, n_phi) of the spheroid per size
SIZES = {
    2000: (80, 8, 20, 28),
    5000: (112, 14, 40, 41),
    10000: (160, 20, 60, 55),
    20000: (200, 30, 95, 80),
}


def case_mesh(n: str):
    """A mirrored wing (span 10 m, chord 1 m) and a spheroid (12 m x 1.6 m) 2.5 m below it,
    of about ``n`` panels; ``"aircraft"``: the default aircraft, ``AircraftSpec.aft_engine_jet()``
    (its Kutta wakes as the solver builds them; sigma = -n . Q_inf, no nacelle face flow)."""
    import icecore as ic
    from icecore.geometry.mesh import PanelMesh
    from icecore.geometry.wing import wing_mesh

    if n == "aircraft":
        from icecore.geometry.aircraft import aircraft_mesh
        from icecore.specs import AircraftSpec

        return aircraft_mesh(AircraftSpec.aft_engine_jet())
    nc, ns, nt, nphi = SIZES[int(n)]
    w = wing_mesh(ic.WingSpec(n_chord=nc, n_span=ns, mirror=True))
    s = ic.bodies.spheroid(a=6.0, b=0.8, n_theta=nt, n_phi=nphi)
    te = w.trailing_edge
    cuts = []
    for u, lo in zip(te.upper, te.lower):
        eu = {frozenset((w.quads[u, k], w.quads[u, (k + 1) % 4])) for k in range(4)}
        el = {frozenset((w.quads[lo, k], w.quads[lo, (k + 1) % 4])) for k in range(4)}
        cuts += [tuple(e) for e in eu & el]
    return PanelMesh.from_quads(
        np.vstack([w.vertices, s.vertices + np.array([2.0, 0.0, -2.5])]),
        np.vstack([w.quads, s.quads + len(w.vertices)]),
        trailing_edge=te,
        cut_edges=cuts,
        info=dict(w.info),
    )


def _system(mesh, flow):
    from icecore.flow.solution import PanelSet
    from icecore.flow.solver import wake_panels

    wake = PanelSet.from_corners(wake_panels(mesh, flow))
    sigma = -(mesh.normals @ np.asarray(flow.freestream))
    return wake, mesh.trailing_edge.upper, mesh.trailing_edge.lower, sigma


def run_case(n: str, method: str, out: str) -> dict:
    """One solve in this process (the subprocess side); writes mu to ``out``."""
    import icecore as ic
    from icecore.flow.linear import solve_doublets

    flow = ic.FlowSpec()
    warm = ic.bodies.sphere(n_theta=12, n_phi=24)
    solve_doublets(warm, *_system_closed(warm, flow), far_factor=flow.far_factor, method=method)
    t = time.perf_counter()
    mesh = case_mesh(n)
    wake, up, lo, sigma = _system(mesh, flow)
    t_mesh = time.perf_counter() - t
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    c = time.process_time()
    t = time.perf_counter()
    mu, info = solve_doublets(
        mesh, wake, up, lo, sigma, far_factor=flow.far_factor, method=method, max_dense=10**9
    )
    wall = time.perf_counter() - t
    cpu = time.process_time() - c
    np.save(out, mu)
    info.update(
        wall_s=wall,
        cpu_s=cpu,
        mesh_s=t_mesh,
        rss_before=rss0,
        rss_peak=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
        n_wake=wake.n,
    )
    return info


def _system_closed(mesh, flow):
    from icecore.flow.solution import PanelSet

    none = np.empty(0, dtype=np.int64)
    return (
        PanelSet.from_corners(np.empty((0, 4, 3))),
        none,
        none,
        -(mesh.normals @ np.asarray(flow.freestream)),
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="2000,5000,aircraft,10000,20000")
    ap.add_argument(
        "--direct-max", type=int, default=10000, help="largest size solved densely (16 N² B)"
    )
    ap.add_argument("--case", nargs=3, metavar=("N", "METHOD", "OUT"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.case:
        n, method, out = args.case
        print(json.dumps(run_case(n, method, out)))
        return
    sizes = args.sizes.split(",")
    print(
        "\n| panels | method | wall s | CPU s | assemble s | solve s | GMRES it | peak RSS GB | "
        "above baseline GB | matrices GB | max |mu - mu_direct| / max |mu_direct| | probe M/s | load |"
    )
    print("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    tmp = Path(tempfile.mkdtemp(prefix="bench_solver_"))
    for n in sizes:
        mus = {}
        for method in ("direct", "iterative"):
            if method == "direct" and n != "aircraft" and int(n) > args.direct_max:
                continue
            p = probe()
            out = str(tmp / f"mu_{n}_{method}.npy")
            r = subprocess.run(
                [sys.executable, __file__, "--case", n, method, out],
                capture_output=True,
                text=True,
            )
            if r.returncode:
                print(f"| {n} | {method} | failed: {r.stderr.strip().splitlines()[-1:]} |")
                continue
            info = json.loads(r.stdout.strip().splitlines()[-1])
            mus[method] = np.load(out)
            agree = ""
            if method == "iterative" and "direct" in mus:
                agree = f"{np.abs(mus['iterative'] - mus['direct']).max() / np.abs(mus['direct']).max():.1e}"
            print(
                f"| {info['n_panels']} (+{info['n_wake']} wake) | {method} | {info['wall_s']:.1f} | {info['cpu_s']:.1f} | "
                f"{info['assemble_s']:.1f} | {info['solve_s']:.1f} | {info['iterations']} | "
                f"{info['rss_peak'] / 1e9:.2f} | {(info['rss_peak'] - info['rss_before']) / 1e9:.2f} | "
                f"{info['matrix_bytes'] / 1e9:.2f} | {agree} | {p['mevals_per_s']:.0f} | "
                f"{p['load'][0]:.2f} |",
                flush=True,
            )


if __name__ == "__main__":
    # a --case run prints one JSON line for its parent: no probe there
    with nullcontext() if "--case" in sys.argv else probed():
        main()
