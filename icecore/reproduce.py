"""``icecore reproduce``: re-run the thesis's chapter 3.2 studies and compare.

Studies (thesis 3.2.1-3.2.2, Table 3.2 wing and flow): AOA 0/5/10/13 deg at sweep 0;
sweep 0/15/30/45 deg at AOA 5; N = 50/200/500/1000/5000 at (AOA 5, sweep 0) and
(AOA 5, sweep 30).  One N = 5000 run per case gives every smaller N as its first pieces.
Beyond the thesis: the effect of the body (issue 17 item 5), the reference case's first
pieces flown again past ``AircraftSpec.thesis_wing_body()``.
The report (Markdown, Plotly HTML figures, PNG where a static exporter works) puts each
statistic beside the thesis's published value.  Model constants are the documented
defaults, never tuned to the thesis; one labelled variant re-runs the reference case with
the thesis's own numerical settings (dt = 1e-3 s, the MATLAB angle recipe).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from icecore._version import __version__
from icecore.montecarlo.runner import StudyResult, run_study
from icecore.specs import THESIS_MESH, AircraftSpec, InletSpec, StudySpec
from icecore.stats import (
    component_convergence,
    convergence_table,
    fit_binormal,
    fit_normal,
    ks_components,
    ks_normal,
)
from icecore.store import atomic_write_bytes

__all__ = ["THESIS", "body_effect", "reproduce"]

NS = (50, 200, 500, 1000, 5000)

#: Published values, thesis 3.2.1 (sweep 0) and 3.2.2 (sweep 30), AOA 5 deg, by N.
#: "mean1/var1": P(Z) function 1 (below the wing, z < 0); "mean2/var2": function 2.
#: KS: maximum |ECDF - HCDF| in per cent.  z ranges: where "most footprints" lie (m).
THESIS = {
    0.0: {
        "z_mean1": {500: -1.612, 1000: -1.624, 5000: -1.619},
        "z_mean2": {500: 2.615, 1000: 2.631, 5000: 2.627},
        "z_var1": {500: 0.1523, 1000: 0.1532, 5000: 0.1545},
        "z_var2": {200: 0.2842, 500: 0.2813, 1000: 0.2804, 5000: 0.282},
        "y_mean": {50: 2.851, 500: 2.765, 1000: 2.752, 5000: 2.755},
        "y_var": {50: 0.704, 500: 0.572, 1000: 0.581, 5000: 0.589},
        "ks_z": {500: 4.52, 1000: 4.18},
        "ks_y": {500: 3.21, 1000: 3.95},
        "z_below": (-2.0, -1.0),
        "z_above": (2.0, 3.0),
    },
    30.0: {
        # the thesis prints "1.342" at N = 1000 without its sign: function 1 is below the wing
        "z_mean1": {50: -1.05, 200: -1.21, 500: -1.33, 1000: -1.342, 5000: -1.321},
        "z_mean2": {50: 1.906, 500: 2.231, 1000: 2.235, 5000: 2.241},
        "z_var1": {50: 0.0705, 500: 0.0485, 1000: 0.049, 5000: 0.05},
        "z_var2": {50: 0.077, 500: 0.071, 1000: 0.071, 5000: 0.072},
        "y_mean": {50: 2.901, 500: 3.151, 1000: 3.142, 5000: 3.139},
        "y_var": {50: 0.41, 500: 0.490, 1000: 0.482, 5000: 0.484},
        "ks_z": {500: 2.74, 1000: 2.61},
        "ks_y": {500: 4.03, 1000: 1.85},
        "z_below": (-1.75, -1.0),
        "z_above": (1.75, 2.5),
    },
}
THESIS_SWEEP_RANGES = {
    0.0: ((-2.0, -1.0), (2.0, 3.0)),
    15.0: ((-2.0, -1.0), (2.0, 3.0)),
    30.0: ((-1.75, -1.0), (1.75, 2.5)),
    45.0: ((-1.5, -1.0), (1.25, 2.0)),
}


@dataclass
class Case:
    label: str
    spec: StudySpec


def _spec(aoa: float, sweep: float, n: int, thesis_mesh: bool = False, **extra) -> StudySpec:
    base = StudySpec()
    wing = {
        **base.wing.model_dump(exclude_none=True),
        "sweep_deg": sweep,
        **(THESIS_MESH if thesis_mesh else {}),
    }
    return StudySpec(
        **{
            **base.model_dump(exclude_none=True),
            "wing": wing,
            "flow": {**base.flow.model_dump(), "aoa_deg": aoa},
            "n_trajectories": n,
            **extra,
        }
    )


def _stats_at(res: StudyResult, n: int) -> dict:
    """The thesis's statistics for the first ``n`` pieces of a study."""
    y, z = res.plane_coordinates()
    y, z = y[:n], z[:n]
    ok = np.isfinite(y)
    y, z = y[ok], z[ok]
    out = {"n_crossed": int(ok.sum())}
    if ok.sum() < 4:
        return out
    ny = fit_normal(y)
    bz = fit_binormal(z)
    out.update(y_mean=ny.mean, y_var=ny.std**2, ks_y=100 * ks_normal(y).statistic)
    if bz.function1 is not None:
        out.update(z_mean1=bz.function1.mean, z_var1=bz.function1.std**2)
    if bz.function2 is not None:
        out.update(z_mean2=bz.function2.mean, z_var2=bz.function2.std**2)
    ks = ks_components(z, bz)
    vals = [100 * r.statistic for r in ks.values() if r is not None]
    if vals:
        out["ks_z"] = max(vals)
    below, above = z[z < 0], z[z >= 0]
    if below.size:
        out["z_below"] = tuple(np.percentile(below, [10, 90]))
    if above.size:
        out["z_above"] = tuple(np.percentile(above, [10, 90]))
    return out


