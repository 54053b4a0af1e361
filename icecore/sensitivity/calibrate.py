"""Fit chosen factors to target statistics (``icecore calibrate``).

A targets file gives the statistics to reproduce (names of
:data:`~icecore.sensitivity.outputs.ALL_STATISTICS`), optionally with their own standard
error::

    [calibration]
    label = "thesis 3.2.1: AOA 5 deg, sweep 0, N = 5000"

    [targets.z_mean_below]
    value = -1.619
    se = 0.0          # optional: the target's own standard error (0: exact)

The fit minimises ``chi2 = sum_j r_j²`` with ``r_j = (model_j - target_j) /
sqrt(se_model_j² + se_target_j²)`` over the fitted factors' ranges (the factors file: the
box of physically plausible values).  ``se_model_j`` is the statistic's standard error
(:mod:`icecore.sensitivity.outputs`) in the model's study at the *reference point* (the
base spec's values, the first evaluation), held fixed for the whole search
(``weights="fixed"``, the default): a weight that followed the current point would reward
parameters that make a statistic noisy (few pieces on one side of the wing inflate its
standard error and shrink its residual).  ``weights="local"`` uses each point's own
standard errors instead.  The residual table reports both.  Every
evaluation is one study with the base spec's seed (common random numbers: the misfit is a
deterministic function of the factors) kept in the results folder, so a killed fit resumes
without re-running anything.  Search: a scrambled Sobol' sample of the box (``n_start``
points plus the base point), then Nelder–Mead (:func:`scipy.optimize.minimize`, bounded)
from the best of them.

The result is labelled **calibrated** everywhere it is written; no default changes.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from icecore._version import __version__
from icecore.sensitivity.factors import FactorError, FactorSet
from icecore.sensitivity.outputs import ALL_STATISTICS
from icecore.sensitivity.studies import _finish_sample, _FlowCache
from icecore.specs import StudySpec, dumps_toml
from icecore.store import atomic_write_bytes, write_parquet

__all__ = [
    "Target",
    "TargetSet",
    "loads_targets",
    "load_targets",
    "thesis_targets_path",
    "CalibrationResult",
    "calibrate",
    "LABEL",
    "REACHABLE_Z",
]

LABEL = "calibrated"
#: A target is called reachable when every residual is within this many standard errors
#: (those of the best point's own study) and no fitted factor sits on the edge of its
#: plausible range.
REACHABLE_Z = 2.0
_NAN_RESIDUAL = 1e3  # a statistic the model cannot form (no crossings on a side)


@dataclass(frozen=True)
class Target:
    name: str
    value: float
    se: float = 0.0


@dataclass(frozen=True)
class TargetSet:
    targets: tuple[Target, ...]
    label: str = ""

    @property
    def names(self) -> list[str]:
        return [t.name for t in self.targets]


def loads_targets(text: str) -> TargetSet:
    """Parse a targets TOML text (see the module docstring)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise FactorError(f"targets file is not valid TOML: {exc}") from None
    table = data.get("targets")
    if not isinstance(table, dict) or not table:
        raise FactorError(
            "a targets file needs [targets.STATISTIC] tables with a value; found none"
        )
    out = []
    for name, body in table.items():
        if name not in ALL_STATISTICS:
            raise FactorError(
                f"target {name!r}: not a statistic icecore computes; choose from {list(ALL_STATISTICS)}"
            )
        if not isinstance(body, dict) or "value" not in body:
            raise FactorError(f"target {name!r}: needs a value")
        unknown = sorted(set(body) - {"value", "se", "note"})
        if unknown:
            raise FactorError(
                f"target {name!r}: unknown key(s) {unknown}; allowed: value, se, note"
            )
        v, se = body["value"], body.get("se", 0.0)
        for key, x in (("value", v), ("se", se)):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                raise FactorError(f"target {name!r}: {key} = {x!r} must be a finite number")
        if se < 0:
            raise FactorError(f"target {name!r}: se = {se} must be >= 0")
        out.append(Target(name, float(v), float(se)))
    meta = data.get("calibration", {})
    return TargetSet(tuple(out), str(meta.get("label", "")) if isinstance(meta, dict) else "")


