"""Speed of an ice study on the default aircraft (issue 17 item 6), and the "done when"
check of issue 17.

One process, on ``AircraftSpec.aft_engine_jet()`` (6,072 panels, iterative solver) and its
default study: shed along the wing's whole leading edge (the default line),
the collection plane at the fan faces (x = 12.3 m, as the Aircraft page sets it), seed 1.
In this order it times

1. the flow solve (``flow_for``, which also fills the process's flow cache);
2. the fast-field set-up (``flow.fast_field`` on the study's plane and release points;
   its whole-body levels are filled during the first flights, where the pieces read
   them, and that time is printed with step 3);
3. N = 5,000 flights, the first after the set-up (flow and field already built, so
   this is also the cached N = 5,000 of the target <= 15 s); end to end, solve
   included: 1 + 2 + 3 (target <= 40 s);
4. N = 1,000, cached, and the checks of issue 17's "done when": every struck or ingested
   piece's impact point lies within the contact distance of a panel of the component it
   names (and that component holds the nearest panel), and every ``impact_energy`` is
   1/2 m v^2 of the row's mass and velocity to 1e-12; the per-component outcome table
   (``res.risk()``) is printed;
5. N = 500 flights with the flow and field cached (target: <= 3 s on a quiet machine);
6. N = 5,000 again, flow and field cached (a repeat of 3; its footprints must equal 3's).

The targets are for a quiet 2-core machine.  The machine probe (``_probe.py``) runs before
every step; each row gives its wall time, the probe's scale factor then (this machine /
the quiet reference) and wall x scale, the time the step would take at the reference
rate if it slows down like the probe does (an estimate, not a measurement).

    python bench/aircraft_study_speed.py [N_big=5000] [N_small=500] [N_check=1000]
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np
from _probe import probe, probed

import icecore as ic
from icecore.montecarlo.runner import flow_for
from icecore.montecarlo.sampling import field_region
from icecore.particle.kernels.events import surface_distance
from icecore.particle.trajectory import panel_boxes

#: Tolerance of the strike-distance check, m.  A strike is flagged when the piece's
#: centroid comes within ``contact_distance`` of the surface (or enters it); the point
#: kept is the upper end of a bisection to 2^-20 of the step fraction, itself a hit, so
#: it is within the contact distance, or inside the body by at most the travel over the
#: last bisection interval (~1e-8 m at 100 m/s and dt = 2e-4 s).  1 um covers that and
#: rounding; anything beyond it would be a real error.
TOL_M = 1e-6


def default_study(n: int, seed: int = 1) -> ic.StudySpec:
    ac = ic.AircraftSpec.aft_engine_jet()
    plane_x = round(max(c.position[0] + c.fan_depth for c in ac.nacelles), 3)
    return ic.StudySpec(aircraft=ac, plane_x=plane_x, n_trajectories=n, seed=seed)


def check_done_when(res) -> bool:
    """Print and return whether every strike is next to the component it names and every
    energy is 1/2 m v^2."""
    mesh = res.flow.mesh
    corners = np.ascontiguousarray(mesh.corners, dtype=np.float64)
    names = list(mesh.component_names)
    per = {}
    for k, name in enumerate(names):
        b = np.ascontiguousarray(corners[mesh.component == k])
        per[name] = (b, panel_boxes(b))
    f = res.footprints
    hits = f[f["outcome"].isin(["struck", "ingested"])]
    contact = res.spec.contact_distance
    worst, wrong_nearest, bad = 0.0, 0, 0
    for row in hits.itertuples():
        d_named = surface_distance(row.x, row.y, row.z, *per[row.component])
        d_all = min(surface_distance(row.x, row.y, row.z, *per[n]) for n in names)
        worst = max(worst, d_named)
        bad += d_named > contact + TOL_M
        wrong_nearest += d_named > d_all + 1e-12
    ok_dist = bad == 0 and wrong_nearest == 0
    print(
        f"strikes and ingestions: {len(hits)}; distance of the impact point to the named "
        f"component: max {worst * 1e3:.4f} mm (contact distance {contact * 1e3:g} mm, "
        f"tolerance {TOL_M * 1e3:g} mm); beyond it: {bad}; "
        f"named component not the nearest: {wrong_nearest} -> {'OK' if ok_dist else 'FAIL'}"
    )
    v2 = (f["u"] ** 2 + f["v"] ** 2 + f["w"] ** 2).to_numpy()
    e = f["impact_energy"].to_numpy()
    hit = (f["panel"] >= 0).to_numpy()
    half = 0.5 * f["mass"].to_numpy() * f["impact_speed"].to_numpy() ** 2
    rel_speed = np.abs(e[hit] - half[hit]) / np.abs(half[hit])
    rel_row = np.abs(e[hit] - 0.5 * f["mass"].to_numpy()[hit] * v2[hit]) / np.abs(half[hit])
    others = np.abs(e[~hit]).max() if (~hit).any() else 0.0
    ok_e = hit.any() and rel_speed.max() <= 1e-12 and rel_row.max() <= 1e-12 and others == 0.0
    print(
        f"impact energies: {int(hit.sum())} impacts; max |E - 1/2 m s^2| / E = "
        f"{rel_speed.max() if hit.any() else float('nan'):.2e} (s = impact_speed), "
        f"max |E - 1/2 m |(u, v, w)|^2| / E = {rel_row.max() if hit.any() else float('nan'):.2e}; "
        f"largest energy of a piece with no impact {others:g} J -> {'OK' if ok_e else 'FAIL'}"
    )
    return bool(ok_dist and ok_e)


def main() -> None:
    n_big = int(sys.argv[1]) if len(sys.argv) > 1 else 5000
    n_small = int(sys.argv[2]) if len(sys.argv) > 2 else 500
    n_check = int(sys.argv[3]) if len(sys.argv) > 3 else 1000
    rows = []

    def step(label, fn):
        p = probe()
        t = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t
        rows.append((label, dt, p["scale"], os.getloadavg()))
        print(
            f"{label}: {dt:.1f} s (probe scale {p['scale']:.2f}, x scale = {dt * p['scale']:.1f} s; "
            f"load average {', '.join(f'{x:.2f}' for x in os.getloadavg())})",
            flush=True,
        )
        return out

    t = time.perf_counter()
    ic.warmup()
    print(f"warm-up (JIT compile or cache load, not counted): {time.perf_counter() - t:.1f} s")
    big = default_study(n_big)
    where = (
        f"along y = {big.shed.line.start:g}-{big.shed.line.end:g} m"
        if big.shed.line is not None
        else f"span_y = {big.shed.span_y} m"
    )
    print(
        f"study: aft_engine_jet, shed {big.shed.surface or 'wing'} {where}, "
        f"plane_x = {big.plane_x} m, dt = {big.dt:g} s, t_end = {big.t_end:g} s, seed {big.seed}, "
        f"{os.cpu_count()} CPUs",
        flush=True,
    )
    flow = step("flow solve", lambda: flow_for(big))
    print(f"  {flow.mesh.n_panels} panels")
    field = step("fast-field set-up", lambda: flow.fast_field(big.plane_x, **field_region(big)))
    first = step(f"N = {n_big}, first flights", lambda: ic.run_study(big, False, flow=flow))
    fs = field.fill_stats
    print(
        f"  of which filling the whole-body levels where the pieces read them: "
        f"{fs['fill_s']:.1f} s in {fs['fills']} fills"
    )
    e2e = sum(r[1] for r in rows[:3])
    e2e_q = sum(r[1] * r[2] for r in rows[:3])
    print(f"end to end (solve + set-up + first N = {n_big}): {e2e:.1f} s, x scale {e2e_q:.1f} s")

    # the done-when check first (its result should not wait on the cached timings)
    check = default_study(n_check)
    res = step(
        f"N = {n_check}, flow and field cached", lambda: ic.run_study(check, False, flow=flow)
    )
    prefix = res.footprints.equals(first.footprints.iloc[:n_check].reset_index(drop=True))
    print(f"its footprints are the first {n_check} of the N = {n_big} run: {prefix}")
    print(
        f"\nN = {n_check} on the default aircraft, seed {check.seed}: outcomes {res.outcome_counts()}"
    )
    risk = res.risk()
    print(risk.outcomes.to_string(index=False, float_format=lambda v: f"{v:.4f}"))
    print(risk.energy.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    print(risk.ingestion.to_string(index=False, float_format=lambda v: f"{v:.4f}"))
    ok = check_done_when(res)
    print(f"done-when check: {'PASS' if ok else 'FAIL'}\n", flush=True)

    small = default_study(n_small)
    step(f"N = {n_small}, flow and field cached", lambda: ic.run_study(small, False, flow=flow))
    again = step(f"N = {n_big}, flow and field cached", lambda: ic.run_study(big, False, flow=flow))
    same = first.footprints.equals(again.footprints)
    print(f"the two N = {n_big} runs give the same footprints: {same}")

    targets = {
        f"N = {n_small}, flow and field cached": 3.0,
        f"N = {n_big}, flow and field cached": 15.0,
    }
    print(
        "\n| step | wall, s | probe scale | wall x scale, s | target (quiet), s | load (1, 5, 15 min) |"
    )
    print("|---|---:|---:|---:|---:|---|")
    for label, dt, sc, la in rows:
        tg = targets.get(label)
        print(
            f"| {label} | {dt:.1f} | {sc:.2f} | {dt * sc:.1f} | {'' if tg is None else f'{tg:g}'} | "
            f"{', '.join(f'{x:.2f}' for x in la)} |"
        )
    print(f"| end to end (solve + set-up + first N = {n_big}) | {e2e:.1f} | | {e2e_q:.1f} | 40 | |")


if __name__ == "__main__":
    with probed():
        main()
