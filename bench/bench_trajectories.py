"""Trajectory throughput on the thesis's Table 3.2 case; prints numbers, not pass/fail.

Reports
-------
* trajectories per second (each flown to its event: plane x = 6.5 m, strike or t_end) at
  dt = 1e-3 s (the thesis's setting) and at the default dt, on 1 and 2 threads; the fast
  field is planned as a study plans it (``field_region`` of the default study, whose
  release point these pieces share: grids next to the wing at the release station, and
  the release grids along the leading edge).  Planned for the whole span without release
  grids, as a bare ``simulate_batch`` call does, the same flights ran at about half the
  rate (1,184-1,590 against 2,584-2,861 trajectories/s, dt 2e-4 s, 2 threads, probe
  0.59-0.92, December 2026);
* the per piece-step cost against a plain NumPy implementation of the same RK4 step,
  vectorised over the pieces (field velocity vectorised over the edge/vertex tables of
  the panel solution, i.e. the same sum the jitted field kernel does), run in this
  process on the same pieces; the NumPy step is first checked against the kernel's;
* the first-call JIT compile time (fresh ``NUMBA_CACHE_DIR`` in a subprocess) and the
  start time of a second process that loads the kernels from that cache.

Targets (from the issue, not asserted): >= 1,000 trajectories/s on 2 threads at dt = 1e-3,
>= 20x the NumPy step, cached start under 3 s.

Usage::

    python bench/bench_trajectories.py [--n 1000] [--seed 1]
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _probe import probed  # noqa: E402
from dt_study import initial_conditions  # noqa: E402

from icecore.flow.kernels import field_layout as slot  # noqa: E402
from icecore.flow.kernels.tables import TREE_ROWS  # noqa: E402
from icecore.flow.solver import solve_flow  # noqa: E402
from icecore.montecarlo.sampling import field_region  # noqa: E402
from icecore.particle import DEFAULT_DT, euler_to_quaternion, simulate_batch  # noqa: E402
from icecore.particle.kernels import aero, integrator  # noqa: E402
from icecore.particle.plate import plate_params  # noqa: E402
from icecore.specs import FlowSpec, PlateSpec, StudySpec, WingSpec  # noqa: E402

FOUR_PI = 4.0 * math.pi


# --------------------------------------------------------------------------- NumPy reference
def numpy_field_velocity(points: np.ndarray, field: tuple) -> np.ndarray:
    """Total velocity (n, 3) m/s at ``points`` (n, 3) m: the edge/vertex sum of
    :func:`icecore.flow.kernels.velocity.edge_point_velocity`, vectorised over points x edges."""
    verts, vcore2, edges, elen, ecore2, gamma, esrc, squads, ssrc, qinf = field
    rel = points[:, None, :] - verts[None, :, :]  # (n, V, 3) P - v
    r2 = np.einsum("nvk,nvk->nv", rel, rel)
    r = np.sqrt(r2)
    rc = np.sqrt(r2 + vcore2[None, :])
    ia, ib = edges[:, 0], edges[:, 1]
    a, b = rel[:, ia], rel[:, ib]  # (n, E, 3)
    ra, rb = rc[:, ia], rc[:, ib]
    d = elen[None, :]
    den = ra + rb - d
    ok = den > 1e-14 * d
    lg = np.where(ok, np.log(np.where(ok, (ra + rb + d) / np.where(ok, den, 1.0), 1.0)), 0.0)
    u = np.einsum("ne,ek->nk", lg, esrc)
    c = np.cross(a, b)
    c2 = np.einsum("nek,nek->ne", c, c) + ecore2[None, :]
    ok2 = (gamma[None, :] != 0.0) & (c2 > (1e-12 * d) ** 2) & (ra > 0) & (rb > 0)
    e = a - b
    f = (
        gamma[None, :]
        * np.einsum("nek,nek->ne", e, a / ra[..., None] - b / rb[..., None])
        / np.where(ok2, c2, 1.0)
    )
    u += np.einsum("ne,nek->nk", np.where(ok2, f, 0.0), c)
    # source panels' solid angles
    p0, p1, p2, p3 = (-rel[:, squads[:, k]] for k in range(4))  # vectors P -> corner
    q0, q1, q2, q3 = (r[:, squads[:, k]] for k in range(4))

    def dot(x, y):
        return np.einsum("nsk,nsk->ns", x, y)

    n1 = dot(p0, np.cross(p1, p2))
    d1 = q0 * q1 * q2 + dot(p0, p1) * q2 + dot(p0, p2) * q1 + dot(p1, p2) * q0
    n2 = dot(p0, np.cross(p2, p3))
    d2 = q0 * q2 * q3 + dot(p0, p2) * q3 + dot(p0, p3) * q2 + dot(p2, p3) * q0
    z1 = (n1 == 0.0) & (d1 <= 0.0)
    z2 = (n2 == 0.0) & (d2 <= 0.0)
    n1, d1 = np.where(z1, 0.0, n1), np.where(z1, 1.0, d1)
    n2, d2 = np.where(z2, 0.0, n2), np.where(z2, 1.0, d2)
    omega = -2.0 * np.arctan2(n1 * d2 + n2 * d1, d1 * d2 - n1 * n2)
    u += omega @ ssrc
    return qinf[None, :] + u / FOUR_PI


def numpy_rhs(y: np.ndarray, p: np.ndarray, field: tuple, rho: float, g: float) -> np.ndarray:
    """Vectorised :func:`icecore.particle.kernels.integrator.plate_rhs` for the default laws
    (``lindenburg``, ``linear`` centre of pressure, ``linear`` spin law); y (n, 13)."""
    assert np.all(p[:, aero.P_CN_LAW] == aero.CN_LINDENBURG) and np.all(
        p[:, aero.P_MOMENT_LAW] == aero.MOMENT_LINEAR
    )
    L, l, m = p[:, aero.P_LENGTH], p[:, aero.P_WIDTH], p[:, aero.P_MASS]
    ix, iy, iz, k, f = (
        p[:, aero.P_IX],
        p[:, aero.P_IY],
        p[:, aero.P_IZ],
        p[:, aero.P_K],
        p[:, aero.P_P0_FACTOR],
    )
    qw, qx, qy, qz = y[:, 6], y[:, 7], y[:, 8], y[:, 9]
    P, Q, R = y[:, 10], y[:, 11], y[:, 12]
    rel = numpy_field_velocity(y[:, 0:3], field) - y[:, 3:6]
    inv = 1.0 / (qw * qw + qx * qx + qy * qy + qz * qz)
    rot = np.empty((y.shape[0], 3, 3))
    rot[:, 0, 0] = (qw * qw + qx * qx - qy * qy - qz * qz) * inv
    rot[:, 0, 1] = 2 * (qx * qy - qw * qz) * inv
    rot[:, 0, 2] = 2 * (qx * qz + qw * qy) * inv
    rot[:, 1, 0] = 2 * (qx * qy + qw * qz) * inv
    rot[:, 1, 1] = (qw * qw - qx * qx + qy * qy - qz * qz) * inv
    rot[:, 1, 2] = 2 * (qy * qz - qw * qx) * inv
    rot[:, 2, 0] = 2 * (qx * qz - qw * qy) * inv
    rot[:, 2, 1] = 2 * (qy * qz + qw * qx) * inv
    rot[:, 2, 2] = (qw * qw - qx * qx - qy * qy + qz * qz) * inv
    body = np.einsum("nji,nj->ni", rot, rel)
    ub, vb, wb = body[:, 0], body[:, 1], body[:, 2]
    v2 = ub * ub + vb * vb + wb * wb
    vv = np.sqrt(v2)
    live = vv > aero.VR_EPS
    vs = np.where(live, vv, 1.0)
    sa = np.minimum(1.0, np.abs(wb) / vs)
    s = np.sqrt(ub * ub + vb * vb)
    den = L * np.abs(vb) + l * np.abs(ub)
    c = np.where(den > 0, L * l * s / np.where(den > 0, den, 1.0), L)
    ar = L * l / (c * c)
    cn = 2 * sa * (1 / (0.56 + 0.44 * sa) - 0.41 * (1 - np.exp(-17 / ar)))
    fz = np.where(live, 0.5 * rho * v2 * L * l * cn * np.sign(wb), 0.0)
    ex, ey = L * ub, l * vb
    en = np.sqrt(ex * ex + ey * ey)
    d = 0.25 * c * (1 - np.arcsin(sa) / (0.5 * np.pi))
    ens = np.where(en > 0, en, 1.0)
    xcp = np.where(live & (en > 0), -d * ex / ens, 0.0)
    ycp = np.where(live & (en > 0), -d * ey / ens, 0.0)
    mx = ycp * fz + np.where(
        live, 0.5 * rho * l * l * L * k * (v2 * np.sign(P) - vv * P * l / (2 * f)), 0.0
    )
    my = -xcp * fz + np.where(
        live, 0.5 * rho * L * L * l * k * (v2 * np.sign(Q) - vv * Q * L / aero.Q0_FACTOR), 0.0
    )
    dy = np.empty_like(y)
    dy[:, 0:3] = y[:, 3:6]
    dy[:, 3:6] = rot[:, :, 2] * (fz / m)[:, None]
    dy[:, 5] -= g
    dy[:, 6] = 0.5 * (-qx * P - qy * Q - qz * R)
    dy[:, 7] = 0.5 * (qw * P + qy * R - qz * Q)
    dy[:, 8] = 0.5 * (qw * Q + qz * P - qx * R)
    dy[:, 9] = 0.5 * (qw * R + qx * Q - qy * P)
    dy[:, 10] = (mx - (iz - iy) * Q * R) / ix
    dy[:, 11] = (my - (ix - iz) * R * P) / iy
    dy[:, 12] = -(iy - ix) * P * Q / iz
    return dy


def numpy_rk4_step(y, k1, dt, p, field, rho, g):
    """One RK4 step for all pieces, k1 = f(y) given (as the kernel does), q renormalised."""
    k2 = numpy_rhs(y + 0.5 * dt * k1, p, field, rho, g)
    k3 = numpy_rhs(y + 0.5 * dt * k2, p, field, rho, g)
    k4 = numpy_rhs(y + dt * k3, p, field, rho, g)
    out = y + dt / 6 * (k1 + 2 * (k2 + k3) + k4)
    out[:, 6:10] /= np.linalg.norm(out[:, 6:10], axis=1, keepdims=True)
    return out, numpy_rhs(out, p, field, rho, g)


# --------------------------------------------------------------------------- compile time
_CHILD = textwrap.dedent(
    """
    import time
    t0 = time.perf_counter()
    import numpy as np
    from icecore.particle import simulate_batch
    from icecore.specs import FlowSpec, PlateSpec
    t1 = time.perf_counter()
    simulate_batch(FlowSpec(), PlateSpec(), np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3)), dt=1e-3, t_end=0.01, plane_x=1.0)
    t2 = time.perf_counter()
    print(f"{t1 - t0:.3f} {t2 - t1:.3f}")
    """
)


def _child_times(cache_dir: str) -> tuple[float, float, float]:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    t0 = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", _CHILD], env=env, capture_output=True, text=True, check=True
    )
    wall = time.perf_counter() - t0
    imp, call = (float(x) for x in out.stdout.split())
    return wall, imp, call


# --------------------------------------------------------------------------- main
def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--numpy-steps", type=int, default=20)
    ap.add_argument("--skip-compile", action="store_true")
    args = ap.parse_args()

    print(
        f"machine: {os.cpu_count()} cores, numba {numba.__version__}, threading layer "
        f"{os.environ.get('NUMBA_THREADING_LAYER', 'default')}, NUMBA_NUM_THREADS {numba.config.NUMBA_NUM_THREADS}\n"
    )
    if not args.skip_compile:
        with tempfile.TemporaryDirectory() as cache:
            cold = _child_times(cache)
            warm = _child_times(cache)
        print("| process | wall (s) | import (s) | first batch call (s) |")
        print("|---|---|---|---|")
        print(f"| fresh cache (JIT compile) | {cold[0]:.2f} | {cold[1]:.2f} | {cold[2]:.2f} |")
        print(f"| second process (cached) | {warm[0]:.2f} | {warm[1]:.2f} | {warm[2]:.2f} |\n")

    flow = FlowSpec()
    sol = solve_flow(WingSpec(), flow)
    plate = PlateSpec()
    pos, vel, euler = initial_conditions(args.n, args.seed)
    # the default study's field plan: its release point is these pieces' (-0.01, 3, 0) m
    region = field_region(StudySpec())
    assert np.allclose(region["release_line"].points, pos[:1])
    # load the kernels and build the fast field outside the timings
    simulate_batch(sol, plate, pos[:4], vel[:4], euler[:4], dt=1e-3, t_end=0.01, **region)

    print(
        f"Table 3.2 case: {sol.mesh.n_panels} body + {sol.wake.n} wake panels, "
        f"field tables {sol.field_tables().args()[0].shape[0]} vertices / {sol.field_tables().args()[2].shape[0]} edges / "
        f"{sol.field_tables().args()[7].shape[0]} source panels; N = {args.n}, stop at plane x = 6.5 m\n"
    )
    print(
        "| dt (s) | velocity model | threads | trajectories/s | mean steps | us per piece-step (x threads) | crossed | struck |"
    )
    print("|---|---|---|---|---|---|---|---|")
    per_step = {}
    for dt in sorted({1e-3, DEFAULT_DT}, reverse=True):
        for model in ("exact", "fast"):
            for threads in (1, 2):
                best = np.inf
                for _ in range(2):
                    t0 = time.perf_counter()
                    r = simulate_batch(
                        sol,
                        plate,
                        pos,
                        vel,
                        euler,
                        dt=dt,
                        t_end=1.0,
                        plane_x=6.5,
                        threads=threads,
                        velocity_model=model,
                        **(region if model == "fast" else {}),
                    )
                    best = min(best, time.perf_counter() - t0)
                steps = int(r.steps.sum())
                us = best * threads / steps * 1e6
                if model == "exact":
                    per_step[(dt, threads)] = best / steps
                f = r.fractions()
                print(
                    f"| {dt:g} | {model} | {threads} | {args.n / best:,.0f} | {steps / args.n:.1f} | {us:.1f} | {f['crossed']:.3f} | {f['struck']:.3f} |",
                    flush=True,
                )

    # ---- NumPy reference step on the same pieces (their initial states), dt = 1e-3
    field = sol.field_tables().args()
    p = plate_params(plate, flow, args.n)
    y = np.empty((args.n, 13))
    y[:, 0:3], y[:, 3:6], y[:, 6:10], y[:, 10:13] = pos, vel, euler_to_quaternion(euler), 0.0
    k1 = numpy_rhs(y, p, field, flow.density, flow.gravity)
    # check: the NumPy step equals the kernel's step
    ta, tb, tcn = np.zeros(1), np.zeros(1), np.zeros((1, 1))
    kfield = sol.exact_field().flat_args()  # the same exact sum, in the kernels' layout
    nb, nw = kfield[slot.BODY_VERTS].shape[0], kfield[slot.WAKE_VERTS].shape[0]
    scratch = np.empty((nb + TREE_ROWS + nw, 5))
    worst = 0.0
    y1, _ = numpy_rk4_step(y, k1, 1e-3, p, field, flow.density, flow.gravity)
    for i in range(min(args.n, 50)):
        kk = np.zeros(16)
        integrator.plate_rhs(
            y[i], kk, p[i], ta, tb, tcn, kfield, scratch, flow.density, flow.gravity
        )
        out = np.zeros(16)
        w = np.zeros((5, 16))
        integrator.rk4_step(
            y[i],
            kk,
            1e-3,
            out,
            w[0],
            w[1],
            w[2],
            w[3],
            w[4],
            p[i],
            ta,
            tb,
            tcn,
            kfield,
            scratch,
            flow.density,
            flow.gravity,
        )
        worst = max(worst, float(np.max(np.abs(out[:13] - y1[i]) / (1.0 + np.abs(y1[i])))))
    yy, kk = y, k1
    t0 = time.perf_counter()
    for _ in range(args.numpy_steps):
        yy, kk = numpy_rk4_step(yy, kk, 1e-3, p, field, flow.density, flow.gravity)
    np_step = (time.perf_counter() - t0) / (args.numpy_steps * args.n)
    print(
        f"\nNumPy RK4 step (vectorised over {args.n} pieces, 4 field evaluations per step): {np_step * 1e6:.1f} us per piece-step; "
        f"agrees with the kernel's step to {worst:.1e} (relative)"
    )
    for (dt, threads), t in sorted(per_step.items()):
        print(
            f"  jitted (exact velocity model), dt = {dt:g}, {threads} thread(s): {t * 1e6:.2f} us per piece-step (wall) -> {np_step / t:.0f}x NumPy"
        )


if __name__ == "__main__":
    with probed():
        main()
