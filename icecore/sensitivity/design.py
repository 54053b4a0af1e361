"""Sampling designs and sensitivity indices, on SALib (no estimator is written here).

* Morris elementary effects (:func:`SALib.sample.morris.sample`,
  :func:`SALib.analyze.morris.analyze`): ``n`` trajectories of ``D + 1`` points on a grid of
  ``levels`` levels, ``n (D + 1)`` model runs; reports mu*, mu, sigma and the bootstrap
  confidence half-width of mu*.
* Sobol' first-order and total indices with Saltelli's scheme
  (:func:`SALib.sample.sobol.sample` with a scrambled Sobol' sequence,
  :func:`SALib.analyze.sobol.analyze`, no second-order terms): base sample ``n`` (a power of
  2), ``n (D + 2)`` model runs; reports S1, ST and their bootstrap confidence half-widths.

:func:`sensitivity` runs a whole analysis of any Python model (``f(x) -> dict of outputs``),
which is how the tests check the driver on the Ishigami function; footprint studies go
through :func:`icecore.sensitivity.run_sensitivity`, which evaluates the same designs as
studies.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pandas as pd

from icecore.sensitivity.factors import FactorError, FactorSet

__all__ = ["Design", "make_design", "analyze", "sensitivity", "n_runs"]

Method = Literal["morris", "sobol"]
DEFAULT_LEVELS = 4
DEFAULT_RESAMPLES = 1000
CONF_LEVEL = 0.95


@dataclass(frozen=True, eq=False)
class Design:
    """A design: the factors, the method and its settings, and the sample matrix X
    (rows = model runs, columns = factors, in factor order)."""

    factors: FactorSet
    method: Method
    n: int
    X: np.ndarray
    levels: int = DEFAULT_LEVELS
    seed: int = 0

    @property
    def n_runs(self) -> int:
        return int(self.X.shape[0])

    def frame(self) -> pd.DataFrame:
        """The samples as a table (one column per factor, ``sample`` index).

        Returns
        -------
        pandas.DataFrame
            A ``sample`` column (0, 1, ..., int64) then one column per factor, in factor
            order; one row per model run (the rows of :attr:`X`).
        """
        df = pd.DataFrame(self.X, columns=self.factors.names)
        df.insert(0, "sample", np.arange(len(df), dtype=np.int64))
        return df

    def settings(self) -> dict:
        """The design's settings, as saved with a design folder.

        Returns
        -------
        dict
            ``method``, ``n``, ``levels``, ``seed`` and ``n_runs``.
        """
        return {
            "method": self.method,
            "n": self.n,
            "levels": self.levels,
            "seed": self.seed,
            "n_runs": self.n_runs,
        }


def n_runs(method: Method, n: int, n_factors: int) -> int:
    """Model runs of a design: ``n (D + 1)`` (Morris) or ``n (D + 2)`` (Sobol', first and total).

    Parameters
    ----------
    method : {"morris", "sobol"}
        The design (anything but ``"morris"`` counts as Sobol').
    n : int
        Morris trajectories or Sobol' base samples.
    n_factors : int
        D, the number of factors.

    Returns
    -------
    int
        The number of model runs (design rows).
    """
    return n * (n_factors + 1) if method == "morris" else n * (n_factors + 2)


def _check_method(method: str) -> Method:
    if method not in ("morris", "sobol"):
        raise FactorError(f"method = {method!r}: must be 'morris' or 'sobol'")
    return method  # type: ignore[return-value]


def make_design(
    factors: FactorSet,
    method: Method = "morris",
    n: int = 10,
    *,
    levels: int = DEFAULT_LEVELS,
    seed: int = 0,
) -> Design:
    """Sample a design: ``n`` Morris trajectories on ``levels`` levels, or a Saltelli design
    of base sample ``n`` (a power of 2).

    Parameters
    ----------
    factors : FactorSet
        The factors (at least 2) and their ranges.
    method : {"morris", "sobol"}, default "morris"
        Morris screening or Sobol' (first-order and total indices, scrambled Sobol'
        sequence, no second-order terms).
    n : int, default 10
        Morris trajectories, or the Sobol' base sample (a power of 2); at least 2.
    levels : int, default 4
        Morris grid levels (even, >= 2); not used by Sobol'.
    seed : int, default 0
        Seed of SALib's sampler.

    Returns
    -------
    Design
        The design, with :func:`n_runs` rows in ``X`` (float64, factor values in the units
        of their spec fields).

    Raises
    ------
    FactorError
        An unknown ``method``, ``n`` < 2, fewer than 2 factors, odd or < 2 ``levels``
        (Morris), or ``n`` not a power of 2 (Sobol').
    """
    method = _check_method(method)
    n = int(n)
    if n < 2:
        raise FactorError(
            f"n = {n}: need >= 2 ({'trajectories' if method == 'morris' else 'base samples'})"
        )
    if len(factors) < 2:
        raise FactorError(
            f"a sensitivity design needs >= 2 factors; got {len(factors)} ({factors.names})"
        )
    problem = factors.problem
    if method == "morris":
        from SALib.sample import morris

        if levels < 2 or levels % 2:
            raise FactorError(f"levels = {levels}: Morris needs an even number of levels >= 2")
        X = morris.sample(problem, n, num_levels=levels, seed=seed)
    else:
        from SALib.sample import sobol

        if n & (n - 1):
            raise FactorError(
                f"n = {n}: the Sobol' base sample must be a power of 2 (e.g. {1 << (n.bit_length() - 1)} or {1 << n.bit_length()})"
            )
        X = sobol.sample(problem, n, calc_second_order=False, scramble=True, seed=seed)
    return Design(
        factors, method, n, np.ascontiguousarray(X, dtype=np.float64), int(levels), int(seed)
    )


def analyze(
    design: Design,
    Y: pd.DataFrame | Mapping[str, Sequence[float]],
    *,
    num_resamples: int = DEFAULT_RESAMPLES,
    conf_level: float = CONF_LEVEL,
    seed: int = 0,
) -> pd.DataFrame:
    """Sensitivity indices of every output column of ``Y`` (one row per design run).

    Where an output has no value in some runs (a study in which no piece crossed has no
    mean z), only the trajectories / base samples in which it is defined everywhere are
    used; with fewer than 2 left, or (Sobol') no variation at all, the output is left out
    with a warning.  A Morris output that does not vary gets all-zero indices.

    Parameters
    ----------
    design : Design
        The design the outputs were computed on.
    Y : pandas.DataFrame or mapping of str to sequence of float
        One column per output, one row per design run (``design.n_runs`` rows, in design
        order); NaN or inf where a run has no value.
    num_resamples : int, default 1000
        Bootstrap resamples for the confidence intervals.
    conf_level : float, default 0.95
        Confidence level of the intervals.
    seed : int, default 0
        Seed of SALib's bootstrap.

    Returns
    -------
    pandas.DataFrame
        A long table, one row per (output, factor): ``output``, ``factor``, then Morris
        ``mu_star``, ``mu_star_conf`` (bootstrap half-width at ``conf_level``), ``mu``,
        ``sigma`` (in the output's unit) or Sobol' ``S1``, ``S1_conf``, ``ST``,
        ``ST_conf`` (dimensionless); ``n_used``, the Morris trajectories or Sobol' base
        samples used.

    Raises
    ------
    ValueError
        ``Y`` does not have ``design.n_runs`` rows.
    """
    Y = pd.DataFrame(Y)
    if len(Y) != design.n_runs:
        raise ValueError(f"Y has {len(Y)} rows; the design has {design.n_runs} runs")
    problem = design.factors.problem
    block = len(design.factors) + (
        1 if design.method == "morris" else 2
    )  # rows per trajectory / base sample
    rows = []
    for out in Y.columns:
        y = Y[out].to_numpy(dtype=float)
        X = design.X
        used = design.n
        if not np.all(np.isfinite(y)):
            # an output that some runs cannot form (no crossings): keep the whole Morris
            # trajectories / Sobol' base samples where it is defined
            keep = np.all(np.isfinite(y.reshape(-1, block)), axis=1)
            used = int(keep.sum())
            if used < 2:
                warnings.warn(
                    f"output {out!r}: only {used} of {design.n} {'trajectories' if design.method == 'morris' else 'base samples'} "
                    "have a value in every run; no indices",
                    stacklevel=2,
                )
                continue
            mask = np.repeat(keep, block)
            X, y = X[mask], y[mask]
        if np.ptp(y) == 0.0:
            if design.method == "morris":  # every elementary effect is 0: well defined
                for name in problem["names"]:
                    rows.append(
                        {
                            "output": out,
                            "factor": name,
                            "mu_star": 0.0,
                            "mu_star_conf": 0.0,
                            "mu": 0.0,
                            "sigma": 0.0,
                            "n_used": used,
                        }
                    )
            else:  # Sobol' indices divide by the output's variance
                warnings.warn(
                    f"output {out!r} does not vary over the design; no Sobol' indices", stacklevel=2
                )
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            if design.method == "morris":
                from SALib.analyze import morris

                r = morris.analyze(
                    problem,
                    X,
                    y,
                    num_resamples=num_resamples,
                    conf_level=conf_level,
                    num_levels=design.levels,
                    seed=seed,
                )
                for i, name in enumerate(problem["names"]):
                    rows.append(
                        {
                            "output": out,
                            "factor": name,
                            "mu_star": float(r["mu_star"][i]),
                            "mu_star_conf": float(r["mu_star_conf"][i]),
                            "mu": float(r["mu"][i]),
                            "sigma": float(r["sigma"][i]),
                            "n_used": used,
                        }
                    )
            else:
                from SALib.analyze import sobol

                r = sobol.analyze(
                    problem,
                    y,
                    calc_second_order=False,
                    num_resamples=num_resamples,
                    conf_level=conf_level,
                    seed=seed,
                )
                for i, name in enumerate(problem["names"]):
                    rows.append(
                        {
                            "output": out,
                            "factor": name,
                            "S1": float(r["S1"][i]),
                            "S1_conf": float(r["S1_conf"][i]),
                            "ST": float(r["ST"][i]),
                            "ST_conf": float(r["ST_conf"][i]),
                            "n_used": used,
                        }
                    )
    cols = (
        ["output", "factor"]
        + (
            ["mu_star", "mu_star_conf", "mu", "sigma"]
            if design.method == "morris"
            else ["S1", "S1_conf", "ST", "ST_conf"]
        )
        + ["n_used"]
    )
    return pd.DataFrame(rows, columns=cols)


def normalised_morris(indices: pd.DataFrame, outputs_std: Mapping[str, float]) -> pd.DataFrame:
    """Morris mu* divided by each output's standard deviation over the design (a scale-free
    ranking across outputs of different units)."""
    df = indices.copy()
    s = df["output"].map(lambda o: outputs_std.get(o, math.nan))
    df["mu_star_rel"] = df["mu_star"] / s
    df["mu_star_rel_conf"] = df["mu_star_conf"] / s
    return df


@dataclass
class SensitivityResult:
    """A finished analysis: the design, the outputs of every run and the indices."""

    design: Design
    outputs: pd.DataFrame
    indices: pd.DataFrame
    info: dict = field(default_factory=dict)

    def top(self, output: str, k: int = 3) -> list[str]:
        """The ``k`` factors with the largest index (mu* or ST) for ``output``.

        Parameters
        ----------
        output : str
            An output of :attr:`indices` (e.g. ``"mean_z"``).
        k : int, default 3
            How many factors.

        Returns
        -------
        list of str
            Up to ``k`` factor names, largest mu* (Morris) or ST (Sobol') first; empty when
            ``output`` has no indices.
        """
        key = "mu_star" if self.design.method == "morris" else "ST"
        d = self.indices[self.indices["output"] == output].sort_values(key, ascending=False)
        return list(d["factor"].head(k))


def sensitivity(
    model: Callable[[np.ndarray], Mapping[str, float]],
    factors: FactorSet,
    method: Method = "sobol",
    n: int = 256,
    *,
    levels: int = DEFAULT_LEVELS,
    seed: int = 0,
    num_resamples: int = DEFAULT_RESAMPLES,
) -> SensitivityResult:
    """Sample a design, evaluate ``model`` on every row (``model(x) -> {output: value}``) and
    compute the indices: the driver without footprint studies (any Python model).

    Parameters
    ----------
    model : callable(x) -> mapping of str to float
        Called once per design row ``x`` (float array, one value per factor in factor
        order); returns the outputs by name.
    factors : FactorSet
        The factors and their ranges.
    method : {"morris", "sobol"}, default "sobol"
        As for :func:`make_design`.
    n : int, default 256
        Morris trajectories or Sobol' base sample (a power of 2).
    levels, seed :
        As for :func:`make_design`; ``seed`` also seeds the bootstrap.
    num_resamples : int, default 1000
        Bootstrap resamples for the confidence intervals (:func:`analyze`).

    Returns
    -------
    SensitivityResult
        The design, the model's outputs (one row per run) and the indices; ``info`` empty.
    """
    design = make_design(factors, method, n, levels=levels, seed=seed)
    Y = pd.DataFrame([dict(model(x)) for x in design.X])
    return SensitivityResult(design, Y, analyze(design, Y, num_resamples=num_resamples, seed=seed))