def _md_table(df) -> str:
    """A DataFrame as a Markdown table (numbers to 4 significant digits)."""
    cells = [
        [f"{v:.4g}" if isinstance(v, (float, np.floating)) else str(v) for v in row]
        for row in df.itertuples(index=False)
    ]
    head = "| " + " | ".join(map(str, df.columns)) + " |"
    sep = "|" + "|".join("---" for _ in df.columns) + "|"
    return "\n".join([head, sep] + ["| " + " | ".join(r) + " |" for r in cells])


def _counts_at(res: StudyResult, n: int) -> dict[str, int]:
    """Outcome counts of the first ``n`` pieces (a study of n)."""
    counts = res.footprints["outcome"].iloc[:n].value_counts()
    return {k: int(counts.get(k, 0)) for k in ("crossed", "struck", "timeout", "diverged")}


def _fmt(v, digits=3):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    if isinstance(v, tuple):
        return f"[{v[0]:.2f}, {v[1]:.2f}]"
    return f"{v:.{digits}f}"


def _comparison_rows(
    res: StudyResult, thesis: dict, ns, coarse: StudyResult | None = None
) -> list[str]:
    """Thesis values beside icecore's on the converged mesh (and on the thesis's 18 x 5
    mesh when ``coarse`` is given)."""
    extra = coarse is not None
    rows = [
        "| quantity | N | thesis | icecore | difference |"
        + (" icecore, thesis mesh 18 x 5 |" if extra else ""),
        "|---|---:|---:|---:|---:|" + ("---:|" if extra else ""),
    ]
    names = {
        "z_mean1": "P(Z) fn 1 (below) mean, m",
        "z_mean2": "P(Z) fn 2 (above) mean, m",
        "z_var1": "P(Z) fn 1 variance, m²",
        "z_var2": "P(Z) fn 2 variance, m²",
        "y_mean": "P(Y) mean, m",
        "y_var": "P(Y) variance, m²",
        "ks_z": "KS max error P(Z), %",
        "ks_y": "KS max error P(Y), %",
    }
    for key, label in names.items():
        for n, ref in sorted(thesis.get(key, {}).items()):
            if n > res.spec.n_trajectories:
                continue
            ours = _stats_at(res, n).get(key)
            diff = "–" if ours is None else f"{ours - ref:+.3f}"
            tail = f" {_fmt(_stats_at(coarse, n).get(key))} |" if extra else ""
            rows.append(f"| {label} | {n} | {ref:.4g} | {_fmt(ours)} | {diff} |{tail}")
    n = min(res.spec.n_trajectories, 1000)
    st = _stats_at(res, n)
    for key, label in (
        ("z_below", "footprints below the wing (10-90 %), z m"),
        ("z_above", "footprints above the wing (10-90 %), z m"),
    ):
        tail = f" {_fmt(_stats_at(coarse, n).get(key))} |" if extra else ""
        rows.append(f"| {label} | {n} | {_fmt(thesis[key])} | {_fmt(st.get(key))} | |{tail}")
    if extra:
        c, t = _counts_at(res, n), _counts_at(coarse, n)
        rows.append(
            f"| crossed / struck | {n} | – | {c['crossed']} / {c['struck']} | | {t['crossed']} / {t['struck']} |"
        )
    return rows


