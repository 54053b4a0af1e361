"""Where a new geometry's fast-field set-up goes (issue 19 item 3), Table 3.2 case.

    python bench/setup_cost.py [--span-panels 6 24]

For each whole-body lattice level of the default plan (:func:`icecore.flow.fastfield._plan_wing`)
it prints the nodes, how many of the tree's clusters a node is within ``theta`` radii of
(those are summed panel by panel, not by their expansion) and the panel elements (edges
and source quads) that makes, against the whole body's, and the measured time a point of
the level costs in the tree sum (both unit solutions of the basis, 2 threads).

The set-up is these sums at every node and every checked cell centre.  A cluster is
accepted beyond ``theta`` (6) times its radius, and a cluster's radius cannot be smaller
than half its longest panel: on the thesis wing's 6 spanwise panels (0.83 m long over the
5 m span) every cluster is about 0.5 m across, so every point within some 3 m of the wing
sums most of the body exactly.  ``--span-panels`` repeats the count for finer spanwise
meshes of the same wing (counts only, no timing), to show how much of the exact share is
the panels' length.
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np
from _probe import probed

import icecore as ic
from icecore.flow import fastfield as F
from icecore.montecarlo.runner import flow_for
from icecore.montecarlo.sampling import field_region


def _counts(spec: ic.StudySpec, timed: bool) -> None:
    flow = flow_for(spec)
    region = field_region(spec)
    plan = F._plan_wing(flow, spec.plane_x, None, None, 48, True, region["y_range"])
    tree = F.cluster_tree(flow, plan.labels, 6.0)
    elements = np.diff(tree.e_off) + np.diff(tree.s_off)
    radius = np.sqrt(tree.radius2)
    print(
        f"{spec.wing.n_span} spanwise panels, {flow.mesh.n_panels} panels: {tree.n} clusters, "
        f"radius median {np.median(radius):.2f} m (max {radius.max():.2f}), "
        f"{elements.sum()} elements"
    )
    print("| h (m) | nodes | clusters exact / point | elements exact / point | us / point |")
    print("|---:|---:|---:|---:|---:|")
    anchor = flow.mesh.vertices.min(axis=0)
    units = None
    if timed:
        basis = F._basis_of(flow)
        units = [basis.unit_solutions[k] for k in basis.keys] if basis else [flow]
        both = F.cluster_tree(units, plan.labels, 6.0, structural=True)
    for (lo, hi), h in zip(plan.boxes, plan.spacings):
        origin, n, _ = F._lattice(lo, hi, h, anchor)
        pts = origin + h * F._index_box(np.zeros(3, np.int64), n)
        d2 = ((pts[:, None, :] - tree.centres[None]) ** 2).sum(axis=-1)
        near = d2 < tree.theta**2 * tree.radius2[None]
        per_point = ""
        if timed:
            sample = np.ascontiguousarray(pts[:: max(len(pts) // 2000, 1)])
            both.velocity(sample[:10])
            t = time.perf_counter()
            both.velocity(sample)
            per_point = f"{(time.perf_counter() - t) / len(sample) * 1e6:.0f}"
        print(
            f"| {h:.3f} | {len(pts)} | {near.sum(axis=1).mean():.1f} of {tree.n} | "
            f"{(near * elements[None]).sum(axis=1).mean():.0f} of {elements.sum()} | "
            f"{per_point} |",
            flush=True,
        )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--span-panels", type=int, nargs="*", default=[6, 24])
    args = ap.parse_args()
    numba.set_num_threads(2)
    base = ic.StudySpec()
    for k, n_span in enumerate(args.span_panels):
        _counts(base.replace(wing=base.wing.replace(n_span=n_span)), timed=k == 0)


if __name__ == "__main__":
    with probed():
        main()
