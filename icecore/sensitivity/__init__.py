"""Which assumptions move the footprint: global sensitivity analysis and calibration.

Built on SALib (Morris screening; Sobol' first-order and total indices with Saltelli
sampling; bootstrap confidence intervals).  The uncertain factors and their ranges come
from a TOML file (:mod:`icecore.sensitivity.factors`; the documented default set is
``default_factors.toml``); each design row is one footprint study with the base spec's seed
(common random numbers, :mod:`icecore.sensitivity.studies`); the outputs are those of
:mod:`icecore.sensitivity.outputs`.  :mod:`icecore.sensitivity.calibrate` fits chosen
factors to target statistics.

>>> from icecore.sensitivity import default_factors, run_sensitivity
>>> res = run_sensitivity(spec, default_factors(spec), "morris", 10, out_dir="sa")  # doctest: +SKIP
>>> res.indices          # one row per (output, factor): mu*, its 95 % CI, mu, sigma
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from pathlib import Path

import pandas as pd

from icecore.sensitivity.design import (
    Design,
    SensitivityResult,
    analyze,
    make_design,
    n_runs,
    sensitivity,
)
from icecore.sensitivity.factors import (
    DUMMY,
    Factor,
    FactorError,
    FactorSet,
    default_factors,
    default_factors_path,
    load_factors,
    loads_factors,
)
from icecore.sensitivity.outputs import (
    ALL_STATISTICS,
    CALIBRATION_STATISTICS,
    SENSITIVITY_OUTPUTS,
    footprint_statistics,
    study_statistics,
)
from icecore.sensitivity.studies import (
    Projection,
    count_flows,
    evaluate_specs,
    open_design_dir,
    project_time,
    sample_specs,
)
from icecore.specs import StudySpec
from icecore.store import write_parquet

__all__ = [
    "DUMMY",
    "Factor",
    "FactorError",
    "FactorSet",
    "load_factors",
    "loads_factors",
    "default_factors",
    "default_factors_path",
    "Design",
    "make_design",
    "analyze",
    "sensitivity",
    "n_runs",
    "SensitivityResult",
    "SENSITIVITY_OUTPUTS",
    "CALIBRATION_STATISTICS",
    "ALL_STATISTICS",
    "footprint_statistics",
    "study_statistics",
    "Projection",
    "project_time",
    "evaluate_specs",
    "sample_specs",
    "count_flows",
    "run_sensitivity",
    "sensitivity_outputs",
]


def sensitivity_outputs(spec: StudySpec) -> list[str]:
    """The outputs indices are computed for: :data:`SENSITIVITY_OUTPUTS`, ``ingestion`` only
    when the spec has an inlet.

    Parameters
    ----------
    spec : StudySpec
        The base spec (only whether it has an ``inlet`` matters).

    Returns
    -------
    list of str
        Output names, in the order of :data:`SENSITIVITY_OUTPUTS`.
    """
    return [o for o in SENSITIVITY_OUTPUTS if o != "ingestion" or spec.inlet is not None]


def mc_resolution(stats: pd.DataFrame, outputs: list[str]) -> dict[str, float]:
    """Per output, the median Monte-Carlo standard error within one study divided by the
    output's standard deviation over the design: how large one study's sampling noise is
    against what the factors do.  Common random numbers remove most of it from the
    differences the indices are built on, but the indices are still those of this piece
    sample; rerun with another ``seed`` to see them move by about this much."""
    import numpy as np

    out = {}
    for o in outputs:
        sd = float(np.nanstd(stats[o].to_numpy(dtype=float)))
        se = (
            float(np.nanmedian(stats[o + "_se"].to_numpy(dtype=float)))
            if o + "_se" in stats
            else float("nan")
        )
        out[o] = se / sd if sd > 0 else float("nan")
    return out


def run_sensitivity(
    base: StudySpec,
    factors: FactorSet,
    method: str = "morris",
    n: int = 10,
    *,
    levels: int = 4,
    seed: int = 0,
    out_dir: str | Path | None = None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    threads: int | None = None,
    client=None,
    dask: bool = False,
    n_workers: int = 2,
    cancel: threading.Event | Callable[[], bool] | None = None,
    num_resamples: int = 1000,
    report: bool = True,
    png: bool = True,
    flow_cache=None,
    figure_progress: Callable[[int, int], None] | None = None,
) -> SensitivityResult:
    """Sample a Morris or Sobol' design over ``factors``, run one study of ``base`` per row
    (same seed in all: common random numbers), and compute the indices with CIs.

    ``seed`` seeds the design (SALib), not the pieces (that is ``base.seed``).  With
    ``out_dir`` every study is kept there (resumable with ``resume=True``), and
    ``samples.parquet``, ``indices.parquet``/``.csv`` and (``report``) ``report.md`` with
    figures are written.  ``dask`` / ``client`` run the studies on a Dask cluster.
    ``progress(done, total)`` counts the studies; ``figure_progress(done, total)`` the
    report's figures after them (their PNGs take seconds each; one exporter for all).

    Parameters
    ----------
    base : StudySpec
        The base study; every sample is this spec with the factors set.
    factors : FactorSet
        The uncertain factors and their ranges (checked against ``base`` first).
    method : {"morris", "sobol"}, default "morris"
        The design (:func:`make_design`).
    n : int, default 10
        Morris trajectories or Sobol' base sample (a power of 2); the studies run are
        :func:`n_runs`.
    levels : int, default 4
        Morris grid levels (even, >= 2).
    seed : int, default 0
        Seed of the design's sampler and of the bootstrap, not of the pieces.
    out_dir : str or path-like, optional
        Results folder (layout in :mod:`icecore.sensitivity.studies`); ``None`` keeps
        everything in memory and writes nothing.
    resume : bool, default False
        Finish the design already in ``out_dir`` (it must be the same design and base
        spec); without it an ``out_dir`` holding a design is an error.
    progress : callable(done, total), optional
        Called with the studies finished.
    threads : int, optional
        Kernel threads of the in-process studies (default: all cores).
    client : distributed.Client or str, optional
        Run the studies on this Dask cluster (a client, scheduler address or
        scheduler-file path), one task per study.
    dask : bool, default False
        Run them on a private ``LocalCluster`` of ``n_workers`` workers.
    n_workers : int, default 2
        Workers of that local cluster.
    cancel : threading.Event or callable, optional
        Stops the evaluation when set (finished studies stay in ``out_dir``).
    num_resamples : int, default 1000
        Bootstrap resamples for the confidence intervals.
    report : bool, default True
        With ``out_dir``, also write ``report.md`` and its figures.
    png : bool, default True
        Export the report's figures as PNG as well as HTML.
    flow_cache : FlowCache, optional
        In-process flow cache (e.g. holding the flow of :func:`project_time`).
    figure_progress : callable(done, total), optional
        Called after each report figure.

    Returns
    -------
    SensitivityResult
        The design, the outputs of every study (:func:`sensitivity_outputs`, one row per
        sample), the indices (:func:`analyze`) and ``info``: ``pieces``, ``seed``,
        ``wall_s`` (s), ``flows``, ``base_values`` and ``mc_resolution`` (per output, one
        study's median standard error over the output's standard deviation across the
        design).

    Raises
    ------
    FactorError
        A factor's range does not fit ``base``, or the design settings are invalid.
    SpecError
        ``out_dir`` holds another design, or holds one and ``resume`` is False.
    RuntimeError
        ``cancel`` was set before every study finished.
    """
    t0 = time.perf_counter()
    factors.check(base)
    design = make_design(factors, method, n, levels=levels, seed=seed)  # type: ignore[arg-type]
    specs = sample_specs(base, factors, design.X)
    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        open_design_dir(out, design, base, resume)
    stats = evaluate_specs(
        specs,
        out,
        progress=progress,
        threads=threads,
        client=client,
        dask=dask,
        n_workers=n_workers,
        cancel=cancel,
        flow_cache=flow_cache,
    )
    outs = sensitivity_outputs(base)
    Y = stats[[o for o in outs if o in stats.columns]]
    indices = analyze(design, Y, num_resamples=num_resamples, seed=seed)
    info = {
        "pieces": base.n_trajectories,
        "seed": base.seed,
        "wall_s": time.perf_counter() - t0,
        "flows": count_flows(specs),
        "base_values": factors.base_values(base),
        "mc_resolution": mc_resolution(stats, list(Y.columns)),
    }
    result = SensitivityResult(design, Y, indices, info)
    if out is not None:
        table = pd.concat([design.frame(), stats], axis=1)
        write_parquet(table, out / "samples.parquet")
        write_parquet(indices, out / "indices.parquet")
        from icecore.sensitivity.report import indices_table, write_report

        indices_table(result).to_csv(out / "indices.csv", index=False)
        if report:
            write_report(result, out, png=png, progress=figure_progress)
    return result
