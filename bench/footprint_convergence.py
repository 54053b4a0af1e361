"""Footprint convergence study: the Table 3.2 footprint against every numerical knob.

Each row flies the same N pieces (same seed: common random numbers) with one setting
changed from the base case, and reports the outcome fractions, the mean and std of the
crossing y and z, the fraction of crossings below z = 0 and the ingestion probability of
the default inlet disc (y = 3, z = 0.5, r = 0.5 m), each with its standard error.  The
knobs: chordwise panels, spanwise panels (each varied alone), the field core ratio, the
strike margin ``contact_distance`` and the time step.  The thesis's 18 x 5 mesh is run
beside them.

    python bench/footprint_convergence.py --n 4000            # README table (~15 min here)
    python bench/footprint_convergence.py --n 500 --axes core # one axis, quick look

Rows are appended to ``--out`` (JSON lines) as they finish; a rerun skips the rows there.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from _probe import probed

import icecore as ic


def base_spec(n: int, seed: int) -> ic.StudySpec:
    return ic.StudySpec(n_trajectories=n, seed=seed, inlet=ic.InletSpec())


def variants(base: ic.StudySpec) -> dict[str, list[tuple[str, ic.StudySpec]]]:
    w, f = base.wing, base.flow

    def wing(**kw):
        return base.model_copy(update={"wing": w.model_copy(update=kw)})

    def flow(**kw):
        return base.model_copy(update={"flow": f.model_copy(update=kw)})

    nc = sorted({48, 64, w.n_chord, 128, 160})
    ns = sorted({4, w.n_span, 12, 16})
    return {
        "thesis": [
            ("thesis mesh 18 x 5 (cosine)", wing(n_chord=18, n_span=5, chord_spacing="cosine"))
        ],
        "chord": [(f"n_chord = {k}", wing(n_chord=k)) for k in nc],
        "span": [(f"n_span = {k}", wing(n_span=k)) for k in ns],
        "core": [
            (f"core_ratio = {c:g}", flow(core_ratio=c)) for c in sorted({0.05, f.core_ratio, 0.2})
        ],
        "contact": [
            (f"contact_distance = {c * 1e3:g} mm", base.model_copy(update={"contact_distance": c}))
            for c in sorted({0.0, 0.0005, 0.001, base.contact_distance, 0.004})
        ],
        "dt": [
            (f"dt = {d:g} s", base.model_copy(update={"dt": d}))
            for d in sorted({4e-4, base.dt, 1e-4, 5e-5}, reverse=True)
        ],
    }


def statistics(res: ic.StudyResult, spec: ic.StudySpec) -> dict:
    fp = res.footprints
    n = len(fp)
    out = {}
    for k in ("crossed", "struck", "timeout", "diverged"):
        p = float((fp["outcome"] == k).mean())
        out[k] = (p, math.sqrt(p * (1 - p) / n))
    c = fp[fp["outcome"] == "crossed"]
    m = len(c)
    for k in ("y", "z"):
        v = c[k].to_numpy()
        s = float(v.std(ddof=1)) if m > 1 else float("nan")
        out[f"mean_{k}"] = (float(v.mean()), s / math.sqrt(m))
        out[f"std_{k}"] = (s, s / math.sqrt(2 * (m - 1)))
    p = float((c["z"] < 0).mean())
    out["below_z0"] = (p, math.sqrt(p * (1 - p) / m))
    inl = spec.inlet
    hit = ((c["y"] - inl.y) ** 2 + (c["z"] - inl.z) ** 2 <= inl.radius**2).sum()
    p = float(hit / n)
    out["ingestion"] = (p, math.sqrt(p * (1 - p) / n))
    return out


COLS = [
    "crossed",
    "struck",
    "diverged",
    "mean_y",
    "std_y",
    "mean_z",
    "std_z",
    "below_z0",
    "ingestion",
]


def fmt(row: dict) -> str:
    cells = [row["axis"], row["label"], str(row["panels"])]
    for k in COLS:
        v, e = row["stats"][k]
        cells.append(f"{v:.3f} ± {e:.3f}")
    cells.append(f"{row['setup_s']:.0f} + {row['fly_s']:.0f}")
    return "| " + " | ".join(cells) + " |"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=4000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument(
        "--axes", nargs="*", default=["thesis", "chord", "span", "core", "contact", "dt"]
    )
    ap.add_argument("--out", default="artifacts/footprint_convergence.jsonl")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    done = {}
    if out.exists():
        for line in out.read_text().splitlines():
            r = json.loads(line)
            done[(r["axis"], r["label"], r["n"])] = r
    base = base_spec(args.n, args.seed)
    rows = []
    for axis, items in variants(base).items():
        if axis not in args.axes:
            continue
        for label, spec in items:
            key = (axis, label, args.n)
            if key not in done:
                t0 = time.perf_counter()
                sol = ic.solve_flow(spec.wing, spec.flow)
                sol.fast_field(spec.plane_x, y_range=spec.release_y_range)
                t1 = time.perf_counter()
                res = ic.run_study(spec, flow=sol)
                r = {
                    "axis": axis,
                    "label": label,
                    "n": args.n,
                    "panels": sol.mesh.n_panels,
                    "setup_s": t1 - t0,
                    "fly_s": time.perf_counter() - t1,
                    "stats": statistics(res, spec),
                }
                with out.open("a") as fh:
                    fh.write(json.dumps(r) + "\n")
                done[key] = r
            rows.append(done[key])
            print(fmt(done[key]), flush=True)
    print()
    print("| axis | setting | panels | " + " | ".join(COLS) + " | set-up + fly (s) |")
    print("|" + "---|" * (len(COLS) + 4))
    for r in rows:
        print(fmt(r))


if __name__ == "__main__":
    with probed():
        main()
