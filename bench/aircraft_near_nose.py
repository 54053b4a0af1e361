"""Near-leading-edge flow at the shed station on the aircraft (thesis_wing_body).

The pieces start 1 cm ahead of the wing's nose.  On the wing alone the default 112 x 6
mesh is within 0.5 % U of the converged panel solution there (README / docs, "Near-leading-
edge flow").  This script checks the same on the wing-body: the reference is the same
aircraft with the wing on the near-nose reference mesh (256 x 21 cosine a side, bare
kernel); the error of the default aircraft (112 x 12 a side) at the same 44 probe points
is reported, with 6 and 24 strips a side, beside it the wing alone's, and how much the
body changes the velocity there.

    python bench/aircraft_near_nose.py
"""

from __future__ import annotations

import os
import time

import numpy as np
from _probe import probed

import icecore as ic
from icecore.validation import NOSE_REFERENCE_MESH, nose_probe_points


def with_wing(ac: ic.AircraftSpec, **wing_fields) -> ic.AircraftSpec:
    comps = [
        c.replace(wing=c.wing.replace(**wing_fields)) if c.name == "wing" else c
        for c in ac.components
    ]
    return ac.replace(components=comps)


def main() -> None:
    flow = ic.FlowSpec()
    bare = flow.model_copy(update={"core_ratio": 0.0})
    pts = nose_probe_points(ic.WingSpec())
    print(f"load average {os.getloadavg()[0]:.1f}; {pts.shape[0]} probe points, y = 1.5-3.5 m")
    ac = ic.AircraftSpec.thesis_wing_body()
    t = time.perf_counter()
    ref_ac = ic.solve_flow(with_wing(ac, **NOSE_REFERENCE_MESH), bare)
    print(f"reference aircraft: {ref_ac.mesh.n_panels} panels, {time.perf_counter() - t:.0f} s")
    v_ref_ac = ref_ac.velocity(pts, core_ratio=0.0)
    v_ac = ic.solve_flow(ac, flow).velocity(pts)
    other = {
        f"wing-body, 112 x {n} a side vs its reference": ic.solve_flow(
            with_wing(ac, n_span=n), flow
        ).velocity(pts)
        for n in (6, 24)
    }
    ref_w = ic.solve_flow(ic.WingSpec(**NOSE_REFERENCE_MESH, mirror=True), bare)
    v_ref_w = ref_w.velocity(pts, core_ratio=0.0)
    v_w = ic.solve_flow(ic.WingSpec(mirror=True), flow).velocity(pts)
    rows = [
        ("wing-body, default 112 x 12 a side vs its reference", v_ac, v_ref_ac),
        ("wing alone (mirrored), 112 x 6 a side vs its reference", v_w, v_ref_w),
        *((label, v, v_ref_ac) for label, v in other.items()),
        ("body effect: wing-body reference - wing reference", v_ref_ac, v_ref_w),
    ]
    stations = np.unique(pts[:, 1])
    head = " | ".join(f"max y={y:g}" for y in stations)
    print(f"| case | median / U | max / U | {head} |\n|---|---:|---:|{'---:|' * stations.size}")
    for label, a, b in rows:
        err = np.linalg.norm(a - b, axis=1) / flow.speed
        per = " | ".join(f"{err[pts[:, 1] == y].max():.4f}" for y in stations)
        print(f"| {label} | {np.median(err):.4f} | {err.max():.4f} | {per} |")


if __name__ == "__main__":
    with probed():
        main()
