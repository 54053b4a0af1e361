"""What M = 0.35 (the thesis's 113 m/s at 0.77 kg/m³: ISA 4,580 m) does to the default study.

Run: ``NUMBA_THREADING_LAYER=omp python bench/compressibility_effect.py [n_trajectories]``

Prints the velocity near the nose at the shed station (the shed point and a few points
ahead of it) at M = 0 and M = 0.35, and the default footprint on the same pieces (same
seed): crossed / struck fractions, mean y and z of the crossings, and the ingestion
fraction through the default ``InletSpec`` disc.  A physics measurement, not a benchmark.
"""

from __future__ import annotations

import hashlib
import sys
import warnings

import numpy as np

import icecore as ic


def digest(df) -> str:
    cols = [c for c in ("y", "z", "t", "u", "v", "w", "outcome") if c in df]
    h = hashlib.sha1()
    for c in cols:
        h.update(np.ascontiguousarray(df[c].to_numpy()).tobytes())
    return h.hexdigest()[:16]


def main(n: int = 500) -> None:
    base = ic.StudySpec(n_trajectories=n, inlet=ic.InletSpec())
    iso = ic.FlowSpec.at_altitude(4580.0, 113.0)
    print(f"ISA 4580 m: density {iso.density:.4f} kg/m3, M = {iso.mach:.4f}")
    y = base.shed.span_y
    pts = np.array([[-d, y, 0.0] for d in (0.01, 0.02, 0.05, 0.10)])
    rows = {}
    for mach in (0.0, 0.35):
        flow = base.flow.replace(mach=mach)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            sol = ic.solve_flow(base.wing, flow)
        for w in caught:
            print("  warning:", w.message)
        v = sol.velocity(pts)
        print(
            f"M = {mach}: CL {sol.cl:.4f} (Kutta-Joukowski {sol.cl_kutta_joukowski:.4f}), "
            f"min Cp {sol.cp.min():.3f}"
        )
        for p, vv in zip(pts, v):
            print(
                f"   V({p[0]:+.2f}, {p[1]:.1f}, {p[2]:.1f}) = ({vv[0]:7.2f}, {vv[1]:6.2f}, {vv[2]:7.2f}) m/s"
            )
        res = ic.run_study(base.replace(flow=flow), progress=False, flow=sol)
        fp = res.footprints
        crossed = fp[fp.outcome == "crossed"]
        r = ic.InletSpec()
        inside = ((crossed.y - r.y) ** 2 + (crossed.z - r.z) ** 2) <= r.radius**2
        rows[mach] = dict(
            crossed=float((fp.outcome == "crossed").mean()),
            struck=float((fp.outcome == "struck").mean()),
            mean_y=float(crossed.y.mean()),
            mean_z=float(crossed.z.mean()),
            ingested=float(inside.sum() / len(fp)),
            digest=digest(fp),
        )
        print("  ", rows[mach])
    a, b = rows[0.0], rows[0.35]
    print(
        f"shift M 0 -> 0.35: mean y {b['mean_y'] - a['mean_y']:+.4f} m, mean z "
        f"{b['mean_z'] - a['mean_z']:+.4f} m, ingested {b['ingested'] - a['ingested']:+.4f}, "
        f"struck {b['struck'] - a['struck']:+.4f}"
    )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 500)