def load_targets(path: str | Path) -> TargetSet:
    p = Path(path)
    try:
        return loads_targets(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise FactorError(f"cannot read targets file {str(p)!r}: {exc.strerror or exc}") from None


def thesis_targets_path() -> Path:
    """The thesis's AOA 5 deg table (3.2.1, N = 5000) as a targets file, shipped as an example."""
    from importlib import resources

    return Path(str(resources.files("icecore.sensitivity") / "thesis_aoa5_targets.toml"))


@dataclass
class CalibrationResult:
    """Best-fit factor values, the residual table and what the search saw.

    Attributes
    ----------
    label : str
        Always ``"calibrated"``.
    best : dict
        Fitted factor values.
    interval : dict
        Per factor, the range of the evaluated values with ``chi2 <= chi2_min + 1`` (a rough
        68 % interval; only as fine as the search's points).
    residuals : DataFrame
        statistic, target, target_se, model, model_se, residual (in standard errors).
    chi2, dof : float, int
    reachable : bool
        Every |residual| in the best point's own standard errors (``residual_local``) is
        <= :data:`REACHABLE_Z`, and no factor is on the edge of its range.
    at_bound : list of str
        Fitted factors whose best value is within 0.5 % of an end of the range.
    evaluations : DataFrame
        Every study the search ran: factor values, chi2 and each statistic.
    spec : StudySpec
        The base spec with the best-fit values (for a labelled calibrated run).
    """

    label: str
    best: dict
    interval: dict
    residuals: pd.DataFrame
    chi2: float
    dof: int
    reachable: bool
    at_bound: list
    evaluations: pd.DataFrame
    spec: StudySpec
    info: dict = field(default_factory=dict)

    def summary(self) -> str:
        lines = [
            f"{self.label.upper()} fit ({self.info.get('target_label') or 'targets'}): chi2 = {self.chi2:.3g} for {self.dof} dof, "
            f"{'reachable' if self.reachable else 'NOT reachable'} within the factors' ranges"
            + (f" (at the edge: {', '.join(self.at_bound)})" if self.at_bound else "")
        ]
        for k, v in self.best.items():
            lo, hi = self.interval.get(k, (math.nan, math.nan))
            lines.append(f"  {k} = {v:.4g}  (chi2_min + 1 range {lo:.4g} .. {hi:.4g})")
        lines.append(self.residuals.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
        return "\n".join(lines)


def _residuals(
    stats: dict, targets: TargetSet, ref: dict | None = None
) -> tuple[np.ndarray, list[dict]]:
    """Residuals in standard errors; ``ref``: fixed model standard errors by statistic
    (NaN or missing: this point's own)."""
    r, rows = [], []
    for t in targets.targets:
        v, se = stats.get(t.name, (math.nan, math.nan))
        w = (ref or {}).get(t.name, math.nan)
        w = w if math.isfinite(w) and w > 0 else se
        scale = math.sqrt((w if math.isfinite(w) else 0.0) ** 2 + t.se**2)
        if math.isfinite(v) and scale > 0:
            z = (v - t.value) / scale
        elif math.isfinite(v) and v == t.value:
            z = 0.0
        else:
            z = _NAN_RESIDUAL
        r.append(z)
        rows.append(
            {
                "statistic": t.name,
                "target": t.value,
                "target_se": t.se,
                "model": v,
                "model_se": se,
                "weight_se": w,
                "residual": z,
                "residual_local": (v - t.value) / math.sqrt(se * se + t.se**2)
                if math.isfinite(v) and math.isfinite(se) and (se > 0 or t.se > 0)
                else math.nan,
            }
        )
    return np.asarray(r), rows


def calibrate(
    base: StudySpec,
    factors: FactorSet,
    targets: TargetSet,
    *,
    out_dir: str | Path | None = None,
    n_start: int = 8,
    maxfev: int = 60,
    xatol: float = 2e-3,
    seed: int = 0,
    weights: str = "fixed",
    progress: Callable[[int, float, dict], None] | None = None,
    threads: int | None = None,
) -> CalibrationResult:
    """Fit ``factors`` (all of them: pass :meth:`FactorSet.subset`) to ``targets``.

    ``n_start`` scrambled-Sobol' points (plus the base spec's values, where inside the box)
    seed a bounded Nelder–Mead in the unit box of the factors' ranges, with at most
    ``maxfev`` further evaluations and a tolerance ``xatol`` (fraction of each range).
    ``progress(k, chi2, values)`` is called after every evaluation.  With ``out_dir`` every
    evaluation's study is kept in ``out_dir/evaluations/`` and not re-run on a second call.
    """
    from scipy.optimize import minimize
    from scipy.stats import qmc

    if weights not in ("fixed", "local"):
        raise FactorError(f"weights = {weights!r}: must be 'fixed' or 'local'")

    factors.check(base)
    if any(f.is_dummy for f in factors):
        raise FactorError("calibration cannot fit the dummy factor: it enters nothing")
    d = len(factors)
    if d < 1:
        raise FactorError("calibration needs at least one factor to fit")
    lo = np.array([f.low for f in factors])
    hi = np.array([f.high for f in factors])
    out = Path(out_dir) if out_dir is not None else None
    cache = _FlowCache()
    memo: dict[bytes, float] = {}
    records: list[dict] = []
    ref: dict[str, float] = {}  # the fixed weights: standard errors at the first evaluation
    t0 = time.perf_counter()

    def evaluate(u: np.ndarray) -> float:
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        x = lo + u * (hi - lo)
        spec = factors.apply(base, x)
        key = dumps_toml(spec).encode()
        if key in memo:
            return memo[key]
        folder = None
        if out is not None:
            folder = out / "evaluations" / ("e-" + hashlib.sha256(key).hexdigest()[:16])
        stats, _ = _finish_sample(spec, folder, flow=cache.get(spec), threads=threads)
        if weights == "fixed" and not ref:
            ref.update(
                {t.name: stats.get(t.name, (math.nan, math.nan))[1] for t in targets.targets}
            )
        r, _ = _residuals(stats, targets, ref)
        chi2 = float(np.sum(r * r))
        memo[key] = chi2
        rec = {f.name: float(v) for f, v in zip(factors, x)}
        rec["chi2"] = chi2
        rec.update({name: stats.get(name, (math.nan, math.nan))[0] for name in targets.names})
        records.append(rec)
        if progress:
            progress(len(records), chi2, {f.name: float(v) for f, v in zip(factors, x)})
        return chi2

    starts = []
    b = np.array([factors.base_values(base)[f.name] for f in factors])
    if np.all(np.isfinite(b)) and np.all((b >= lo) & (b <= hi)):
        starts.append((b - lo) / (hi - lo))
    if n_start > 0:
        m = max(1, int(math.ceil(math.log2(n_start))))
        pts = qmc.Sobol(d, scramble=True, seed=seed).random_base2(m)[:n_start]
        starts.extend(pts)
    values = [evaluate(u) for u in starts]
    best_u = np.asarray(starts[int(np.argmin(values))])
    step = 0.15
    simplex = [best_u] + [
        np.clip(best_u + step * np.eye(d)[k] * (1 if best_u[k] < 0.5 else -1), 0, 1)
        for k in range(d)
    ]
    res = minimize(
        evaluate,
        best_u,
        method="Nelder-Mead",
        bounds=[(0.0, 1.0)] * d,
        options={
            "initial_simplex": np.asarray(simplex),
            "maxfev": int(maxfev),
            "xatol": xatol,
            "fatol": 1e-3,
        },
    )
    ev = pd.DataFrame(records)
    ibest = int(ev["chi2"].idxmin())
    xbest = np.array([ev.loc[ibest, f.name] for f in factors])
    spec = factors.apply(base, xbest)
    folder = (
        (out / "evaluations" / ("e-" + hashlib.sha256(dumps_toml(spec).encode()).hexdigest()[:16]))
        if out is not None
        else None
    )
    stats, _ = _finish_sample(spec, folder, flow=cache.get(spec), threads=threads)
    r, rows = _residuals(stats, targets, ref)
    chi2 = float(np.sum(r * r))
    near = ev[ev["chi2"] <= chi2 + 1.0]
    interval = {f.name: (float(near[f.name].min()), float(near[f.name].max())) for f in factors}
    u = (xbest - lo) / (hi - lo)
    at_bound = [f.name for f, ui in zip(factors, u) if ui < 0.005 or ui > 0.995]
    residuals = pd.DataFrame(rows)
    local = residuals["residual_local"].to_numpy(dtype=float)
    finite = np.all(np.abs(r) < _NAN_RESIDUAL) and np.all(np.isfinite(local))
    # judged with the best point's own standard errors: is the model there consistent with the target?
    reachable = bool(finite and np.all(np.abs(local) <= REACHABLE_Z) and not at_bound)
    result = CalibrationResult(
        LABEL,
        {f.name: float(v) for f, v in zip(factors, xbest)},
        interval,
        residuals,
        chi2,
        max(0, len(targets.targets) - d),
        reachable,
        at_bound,
        ev,
        spec,
        {
            "target_label": targets.label,
            "evaluations": len(ev),
            "wall_s": time.perf_counter() - t0,
            "pieces": base.n_trajectories,
            "seed": base.seed,
            "optimizer": str(res.message),
            "weights": weights,
            "reference_se": dict(ref),
            "ranges": {f.name: (f.low, f.high) for f in factors},
        },
    )
    if out is not None:
        _write(result, out, factors, targets)
    return result


def _write(result: CalibrationResult, out: Path, factors: FactorSet, targets: TargetSet) -> None:
    out.mkdir(parents=True, exist_ok=True)
    write_parquet(result.evaluations, out / "evaluations.parquet")
    result.residuals.to_csv(out / "residuals.csv", index=False)
    info = {
        "label": LABEL,
        "icecore_version": __version__,
        "best": result.best,
        "interval": result.interval,
        "chi2": result.chi2,
        "dof": result.dof,
        "reachable": result.reachable,
        "at_bound": result.at_bound,
        "residuals": result.residuals.to_dict(orient="records"),
        "factors_toml": factors.to_toml(),
        "spec_toml": dumps_toml(result.spec),
        **result.info,
    }
    atomic_write_bytes(out / "calibration.json", json.dumps(info, indent=1, default=float).encode())
    atomic_write_bytes(
        out / "calibrated_spec.toml",
        (
            "# CALIBRATED spec (icecore calibrate): not a default\n" + dumps_toml(result.spec)
        ).encode(),
    )
    lines = [
        f"# icecore calibrate: {LABEL} result",
        "",
        f"Targets: {targets.label or ', '.join(targets.names)}. {result.info['evaluations']} studies of {result.info['pieces']} "
        f"pieces (seed {result.info['seed']}, common random numbers), {result.info['wall_s']:.0f} s.",
        "",
        "| factor | range | best fit (calibrated) | chi2_min + 1 range |",
        "|---|---|---:|---|",
    ]
    for f in factors:
        lo, hi = result.interval[f.name]
        lines.append(
            f"| {f.name} (`{f.path}`) | {f.low:g} .. {f.high:g} | {result.best[f.name]:.4g} | {lo:.4g} .. {hi:.4g} |"
        )
    lines += [
        "",
        f"chi2 = {result.chi2:.3g} for {result.dof} degrees of freedom; "
        f"**{'reachable' if result.reachable else 'not reachable'}** within the ranges"
        + (f" (at the edge of its range: {', '.join(result.at_bound)})" if result.at_bound else "")
        + ".",
        "",
        f"Weights: {result.info.get('weights')} (model standard errors "
        + (
            "at the reference point, the first evaluation"
            if result.info.get("weights") == "fixed"
            else "at each point"
        )
        + ").",
        "",
        "| statistic | target | model (calibrated) | model s.e. here | weight s.e. | residual (weight s.e.) | residual (s.e. here) |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for _, row in result.residuals.iterrows():
        lines.append(
            f"| {row.statistic} | {row.target:.4g} | {row.model:.4g} | {row.model_se:.3g} | {row.weight_se:.3g} | "
            f"{row.residual:+.2f} | {row.residual_local:+.2f} |"
        )
    atomic_write_bytes(out / "report.md", ("\n".join(lines) + "\n").encode())
