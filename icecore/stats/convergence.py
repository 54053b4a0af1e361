"""How many trajectories are enough (thesis 3.2, Fig. 3.14-3.15).

The thesis compares the mean and variance of each fitted PDF at N = 50, 200, 500, 1000
and 5000 trajectories and calls N sufficient once both change by less than
``eps = 0.01`` (m, m^2) from the previous N.  That rule depends on the grid of N and on
luck; :func:`convergence_table` reports it alongside the standard errors, and
:func:`n_required` gives the N at which the 95 % confidence half-width itself falls below
``eps``.

Footprints are in piece order, so the first N entries of a study of 5000 pieces are a
study of N pieces: no re-simulation is needed.  ``NaN`` entries (pieces that struck the
wing or timed out) count as pieces but not as samples, so ``N`` (pieces) and ``n``
(samples used) can differ.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt
import pandas as pd
from scipy import stats

from ._common import FloatArray, as_1d, as_finite_1d

__all__ = [
    "DEFAULT_NS",
    "convergence_table",
    "component_convergence",
    "RequiredN",
    "n_required",
    "RunningStats",
    "running_mean_variance",
]

#: The thesis's study sizes.
DEFAULT_NS: tuple[int, ...] = (50, 200, 500, 1000, 5000)

_COMPONENT_LABEL = {None: "all", 1: "function 1", 2: "function 2"}
_COLUMNS = [
    "component",
    "N",
    "n",
    "mean",
    "var",
    "se_mean",
    "se_var",
    "hw_mean",
    "hw_var",
    "d_mean",
    "d_var",
    "sufficient",
    "precise",
]


def _z(level: float) -> float:
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must be in (0, 1), got {level}")
    return float(stats.norm.ppf(0.5 + level / 2.0))


def _select(x: FloatArray, component: Literal[1, 2] | None, split: float) -> FloatArray:
    x = x[np.isfinite(x)]
    if component is None:
        return x
    if component == 1:
        return x[x < split]
    if component == 2:
        return x[x >= split]
    raise ValueError(f"component must be None, 1 or 2, got {component!r}")


def convergence_table(
    samples: npt.ArrayLike,
    ns: Sequence[int] = DEFAULT_NS,
    eps: float = 0.01,
    component: Literal[1, 2] | None = None,
    *,
    split: float = 0.0,
    level: float = 0.95,
) -> pd.DataFrame:
    """Mean and variance against the number of pieces, with the thesis's eps rule.

    Parameters
    ----------
    samples : array_like, shape (n_pieces,)
        One coordinate per piece, in piece order; NaN for pieces that did not cross.
    ns : sequence of int, default (50, 200, 500, 1000, 5000)
        Study sizes (pieces).  Sizes above ``len(samples)`` are skipped; the rest are
        used in increasing order.
    eps : float, default 0.01
        Tolerance of the thesis's rule, in the units of the samples (m and m^2).
    component : {None, 1, 2}, default None
        ``None``: all crossing samples.  ``1`` / ``2``: of the first N pieces, only those
        below / at-or-above ``split`` (the thesis's functions 1 and 2 of P(Z)).
    split : float, keyword-only, default 0.0
        Split coordinate for ``component``.
    level : float, keyword-only, default 0.95
        Confidence level of the half-widths (z = 1.96 at 0.95).

    Returns
    -------
    pandas.DataFrame
        One row per N, columns:

        - ``component``: 'all', 'function 1' or 'function 2'.
        - ``N``: pieces in the study (the first N).
        - ``n``: samples used (finite, and on the requested side).
        - ``mean``, ``var``: sample mean and variance (``ddof=1``); NaN when n < 2.
        - ``se_mean``: ``s / sqrt(n)``.
        - ``se_var``: ``s**2 * sqrt(2 / (n - 1))`` (normal theory; heavier tails make it
          larger).
        - ``hw_mean``, ``hw_var``: half-widths ``z * se`` of the confidence intervals.
        - ``d_mean``, ``d_var``: absolute change from the previous row (NaN on the first).
        - ``sufficient``: thesis's rule: ``d_mean < eps and d_var < eps`` (False on the
          first row, which has nothing to compare with).
        - ``precise``: the honest version: ``hw_mean < eps and hw_var < eps``.
    """
    x = as_1d(samples)
    z = _z(level)
    if component not in _COMPONENT_LABEL:
        raise ValueError(f"component must be None, 1 or 2, got {component!r}")
    if not eps > 0.0:
        raise ValueError(f"eps must be > 0, got {eps}")
    sizes = sorted({int(n) for n in ns if 0 < int(n) <= x.size})
    rows = []
    prev_mean = prev_var = np.nan
    for N in sizes:
        xs = _select(x[:N], component, split)
        n = int(xs.size)
        if n >= 2:
            mean = float(np.mean(xs))
            var = float(np.var(xs, ddof=1))
            se_mean = np.sqrt(var / n)
            se_var = var * np.sqrt(2.0 / (n - 1))
        else:
            mean = var = se_mean = se_var = np.nan
        d_mean = abs(mean - prev_mean)
        d_var = abs(var - prev_var)
        hw_mean, hw_var = z * se_mean, z * se_var
        rows.append(
            {
                "component": _COMPONENT_LABEL[component],
                "N": N,
                "n": n,
                "mean": mean,
                "var": var,
                "se_mean": se_mean,
                "se_var": se_var,
                "hw_mean": hw_mean,
                "hw_var": hw_var,
                "d_mean": d_mean,
                "d_var": d_var,
                # NaN comparisons are False, so the first row and n < 2 rows never pass.
                "sufficient": bool(d_mean < eps and d_var < eps),
                "precise": bool(hw_mean < eps and hw_var < eps),
            }
        )
        prev_mean, prev_var = mean, var
    return pd.DataFrame(rows, columns=_COLUMNS)


def component_convergence(
    z: npt.ArrayLike,
    ns: Sequence[int] = DEFAULT_NS,
    split: float = 0.0,
    eps: float = 0.01,
    *,
    level: float = 0.95,
) -> pd.DataFrame:
    """:func:`convergence_table` for function 1 and function 2 of P(Z).

    Each N takes the first N pieces and then splits them, so the per-side sample counts
    ``n`` vary with N as they would in a fresh study of N pieces.

    Parameters
    ----------
    z : array_like, shape (n_pieces,)
        Crossing z in piece order, m; NaN for pieces that did not cross.
    ns : sequence of int, default (50, 200, 500, 1000, 5000)
        Study sizes (numbers of pieces).
    split : float, default 0.0
        z that splits P(Z) into function 1 (below) and function 2, m.
    eps : float, default 0.01
        Tolerance of the convergence rule, m on the mean and m² on the variance.
    level : float, keyword-only, default 0.95
        Confidence level of the intervals.

    Returns
    -------
    pandas.DataFrame
        The two tables stacked (``component`` = 'function 1', then 'function 2').
    """
    tables = [convergence_table(z, ns, eps, component=c, split=split, level=level) for c in (1, 2)]
    return pd.concat(tables, ignore_index=True)


@dataclass(frozen=True)
class RequiredN:
    """Sample sizes at which the confidence half-widths fall below ``eps``.

    Attributes
    ----------
    n_mean : int
        ``ceil((z s / eps)**2)``: half-width of the mean below ``eps``.
    n_var : int
        ``ceil((z s**2 sqrt(2) / eps)**2 + 1)``: half-width of the variance below ``eps``.
    s : float
        Sample standard deviation (``ddof=1``) the estimate is based on.
    eps, level : float
        The inputs.

    Notes
    -----
    These count *samples* (crossing pieces of the group concerned).  Divide by the
    fraction of pieces that cross (or by the component weight) for pieces to simulate.
    They are plug-in estimates: ``s`` itself is uncertain.
    """

    n_mean: int
    n_var: int
    s: float
    eps: float
    level: float


def n_required(samples: npt.ArrayLike, eps: float = 0.01, level: float = 0.95) -> RequiredN:
    """N at which the ``level`` confidence half-widths of mean and variance reach ``eps``.

    Parameters
    ----------
    samples : array_like
        Values from a pilot study (non-finite values are ignored), at least 2.
    eps : float, default 0.01
        Target half-width (units of the samples, and their square for the variance).
    level : float, default 0.95
        Confidence level.

    Returns
    -------
    RequiredN
    """
    x = as_1d(samples)
    x = as_finite_1d(x[np.isfinite(x)], min_n=2)
    if not eps > 0.0:
        raise ValueError(f"eps must be > 0, got {eps}")
    z = _z(level)
    s = float(np.std(x, ddof=1))
    n_mean = int(np.ceil((z * s / eps) ** 2))
    n_var = int(np.ceil((z * s**2 * np.sqrt(2.0) / eps) ** 2 + 1.0))
    return RequiredN(n_mean=n_mean, n_var=n_var, s=s, eps=float(eps), level=float(level))


@dataclass(frozen=True)
class RunningStats:
    """Running mean and variance against the number of pieces, for plotting.

    All arrays have one entry per study size N = 2 .. n_pieces; entries where fewer than 2
    samples have crossed are NaN.

    Attributes
    ----------
    N : ndarray of int
        Pieces.
    n : ndarray of int
        Finite samples among the first N pieces.
    mean, var : ndarray
        Running mean and variance (``ddof=1``).
    mean_low, mean_high, var_low, var_high : ndarray
        ``level`` confidence bands ``estimate -/+ z * se`` (same SE formulas as
        :func:`convergence_table`).
    """

    N: npt.NDArray[np.int64]
    n: npt.NDArray[np.int64]
    mean: FloatArray
    var: FloatArray
    mean_low: FloatArray
    mean_high: FloatArray
    var_low: FloatArray
    var_high: FloatArray


def running_mean_variance(samples: npt.ArrayLike, level: float = 0.95) -> RunningStats:
    """Mean and variance of the first N pieces for every N (vectorised).

    Parameters
    ----------
    samples : array_like, shape (n_pieces,)
        One coordinate per piece, in piece order; NaN for pieces that did not cross.
    level : float, default 0.95
        Confidence level of the bands.

    Returns
    -------
    RunningStats
    """
    x = as_1d(samples)
    z = _z(level)
    ok = np.isfinite(x)
    # Shifting by a central value before the cumulative sums avoids the cancellation of
    # sum(x^2) - n*mean^2 when the mean is large against the spread (y ~ 3 m, sd ~ 0.1 m).
    shift = float(np.mean(x[ok])) if ok.any() else 0.0
    d = np.where(ok, x - shift, 0.0)
    n = np.cumsum(ok)
    s1 = np.cumsum(d)
    s2 = np.cumsum(d * d)
    N = np.arange(1, x.size + 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        m = s1 / n
        var = (s2 - n * m * m) / (n - 1)
        var = np.where(n >= 2, np.maximum(var, 0.0), np.nan)
        mean = np.where(n >= 2, m + shift, np.nan)
        hw_mean = z * np.sqrt(var / n)
        hw_var = z * var * np.sqrt(2.0 / (n - 1))
    sl = slice(1, None)  # N starts at 2
    return RunningStats(
        N=N[sl].astype(np.int64),
        n=n[sl].astype(np.int64),
        mean=mean[sl],
        var=var[sl],
        mean_low=(mean - hw_mean)[sl],
        mean_high=(mean + hw_mean)[sl],
        var_low=(var - hw_var)[sl],
        var_high=(var + hw_var)[sl],
    )