def _plane_points(res: StudyResult) -> tuple[np.ndarray, np.ndarray]:
    """y, z of the pieces that reached the engine plane: crossed it, or were ingested at a
    fan face on it (x within 1 cm of the plane)."""
    f = res.footprints
    at = (f["outcome"] == "crossed") | (
        (f["outcome"] == "ingested") & (np.abs(f["x"] - res.spec.plane_x) < 0.01)
    )
    return f.loc[at, "y"].to_numpy(), f.loc[at, "z"].to_numpy()


def _moments(v: np.ndarray) -> dict:
    """n, mean and standard deviation with their standard errors (normal theory)."""
    n = int(v.size)
    if n < 2:
        return {"n": n}
    m, s = float(v.mean()), float(v.std(ddof=1))
    return {
        "n": n,
        "mean": m,
        "se_mean": s / math.sqrt(n),
        "std": s,
        "se_std": s / math.sqrt(2 * (n - 1)),
    }


def body_effect(wing: StudyResult, body: StudyResult) -> dict:
    """The same pieces on the wing alone and on a wing-body: per case (``"wing alone"``,
    ``"wing-body"``) the risk tables (:meth:`StudyResult.risk`: outcomes per component
    with 95 % Wilson intervals, ingestion through each engine's inlet face beside the
    plane-disc estimate of ``spec.inlet``), the moments of y and z at the engine plane
    (:func:`_plane_points`) and their fits (normal P(Y), split binormal P(Z), None where a
    fit cannot be made); then the difference of the means (wing-body - wing alone) with
    its standard error, and the two-sample KS test of y and of z (``scipy.stats.ks_2samp``)."""
    from scipy.stats import ks_2samp

    out: dict = {}
    points = {}
    for label, res in (("wing alone", wing), ("wing-body", body)):
        y, z = _plane_points(res)
        points[label] = (y, z)
        case = {"risk": res.risk(), "y": _moments(y), "z": _moments(z), "y_fit": None}
        case["z_fit"] = None
        if y.size >= 2 and np.ptp(y) > 0:
            case["y_fit"] = fit_normal(y)
        try:
            case["z_fit"] = fit_binormal(z)
        except ValueError:
            pass
        out[label] = case
    for ax, k in (("y", 0), ("z", 1)):
        a, b = out["wing alone"][ax], out["wing-body"][ax]
        if "mean" in a and "mean" in b:
            out[f"diff_{ax}"] = (b["mean"] - a["mean"], math.hypot(a["se_mean"], b["se_mean"]))
            out[f"ks_{ax}"] = ks_2samp(points["wing alone"][k], points["wing-body"][k])
    out["points"] = points
    return out


