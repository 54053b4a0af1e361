"""The effect of the body on the footprint (issue 17, item 5): the same pieces shed from the
same station, on the wing alone and on ``thesis_wing_body()``.

Both studies use the same seed, so piece i starts from the same point with the same
attitude, velocity and size in both.  The wing alone is today's Table 3.2 case with the
fast field.  The wing-body uses the exact panel field, because the fast field does not
cover an aircraft yet.  Its nacelle's fan face is at the collection plane x = 6.5 m, on
today's inlet disc.

Printed:
- the outcome counts;
- the crossing statistics (mean and standard deviation of y and z, with standard
  errors);
- the same statistics for the pieces that reach the engine plane: those that crossed,
  plus those ingested at the fan face, which lies on the plane;
- a two-sample KS test of y and of z;
- ingestion: the old disc estimate on the wing alone, beside the wing-body's inlet face;
- the paired change of the crossing point of the pieces that crossed in both.

It writes ``body_effect.json`` and ``body_effect.html`` (both footprints overlaid) into
the output folder.

    python bench/body_effect.py [N] [out_dir]      # default N = 200, out_dir = .
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
import scipy.stats
from _probe import probed

import icecore as ic
from icecore import plots


def _moments(v: np.ndarray) -> dict:
    n = v.size
    if n < 2:
        return {"n": int(n)}
    m, s = float(v.mean()), float(v.std(ddof=1))
    return {
        "n": int(n),
        "mean": m,
        "se_mean": s / math.sqrt(n),
        "std": s,
        "se_std": s / math.sqrt(2 * (n - 1)),
    }


def _plane_points(res) -> tuple[np.ndarray, np.ndarray]:
    """y, z of the pieces that reached the engine plane: crossed, or ingested at the fan
    face (which is on the plane: x within 1 cm of it)."""
    f = res.footprints
    at = (f["outcome"] == "crossed") | (
        (f["outcome"] == "ingested") & (np.abs(f["x"] - res.spec.plane_x) < 0.01)
    )
    return f.loc[at, "y"].to_numpy(), f.loc[at, "z"].to_numpy()


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else Path(".")
    out.mkdir(parents=True, exist_ok=True)
    print(f"load average {os.getloadavg()[0]:.1f}; N = {n}")
    inlet = ic.InletSpec()  # y = 3, z = 0.5, r = 0.5: the wing-body's highlight
    wing = ic.StudySpec(n_trajectories=n, inlet=inlet)
    body = ic.StudySpec(aircraft=ic.AircraftSpec.thesis_wing_body(), n_trajectories=n, inlet=inlet)
    results = {}
    for label, spec in (("wing alone", wing), ("wing-body", body)):
        t = time.perf_counter()
        res = ic.run_study(spec, progress=False)
        print(
            f"{label}: {time.perf_counter() - t:.0f} s ({spec.velocity_model} field, "
            f"{res.flow.mesh.n_panels} panels); {res.outcome_counts()}",
            flush=True,
        )
        results[label] = res
    report: dict = {"n": n}
    for label, res in results.items():
        c = res.crossed
        y, z = _plane_points(res)
        risk = res.risk()
        report[label] = {
            "outcomes": res.outcome_counts(),
            "crossed_y": _moments(c["y"].to_numpy()),
            "crossed_z": _moments(c["z"].to_numpy()),
            "plane_y": _moments(y),
            "plane_z": _moments(z),
            "ingestion": risk.ingestion.to_dict(orient="records"),
            "struck": risk.outcomes[risk.outcomes["outcome"] == "struck"].to_dict(orient="records"),
        }
    a, b = results["wing alone"], results["wing-body"]
    ya, za = _plane_points(a)
    yb, zb = _plane_points(b)
    report["ks_y"] = scipy.stats.ks_2samp(ya, yb)._asdict()
    report["ks_z"] = scipy.stats.ks_2samp(za, zb)._asdict()
    fa, fb = a.footprints, b.footprints
    both = ((fa["outcome"] == "crossed") & (fb["outcome"] == "crossed")).to_numpy()
    dy = (fb["y"] - fa["y"]).to_numpy()[both]
    dz = (fb["z"] - fa["z"]).to_numpy()[both]
    report["paired_crossed_both"] = {"dy": _moments(dy), "dz": _moments(dz)}
    report = json.loads(json.dumps(report, default=float))
    (out / "body_effect.json").write_text(json.dumps(report, indent=1))
    fig = plots.footprint_figure(results, wing=False, inlet=inlet)
    plots.save_figure(fig, out / "body_effect.html", png=False)
    for label in results:
        r = report[label]
        print(
            f"{label}: plane y {r['plane_y'].get('mean', float('nan')):.3f} +- {r['plane_y'].get('se_mean', float('nan')):.3f} m, "
            f"z {r['plane_z'].get('mean', float('nan')):.3f} +- {r['plane_z'].get('se_mean', float('nan')):.3f} m "
            f"(std {r['plane_z'].get('std', float('nan')):.3f}); n = {r['plane_y']['n']}"
        )
        for row in r["ingestion"]:
            print(
                f"  ingestion {row['model']} {row['engine']}: {row['k']}/{row['n']} = {row['p']:.3f} ({row['low']:.3f} - {row['high']:.3f})"
            )
    print(
        f"KS y: D = {report['ks_y']['statistic']:.3f}, p = {report['ks_y']['pvalue']:.3g}; KS z: D = {report['ks_z']['statistic']:.3f}, p = {report['ks_z']['pvalue']:.3g}"
    )
    pc = report["paired_crossed_both"]
    print(
        f"paired (crossed in both, n = {pc['dy']['n']}): dy {pc['dy'].get('mean', float('nan')):.3f} +- {pc['dy'].get('se_mean', float('nan')):.3f} m, "
        f"dz {pc['dz'].get('mean', float('nan')):.3f} +- {pc['dz'].get('se_mean', float('nan')):.3f} m"
    )
    print(f"-> {out}/body_effect.json, body_effect.html")


if __name__ == "__main__":
    with probed():
        main()
