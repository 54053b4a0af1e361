"""Near-leading-edge flow: error of the field velocity against the converged panel solution.

The pieces start 1 cm ahead of a nose of radius 1.6 cm, so the velocity they fly through
at 5 mm - 10 cm from the nose must converge to the potential flow.  This script builds the
reference (unregularised panel solution on fine cosine meshes, which must agree among
themselves), then reports the error of other meshes / cores at the same points.

    python bench/near_field_study.py            # the table in the README
    python bench/near_field_study.py --quick    # fewer settings
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from _probe import probed

import icecore as ic
from icecore.specs import THESIS_MESH
from icecore.validation import NOSE_REFERENCE_MESH, nose_probe_points


def velocity(wing: ic.WingSpec, flow: ic.FlowSpec, pts: np.ndarray, core=None) -> np.ndarray:
    return ic.solve_flow(wing, flow).velocity(pts, core_ratio=core)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    flow = ic.FlowSpec()
    base = ic.WingSpec()
    pts = nose_probe_points(base)
    U = flow.speed
    bare = flow.model_copy(update={"core_ratio": 0.0})
    t0 = time.perf_counter()
    ref = velocity(ic.WingSpec(**NOSE_REFERENCE_MESH), bare, pts, 0.0)
    print(f"reference: bare kernel on {NOSE_REFERENCE_MESH} ({time.perf_counter() - t0:.1f} s)")
    for mesh in (
        {"n_chord": 192, "n_span": 21, "chord_spacing": "cosine", "span_spacing": "cosine"},
        {"n_chord": 192, "n_span": 6, "chord_spacing": "nose"},
    ):
        d = np.linalg.norm(velocity(ic.WingSpec(**mesh), bare, pts, 0.0) - ref, axis=1) / U
        print(
            f"  bare {mesh['n_chord']} x {mesh['n_span']} {mesh['chord_spacing']}: median {np.median(d):.4f} max {d.max():.4f} U from it"
        )
    shed = np.flatnonzero((pts[:, 0] == -0.01) & (pts[:, 1] == 3.0))[0]
    print(f"at the shed point (-0.01, 3, 0): u, w = {ref[shed, 0]:.2f}, {ref[shed, 2]:.2f} m/s\n")
    print(
        "| mesh | chord spacing | core_ratio | median error / U | max error / U | u, w at the shed point (m/s) |"
    )
    print("|---|---|---|---:|---:|---|")
    rows = [({**THESIS_MESH}, None)]
    ncs = (48, 112) if args.quick else (48, 64, 80, 96, 112, 160)
    rows += [({"n_chord": k, "n_span": 6}, None) for k in ncs]
    rows += [
        ({"n_chord": 112, "n_span": k}, None) for k in ((4, 10) if args.quick else (4, 10, 16))
    ]
    rows += [({}, c) for c in (0.0, 0.05, 0.2)]
    rows += [({"n_chord": 112, "chord_spacing": "cosine"}, None)]
    for mesh, core in rows:
        w = base.model_copy(update=mesh)
        v = velocity(w, flow, pts, core)
        e = np.linalg.norm(v - ref, axis=1) / U
        c = flow.core_ratio if core is None else core
        print(
            f"| {w.n_chord} x {w.n_span} | {w.chord_spacing} | {c:g} | {np.median(e):.4f} | {e.max():.4f} | {v[shed, 0]:.1f}, {v[shed, 2]:.1f} |",
            flush=True,
        )


if __name__ == "__main__":
    with probed():
        main()