def _body_lines(be: dict, n: int) -> list[str]:
    """The body-effect section's table (Markdown)."""
    cases = ("wing alone", "wing-body")

    def ci(r) -> str:
        return f"{r['k']}: {r['p']:.3f} ({r['low']:.3f}–{r['high']:.3f})"

    def outcome_row(name: str, comp: str = "all") -> list[str]:
        cells = []
        for c in cases:
            t = be[c]["risk"].outcomes
            m = t[(t["outcome"] == name) & (t["component"] == comp)]
            cells.append(ci(m.iloc[0]) if len(m) else "–")
        return cells

    rows = [("crossed", outcome_row("crossed"))]
    rows.append(("struck", outcome_row("struck")))
    comps = []
    for c in cases:
        t = be[c]["risk"].outcomes
        for comp in t.loc[(t["outcome"] == "struck") & (t["component"] != "all"), "component"]:
            if comp not in comps:
                comps.append(comp)
    rows += [(f"struck: {comp}", outcome_row("struck", comp)) for comp in comps]
    rows.append(("ingested (inlet face)", outcome_row("ingested")))
    for ax in ("y", "z"):
        m = [be[c][ax] for c in cases]
        rows.append(
            (
                f"mean {ax} at the plane, m",
                [f"{v['mean']:.3f} ± {v['se_mean']:.3f}" if "mean" in v else "–" for v in m],
            )
        )
        rows.append(
            (
                f"std of {ax}, m",
                [f"{v['std']:.3f} ± {v['se_std']:.3f}" if "std" in v else "–" for v in m],
            )
        )
    rows.append(("n at the plane", [str(be[c]["y"]["n"]) for c in cases]))
    rows.append(
        (
            "P(Y) normal fit μ, σ, m",
            [
                "–"
                if be[c]["y_fit"] is None
                else f"{be[c]['y_fit'].mean:.3f}, {be[c]['y_fit'].std:.3f}"
                for c in cases
            ],
        )
    )
    for k, side in ((1, "below"), (2, "above")):
        cells = []
        for c in cases:
            f = be[c]["z_fit"]
            g = None if f is None else getattr(f, f"function{k}")
            w = None if f is None else getattr(f, f"weight{k}")
            cells.append("–" if g is None else f"{g.mean:.3f}, {g.std:.3f}, {w:.3f}")
        rows.append((f"P(Z) fn {k} ({side} z = 0) μ, σ, weight", cells))
    disc = []
    for c in cases:
        t = be[c]["risk"].ingestion
        m = t[t["model"] == "plane disc"]
        disc.append(ci(m.iloc[0]) if len(m) else "–")
    rows.append(("ingestion, plane disc (same pieces)", disc))
    lines = ["| | wing alone | wing-body |", "|---|---:|---:|"]
    lines += [f"| {label} | {a} | {b} |" for label, (a, b) in rows]
    lines.append("")
    for ax in ("y", "z"):
        if f"diff_{ax}" in be:
            d, se = be[f"diff_{ax}"]
            ks = be[f"ks_{ax}"]
            lines.append(
                f"Mean {ax} at the plane, wing-body - wing alone: {d:+.3f} ± {se:.3f} m; "
                f"two-sample KS of {ax}: D = {ks.statistic:.3f}, p = {ks.pvalue:.3g}.  "
            )
    return lines


#: figures each :func:`_figures` call writes (footprints, P(Z), P(Y))
FIGURES_PER_SET = 3


