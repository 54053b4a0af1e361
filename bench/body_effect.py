"""The effect of the body on the footprint (issue 17, item 5): the same pieces shed from the
same station, on the wing alone and on ``thesis_wing_body()``.

Both studies use the same seed, so piece i starts from the same point with the same
attitude, velocity and size in both.  The wing alone is the Table 3.2 case; the
wing-body is ``AircraftSpec.thesis_wing_body()`` (its starboard nacelle's fan face is at the
collection plane x = 6.5 m, on the old inlet disc y = 3, z = 0.5, r = 0.5).  Both fly the
tabulated fast field (the default ``velocity_model``).

Printed (and written to ``body_effect.json``):
- the outcome fractions with 95 % Wilson intervals (``res.risk()``), per component;
- at the engine plane (the pieces that crossed it, plus those ingested at the fan face,
  which lies on the plane): mean and standard deviation of y and z with standard errors,
  and the difference of the means (wing-body - wing alone) with its standard error;
- a two-sample KS test (``scipy.stats.ks_2samp``) of y and of z;
- the fits: the normal fit of P(Y) and the thesis's split binormal of P(Z)
  (``icecore.stats.fit_normal``, ``fit_binormal``);
- ingestion: the engine's inlet face on the wing-body beside the plane-disc estimate
  (``StudySpec.inlet``) on both, from the same pieces;
- the paired change of the crossing point of the pieces that crossed in both.

It writes ``body_effect.html`` and ``.png`` (P(Y) and P(Z) of both cases overlaid, with
their fits) and ``body_effect_footprints.html`` into the output folder.

    python bench/body_effect.py [N] [out_dir] [seed]   # default N = 200, out_dir = ., seed 1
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
from plotly.subplots import make_subplots

import icecore as ic
from icecore import plots
from icecore.stats import fit_binormal, fit_normal, kde_1d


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


def _fits(y: np.ndarray, z: np.ndarray) -> dict:
    fy = fit_normal(y)
    fz = fit_binormal(z)
    out = {"y_normal": {"mean": fy.mean, "std": fy.std, "n": fy.n}}
    for k, (f, w) in enumerate(((fz.function1, fz.weight1), (fz.function2, fz.weight2)), 1):
        out[f"z_function{k}"] = (
            None if f is None else {"mean": f.mean, "std": f.std, "n": f.n, "weight": float(w)}
        )
    return out


def _figure(points: dict):
    """P(Y) and P(Z) of each case (KDE, solid) with its fit (dashed)."""
    fig = make_subplots(rows=1, cols=2, subplot_titles=("P(Y) at the engine plane", "P(Z)"))
    for k, (label, (y, z)) in enumerate(points.items()):
        color = plots._series_color(k)
        for col, x in ((1, y), (2, z)):
            g, d = kde_1d(x, bandwidth="matlab")
            fig.add_scatter(
                x=g, y=d, mode="lines", line=dict(color=color, width=2.5),
                name=f"{label} (n = {x.size})", legendgroup=label, showlegend=col == 1,
                row=1, col=col,
            )  # fmt: skip
            f = fit_normal(x) if col == 1 else fit_binormal(x)
            fig.add_scatter(
                x=g, y=f.pdf(g), mode="lines", line=dict(color=color, width=1.5, dash="dash"),
                name=f"{label}: fit", legendgroup=label, showlegend=col == 1, row=1, col=col,
            )  # fmt: skip
    fig.update_xaxes(title_text="y, m", row=1, col=1)
    fig.update_xaxes(title_text="z, m", row=1, col=2)
    fig.update_yaxes(title_text="density, 1/m", row=1, col=1)
    fig.update_layout(height=450, template="plotly_white")
    return fig


def _ci(row) -> str:
    return f"{row['p']:.3f} ({row['low']:.3f}–{row['high']:.3f})"


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else Path(".")
    seed = int(sys.argv[3]) if len(sys.argv) > 3 else 1
    out.mkdir(parents=True, exist_ok=True)
    print(f"load average {os.getloadavg()}; N = {n}, seed = {seed}", flush=True)
    inlet = ic.InletSpec()  # y = 3, z = 0.5, r = 0.5: the wing-body's highlight
    common = dict(n_trajectories=n, inlet=inlet, seed=seed)
    wing = ic.StudySpec(**common)
    body = ic.StudySpec(aircraft=ic.AircraftSpec.thesis_wing_body(), **common)
    results = {}
    for label, spec in (("wing alone", wing), ("wing-body", body)):
        # each run is saved; a rerun with the same spec (e.g. after a failure in the
        # report) reads it back instead of flying again
        saved_dir = out / f"study_{label.replace(' ', '_')}"
        if (saved_dir / "meta.json").exists() and ic.load_study(saved_dir).spec == spec:
            res = ic.load_study(saved_dir)
            print(f"{label}: read back from {saved_dir} (timings of its run: {res.timings})")
            results[label] = res
            continue
        t = time.perf_counter()
        res = ic.run_study(spec, progress=False)
        res.save(saved_dir)
        tm = ", ".join(f"{k} {v:.0f} s" for k, v in res.timings.items() if k.endswith("_s"))
        print(
            f"{label}: {time.perf_counter() - t:.0f} s wall ({tm}; {spec.velocity_model} field, "
            f"{res.flow.mesh.n_panels} panels); {res.outcome_counts()}; "
            f"load average {os.getloadavg()}",
            flush=True,
        )
        results[label] = res
    report: dict = {"n": n, "seed": seed}
    points = {label: _plane_points(res) for label, res in results.items()}
    for label, res in results.items():
        y, z = points[label]
        risk = res.risk()
        report[label] = {
            "timings": res.timings,
            "outcomes": risk.outcomes.to_dict(orient="records"),
            "plane_y": _moments(y),
            "plane_z": _moments(z),
            "fits": _fits(y, z),
            "ingestion": risk.ingestion.to_dict(orient="records"),
        }
    (ya, za), (yb, zb) = points["wing alone"], points["wing-body"]
    for ax, a, b in (("y", ya, yb), ("z", za, zb)):
        ma, mb = report["wing alone"][f"plane_{ax}"], report["wing-body"][f"plane_{ax}"]
        report[f"diff_mean_{ax}"] = {
            "diff": mb["mean"] - ma["mean"],
            "se": math.hypot(ma["se_mean"], mb["se_mean"]),
        }
        report[f"ks_{ax}"] = scipy.stats.ks_2samp(a, b)._asdict()
    fa, fb = results["wing alone"].footprints, results["wing-body"].footprints
    both = ((fa["outcome"] == "crossed") & (fb["outcome"] == "crossed")).to_numpy()
    dy = (fb["y"] - fa["y"]).to_numpy()[both]
    dz = (fb["z"] - fa["z"]).to_numpy()[both]
    report["paired_crossed_both"] = {"dy": _moments(dy), "dz": _moments(dz)}
    report = json.loads(json.dumps(report, default=float))
    (out / "body_effect.json").write_text(json.dumps(report, indent=1))
    saved = plots.save_figure(_figure(points), out / "body_effect.html", png=True)
    fig = plots.footprint_figure(results, wing=False, inlet=inlet)
    plots.save_figure(fig, out / "body_effect_footprints.html", png=False)

    # the table, in Markdown, as it goes into the README and docs/aircraft.md
    A, B = report["wing alone"], report["wing-body"]
    print(f"\nN = {n}, seed {seed}; 95 % Wilson intervals; mean ± standard error\n")
    print("| | wing alone | wing-body |")
    print("|---|---:|---:|")
    for name in ("crossed", "struck", "ingested", "timeout"):
        ra = [r for r in A["outcomes"] if r["outcome"] == name and r["component"] == "all"]
        rb = [r for r in B["outcomes"] if r["outcome"] == name and r["component"] == "all"]
        if ra and rb:
            print(f"| {name} | {ra[0]['k']}: {_ci(ra[0])} | {rb[0]['k']}: {_ci(rb[0])} |")
    per = {}  # (outcome, component) -> [wing alone row, wing-body row]
    for col, R in enumerate((A, B)):
        for r in R["outcomes"]:
            if r["component"] != "all" and r["k"] > 0:
                per.setdefault((r["outcome"], r["component"]), [None, None])[col] = r
    for (name, comp), rows in per.items():
        cells = ["–" if r is None else f"{r['k']}: {_ci(r)}" for r in rows]
        print(f"| {name}: {comp} | {cells[0]} | {cells[1]} |")
    for ax in ("y", "z"):
        a, b = A[f"plane_{ax}"], B[f"plane_{ax}"]
        print(
            f"| plane {ax}, mean, m | {a['mean']:.3f} ± {a['se_mean']:.3f} | "
            f"{b['mean']:.3f} ± {b['se_mean']:.3f} |"
        )
        print(
            f"| plane {ax}, std, m | {a['std']:.3f} ± {a['se_std']:.3f} | "
            f"{b['std']:.3f} ± {b['se_std']:.3f} |"
        )
    print(f"| n at the plane | {A['plane_y']['n']} | {B['plane_y']['n']} |")
    fy = [R["fits"]["y_normal"] for R in (A, B)]
    print(f"| P(Y) normal fit μ, σ, m | {fy[0]['mean']:.3f}, {fy[0]['std']:.3f} | "
          f"{fy[1]['mean']:.3f}, {fy[1]['std']:.3f} |")  # fmt: skip
    for k in (1, 2):
        cells = []
        for R in (A, B):
            f = R["fits"][f"z_function{k}"]
            cells.append(
                "–" if f is None else f"{f['mean']:.3f}, {f['std']:.3f}, w {f['weight']:.3f}"
            )
        side = "below" if k == 1 else "above"
        print(f"| P(Z) function {k} ({side} z = 0) μ, σ, weight | {cells[0]} | {cells[1]} |")
    ing = {}  # (model, engine) -> [wing alone row, wing-body row]
    for col, R in enumerate((A, B)):
        for r in R["ingestion"]:
            ing.setdefault((r["model"], r["engine"]), [None, None])[col] = r
    for (model, engine), rows in ing.items():
        cells = ["–" if r is None else f"{r['k']}: {_ci(r)}" for r in rows]
        print(f"| ingestion, {model} ({engine}) | {cells[0]} | {cells[1]} |")
    for ax in ("y", "z"):
        d, ks = report[f"diff_mean_{ax}"], report[f"ks_{ax}"]
        print(
            f"\ndifference of mean {ax} (wing-body - wing alone): {d['diff']:+.4f} ± {d['se']:.4f} m; "
            f"two-sample KS of {ax}: D = {ks['statistic']:.4f}, p = {ks['pvalue']:.3g}"
        )
    pc = report["paired_crossed_both"]
    print(
        f"paired (crossed in both, n = {pc['dy']['n']}): dy {pc['dy']['mean']:+.4f} ± "
        f"{pc['dy']['se_mean']:.4f} m, dz {pc['dz']['mean']:+.4f} ± {pc['dz']['se_mean']:.4f} m"
    )
    names = ", ".join(p.name for p in saved)
    skipped = f" (PNG skipped: {saved.png_skipped})" if getattr(saved, "png_skipped", None) else ""
    print(f"-> {out}/body_effect.json, {names}{skipped}, body_effect_footprints.html")


if __name__ == "__main__":
    with probed():
        main()
