"""Flow-solver benchmark: assembly and solve time vs panel count, and field-velocity
throughput (panel-point evaluations per second) against a plain NumPy implementation of
the same kernel, in the same process.

    python bench/bench_flow.py            # full (up to ~4,000 panels)
    python bench/bench_flow.py --quick
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np
from _probe import probed

from icecore.flow.kernels.velocity import field_velocity
from icecore.flow.solver import solve_flow
from icecore.specs import FlowSpec, WingSpec


def numpy_field_velocity(points, corners, normals, sigma, mu, qinf, core_ratio, sizes):
    """The exact near-field kernel (no far-field switch) written with NumPy broadcasting:
    the same formulas as icecore.flow.kernels.influence.quad_velocities, vectorised over
    points x panels."""
    P = points[:, None, None, :]  # (M,1,1,3)
    a = P - corners[None]  # (M,N,4,3) P - c_k
    r = np.linalg.norm(a, axis=-1)  # (M,N,4)
    core2 = (core_ratio * sizes)[None, :, None] ** 2
    rc = np.sqrt(r * r + core2)
    e = np.roll(corners, -1, axis=1) - corners  # (N,4,3)
    d = np.linalg.norm(e, axis=-1)[None]  # (1,N,4)
    a1 = np.roll(a, -1, axis=2)
    r1 = np.roll(r, -1, axis=2)
    rc1 = np.roll(rc, -1, axis=2)
    with np.errstate(divide="ignore", invalid="ignore"):
        lg = np.where(d > 1e-10, np.log((rc + rc1 + d) / (rc + rc1 - d)) / d, 0.0)
        nu = np.cross(e, normals[:, None, :])[None]  # (1,N,4,3) e x n
        vs = (lg[..., None] * nu).sum(axis=2)
        cr = np.cross(a, a1)
        c2 = (cr * cr).sum(-1) + core2 * d * d
        f = ((e[None] * (a / r[..., None] - a1 / r1[..., None])).sum(-1)) / c2
        f = np.where((d > 1e-10) & (c2 > 0), f, 0.0)
        vd = (f[..., None] * cr).sum(axis=2)
    # solid angle of the two triangles (van Oosterom & Strackee), vectors from P to corners
    b = -a

    def tri(i, j, k):
        A, B, C = b[:, :, i], b[:, :, j], b[:, :, k]
        ra, rb, rcc = r[:, :, i], r[:, :, j], r[:, :, k]
        num = (A * np.cross(B, C)).sum(-1)
        den = ra * rb * rcc + (A * B).sum(-1) * rcc + (A * C).sum(-1) * rb + (B * C).sum(-1) * ra
        return -2 * np.arctan2(num, den)

    omega = tri(0, 1, 2) + tri(0, 2, 3)
    vs = vs + omega[..., None] * normals[None]
    v = (sigma[None, :, None] * vs + mu[None, :, None] * vd).sum(axis=1) / (4 * np.pi)
    return qinf + v


def timeit(fn, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    flow = FlowSpec()
    sizes = [(18, 5), (24, 10), (36, 20), (48, 30), (60, 40), (80, 48)]
    if args.quick:
        sizes = sizes[:3]
    solve_flow(WingSpec(n_chord=8, n_span=2, chord_spacing="cosine"), flow)  # compile
    print("## Assembly and solve vs panel count (Table 3.2 wing, 2 threads)\n")
    print("| panels | assemble (s) | solve (s) | total (s) |\n|---:|---:|---:|---:|")
    big = None
    for nc, ns in sizes:
        t = time.perf_counter()
        sol = solve_flow(WingSpec(n_chord=nc, n_span=ns, chord_spacing="cosine"), flow)
        tot = time.perf_counter() - t
        print(
            f"| {sol.mesh.n_panels} | {sol.timings['assemble_s']:.3f} | {sol.timings['solve_s']:.3f} | {tot:.3f} |",
            flush=True,
        )
        big = sol
    sol = solve_flow(WingSpec(), flow)
    rng = np.random.default_rng(0)
    n_pts = 20000
    pts = np.column_stack(
        [rng.uniform(-1, 7, n_pts), rng.uniform(0, 5, n_pts), rng.uniform(-2, 2, n_pts)]
    )
    n_panels = sol.panels.n
    print(f"\n## Field velocity, Table 3.2 wing ({n_panels} panels incl. wake), {n_pts} points\n")
    print(
        "Panel-point evaluations per second; `edge` is the production kernel (FlowSolution.velocity),"
    )
    print("`panel` the panel-by-panel sum with and without the far-field switch; NumPy is the same")
    print("exact kernel vectorised with broadcasting over points x panels.\n")
    print(
        "| threads | kernel | evals/s (M) | NumPy evals/s (M) | ratio to NumPy |\n|---:|---|---:|---:|---:|"
    )
    p = sol.panels
    sig, mu = sol.strengths
    core = sol.flow.core_ratio
    n_np = 400
    t_np = timeit(
        lambda: numpy_field_velocity(
            pts[:n_np], p.corners, p.normals, sig, mu, sol.qinf, core, p.sizes
        ),
        2,
    )
    np_rate = n_np * n_panels / t_np
    exact_args = (p.corners, p.centroids, p.normals, p.areas, p.sizes, sig, mu, 0.0, core, sol.qinf)
    far_args = exact_args[:7] + (sol.flow.far_factor,) + exact_args[8:]
    ref = field_velocity(pts[:n_np], *exact_args)
    check = numpy_field_velocity(pts[:n_np], p.corners, p.normals, sig, mu, sol.qinf, core, p.sizes)
    assert np.allclose(ref, check, atol=1e-9), "NumPy and Numba kernels disagree"
    bare = sol.field_tables(0.0)
    assert np.allclose(
        bare.velocity(pts[:n_np]),
        field_velocity(pts[:n_np], *(exact_args[:8] + (0.0, sol.qinf))),
        atol=1e-9,
    )
    tables = sol.field_tables()
    for threads in (1, 2):
        numba.set_num_threads(threads)
        cases = (
            ("edge (exact)", lambda: tables.velocity(pts)),
            ("panel (exact)", lambda: field_velocity(pts, *exact_args)),
            (
                f"panel (far x{sol.flow.far_factor:g})",
                lambda: field_velocity(pts, *far_args),
            ),
        )
        for label, fn in cases:
            t = timeit(fn)
            rate = n_pts * n_panels / t
            print(
                f"| {threads} | {label} | {rate / 1e6:.1f} | {np_rate / 1e6:.2f} | {rate / np_rate:.0f}x |",
                flush=True,
            )
    far = field_velocity(pts, *far_args)
    exact = field_velocity(pts, *exact_args)
    print(
        f"\nfar-field switch at {sol.flow.far_factor:g} sizes: max |dV| = {np.abs(far - exact).max():.3g} m/s "
        f"({np.abs(far - exact).max() / sol.flow.speed:.2g} U)"
    )
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    if big is not None:
        print(f"\nlargest case: {big.mesh.n_panels} panels")


if __name__ == "__main__":
    with probed():
        main()