def _figures(
    results: dict[str, StudyResult],
    out: Path,
    name: str,
    png: bool,
    done: Callable[[], None] | None = None,
    wing=None,
) -> list[str]:
    """Write footprint and PDF figures (``done()`` after each); returns Markdown links
    (empty if plots are unavailable).  ``wing``: the outline drawn on the footprints
    (default the first study's wing; False for none)."""
    try:
        from icecore import plots
    except ImportError:  # pragma: no cover - plots ships with the package
        return []
    links = []
    wing = next(iter(results.values())).spec.wing if wing is None else wing
    figs = {
        f"{name}_footprints": plots.footprint_figure(results, wing=wing),
        f"{name}_pz": plots.pdf_figure(
            {k: r.plane_coordinates()[1] for k, r in results.items()}, axis="z"
        ),
        f"{name}_py": plots.pdf_figure(
            {k: r.plane_coordinates()[0] for k, r in results.items()}, axis="y"
        ),
    }
    for stem, fig in figs.items():
        written = plots.save_figure(fig, out / f"{stem}.html", png=png)
        if done is not None:
            done()
        for p in written:
            if p.suffix == ".png":
                links.append(f"![{stem}]({p.name})")
            else:
                links.append(f"[{stem} (interactive)]({p.name})")
    return links


def reproduce(
    out_dir: str | Path = "reproduce",
    quick: bool = False,
    png: bool = True,
    progress: Callable[[str, int, int], None] | None = None,
    *,
    n_convergence: int | None = None,
    n_series: int | None = None,
    n_body: int | None = None,
    body: AircraftSpec | None = None,
    **overrides,
) -> Path:
    """Run the thesis's studies and write ``report.md`` (+ figures) into ``out_dir``.

    ``quick`` runs N = 500 instead of 5000 for the convergence cases, 100 per series
    point and 200 for the effect of the body (a smoke test of the whole pipeline);
    otherwise the body's comparison flies 1,000 pieces (its panel solve and fast-field
    set-up cost about as much as the pieces).  ``n_convergence``, ``n_series``,
    ``n_body``, ``body`` (the aircraft, default ``AircraftSpec.thesis_wing_body()``) and
    ``overrides`` (StudySpec fields, e.g. ``dt``) exist for tests."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    n_big = n_convergence or (500 if quick else 5000)
    n_series = n_series or (100 if quick else 500)
    # the wing-alone side is the reference case's first pieces, so at most n_big
    n_body = min(n_body or (200 if quick else 1000), n_big)
    body = body or AircraftSpec.thesis_wing_body()

    def run(label: str, spec: StudySpec) -> StudyResult:
        cb = (lambda d, n: progress(label, d, n)) if progress else None
        return run_study(spec, progress=cb)

    conv = {
        sweep: run(f"AOA 5, sweep {sweep:g}, N {n_big}", _spec(5.0, sweep, n_big, **overrides))
        for sweep in (0.0, 30.0)
    }
    coarse = {
        sweep: run(
            f"AOA 5, sweep {sweep:g}, N {n_big}, thesis mesh",
            _spec(5.0, sweep, n_big, thesis_mesh=True, **overrides),
        )
        for sweep in (0.0, 30.0)
    }
    aoa_series = {
        f"AOA {a:g}°": (
            conv[0.0]
            if a == 5.0 and n_series <= n_big
            else run(f"AOA {a:g}", _spec(a, 0.0, n_series, **overrides))
        )
        for a in (0.0, 5.0, 10.0, 13.0)
    }
    sweep_series = {
        f"sweep {s:g}°": (
            conv[s] if s in conv else run(f"sweep {s:g}", _spec(5.0, s, n_series, **overrides))
        )
        for s in (0.0, 15.0, 30.0, 45.0)
    }
    variant = run(
        "thesis settings",
        _spec(
            5.0,
            0.0,
            min(n_big, 1000),
            **{**overrides, "dt": 1e-3, "sampling": {"recipe": "thesis"}},
        ),
    )
    # the effect of the body: the reference case's first n_body pieces (piece i is the
    # same in any study of the same seed), past the wing-body, with the inlet disc at the
    # engine for the old estimate on both
    inlet = InletSpec()
    wing_ref = _spec(5.0, 0.0, n_body, inlet=inlet, **overrides)
    wing_alone = StudyResult(
        wing_ref,
        conv[0.0].footprints.iloc[:n_body].reset_index(drop=True),
        flow=conv[0.0].flow,
    )
    wing_body = run(
        f"wing-body, N {n_body}",
        _spec(5.0, 0.0, n_body, aircraft=body, inlet=inlet, **overrides),
    )
    elapsed = time.perf_counter() - t0

    from icecore import plots

    # a figure set per convergence case, one for the AOA and one for the sweep series,
    # one for the body; counted in the progress display (with PNGs each takes seconds)
    # under "figures"
    n_figs = FIGURES_PER_SET * (len(conv) + 3)
    made = [0]

    def fig_done() -> None:
        made[0] += 1
        if progress is not None:
            progress("figures", made[0], n_figs)

    # one PNG exporter (one browser start) for every figure of the report
    with plots.png_exporter():
        lines = [
            "# icecore reproduce: thesis chapter 3.2",
            "",
            f"icecore {__version__}.",
            "",
            f"Table 3.2 wing (NACA 0012, 5 m x 1 m, closed tips) on the converged {conv[0.0].spec.wing.n_chord} x "
            f"{conv[0.0].spec.wing.n_span} mesh ('nose' spacing; the thesis mesh 18 x 5 in its own column), 113 m/s, rho 0.77, g 9.671, "
            f"plate 0.2122 x 0.1061 x 0.002 m, 7.6 g, shed 0.01 m ahead of the leading edge at y = 3 m, plane x = 6.5 m. "
            f"Documented model defaults (C_N `lindenburg`, F_DM `linear` k = 0.1), dt = {conv[0.0].spec.dt:g} s. "
            f"Wall time {elapsed:.0f} s{' (quick mode)' if quick else ''}.",
            "",
        ]
        for sweep, res in conv.items():
            c = res.outcome_counts()
            lines += [
                f"## AOA 5°, sweep {sweep:g}°: convergence in N (thesis 3.2.{1 if sweep == 0 else 2})",
                "",
                f"{res.spec.n_trajectories} pieces: "
                + ", ".join(f"{k} {v}" for k, v in c.items())
                + ".",
                "",
            ]
            lines += _comparison_rows(res, THESIS[sweep], NS, coarse[sweep])
            y, z = res.plane_coordinates()
            ns = tuple(n for n in NS if n <= res.spec.n_trajectories)
            lines += [
                "",
                "icecore's own convergence table (first N pieces; half-widths at 95 %):",
                "",
                _md_table(convergence_table(y, ns=ns)),
                "",
                _md_table(component_convergence(z, ns=ns)),
                "",
            ]
            lines += _figures(
                {f"N {n}": res for n in (res.spec.n_trajectories,)},
                out,
                f"sweep{int(sweep)}",
                png,
                fig_done,
            )
            lines.append("")
        lines += [
            "## Effect of angle of attack (thesis 3.2.1, figure 3.8)",
            "",
            f"N = {n_series} per case.",
            "",
            "| case | crossed | struck | mean z above | mean z below | mean y |",
            "|---|---:|---:|---:|---:|---:|",
        ]
        for label, res in aoa_series.items():
            n = min(res.spec.n_trajectories, n_series)
            st = _stats_at(res, n)
            c = _counts_at(res, n)
            lines.append(
                f"| {label} | {c['crossed']} | {c['struck']} | {_fmt(st.get('z_mean2'))} | {_fmt(st.get('z_mean1'))} | {_fmt(st.get('y_mean'))} |"
            )
        lines += [""] + _figures(aoa_series, out, "aoa", png, fig_done) + [""]
        lines += [
            "## Effect of sweep (thesis 3.2.2, figure 3.20)",
            "",
            f"N = {n_series} per case.",
            "",
            "| case | crossed | z below: thesis | icecore | z above: thesis | icecore |",
            "|---|---:|---:|---:|---:|---:|",
        ]
        for (label, res), sweep in zip(sweep_series.items(), (0.0, 15.0, 30.0, 45.0)):
            n = min(res.spec.n_trajectories, n_series)
            st = _stats_at(res, n)
            below, above = THESIS_SWEEP_RANGES[sweep]
            lines.append(
                f"| {label} | {_counts_at(res, n)['crossed']} | {_fmt(below)} | {_fmt(st.get('z_below'))} | {_fmt(above)} | {_fmt(st.get('z_above'))} |"
            )
        lines += [""] + _figures(sweep_series, out, "sweep", png, fig_done) + [""]
        be = body_effect(wing_alone, wing_body)
        lines += [
            "## Effect of the body (beyond the thesis)",
            "",
            f"The reference case's first {n_body} pieces (seed {wing_ref.seed}) flown again past "
            f"`AircraftSpec.thesis_wing_body()` ({wing_body.flow.mesh.n_panels} panels: the wing "
            "through a fuselage, an engine whose fan face is on the plane at the inlet disc). "
            "At the plane: the pieces that crossed it and those ingested at the fan face "
            "(mean ± standard error); proportions with 95 % Wilson intervals.",
            "",
        ]
        lines += _body_lines(be, n_body)
        lines += [""] + _figures(
            {"wing alone": wing_alone, "wing-body": wing_body}, out, "body", png, fig_done, False
        )
        lines.append("")
        st = _stats_at(variant, variant.spec.n_trajectories)
        lines += [
            "## Labelled variant: the thesis's numerical settings",
            "",
            f"Same case with dt = 1e-3 s and the MATLAB angle recipe (R - 0.5) randi(180), N = {variant.spec.n_trajectories}: "
            f"crossed {variant.outcome_counts()['crossed']}, P(Z) means {_fmt(st.get('z_mean1'))} / {_fmt(st.get('z_mean2'))}, "
            f"P(Y) mean {_fmt(st.get('y_mean'))}, variance {_fmt(st.get('y_var'))}.",
            "",
        ]
        lines += ["## Why the numbers differ", "", DIFFERENCES, ""]
    atomic_write_bytes(out / "report.md", "\n".join(lines).encode())
    return out / "report.md"


DIFFERENCES = """\
* **Panel mesh.** The thesis says its 18 x 5 mesh does not change the trajectories (3.2).
  Next to the nose, where the pieces start (1 cm ahead of a 1.6 cm nose radius), it does:
  the 18 x 5 field there is off by up to 16 % of U, and the footprint moves (the column
  "thesis mesh" above; README "Near-leading-edge flow").  icecore's default mesh is
  converged there (within 0.5 % U).
* **Normal-force law.** The thesis takes C_N from Richards et al. (2008) without printing
  it; icecore's default is Lindenburg's large-angle flat-plate model (docs/physics.md
  section 3). The normal force sets how hard a plate is thrown up or down, so the spread of
  P(Z) follows it.
* **Rotational moment.** The thesis's F_DM (Ignatowicz et al. 2019) is not printed either;
  icecore uses the documented linear law with k_dm = 0.1. Spin sets how the plate's normal
  force averages out over a tumble.
* **Time step.** The thesis integrates with dt = 1e-3 s, which does not resolve a plate
  spinning near its autorotation rate (~1,000 rad/s); icecore's default comes from its
  time-step study (README). The labelled variant shows the thesis's setting.
* **Wing strikes.** The thesis separates pieces that hit the wing without saying how;
  icecore flags a strike when the centroid comes within `contact_distance` of the surface,
  and many pieces released 1 cm ahead of the leading edge strike it. The thesis's
  statistics are of the pieces that reached the plane, as are icecore's.
* **Angle recipe.** The thesis's (R - 0.5) randi(180) is not uniform; icecore's default
  draws uniform angles (the variant uses the thesis's recipe).
"""
