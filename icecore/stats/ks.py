"""Kolmogorov-Smirnov goodness of fit (thesis eq. 2.55, Massey 1951).

``D = max |S_N(x) - F_0(x)|`` between the empirical CDF of the footprints and a fitted
CDF, compared with Massey's critical value ``d_0.05(N) = 1.36 / sqrt(N)`` (valid for
N > 35; the exact quantile is used below that).  The thesis's "maximum error of 4.52 %"
for function 1 and 2 is this ``D``, per side of the split (:func:`ks_components`).

Caveat the thesis does not make: when ``F_0`` was fitted to the same sample, the KS
critical value and p-value are too lenient (the fit has already pulled ``F_0`` towards the
data).  For a single fitted normal, Lilliefors' test corrects this; its p-value is
reported alongside.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt
from scipy import stats
from statsmodels.stats.diagnostic import lilliefors

from ._common import FloatArray, as_finite_1d
from .pdf import BinormalFit, NormalFit, fit_normal

__all__ = ["KSResult", "ks_test", "ks_normal", "ks_components", "MASSEY_C_005"]

#: Massey's (1951) large-N coefficient for the 5 % two-sided critical value.
MASSEY_C_005 = 1.36
_ALPHA = 0.05
_MASSEY_MIN_N = 36  # Massey: the 1.36/sqrt(N) form holds "for N > 35"
_LILLIEFORS_MIN_N = 4  # statsmodels' lower limit for the normal table


@runtime_checkable
class _HasCdf(Protocol):
    def cdf(self, x: npt.ArrayLike) -> FloatArray: ...


@dataclass(frozen=True)
class KSResult:
    """Outcome of a one-sample KS test at the 5 % level.

    Attributes
    ----------
    statistic : float
        ``D = sup |ECDF - F_0|`` (identical to ``scipy.stats.kstest(...).statistic``).
    n : int
        Sample size.
    critical : float
        Critical value ``d_0.05(N)``.
    critical_source : str
        ``'massey'`` (``1.36 / sqrt(N)``, N > 35) or ``'exact'``
        (``scipy.stats.kstwo.ppf(0.95, N)``, used for N <= 35 where Massey's large-N form
        does not hold).
    passed : bool
        ``statistic < critical`` -- the thesis's acceptance rule.
    pvalue : float
        ``scipy.stats.kstest`` p-value, which treats ``F_0`` as fixed in advance (too
        large when ``F_0`` was fitted to these samples).
    lilliefors_pvalue : float or None
        ``statsmodels.stats.diagnostic.lilliefors`` p-value (normal family, mean and
        variance estimated from the samples) when the model is a single
        :class:`NormalFit` and ``n >= 4``; ``None`` otherwise.  It tests the normal
        family, not the particular parameters passed, and statsmodels' table clips it to
        ``[0.001, 0.99]``.
    """

    statistic: float
    n: int
    critical: float
    critical_source: str
    passed: bool
    pvalue: float
    lilliefors_pvalue: float | None


def _critical_value(n: int) -> tuple[float, str]:
    if n >= _MASSEY_MIN_N:
        return MASSEY_C_005 / np.sqrt(n), "massey"
    return float(stats.kstwo.ppf(1.0 - _ALPHA, n)), "exact"


def ks_test(samples: npt.ArrayLike, cdf: Callable[[FloatArray], FloatArray] | _HasCdf) -> KSResult:
    """One-sample two-sided KS test of ``samples`` against a CDF.

    Parameters
    ----------
    samples : array_like, shape (n,)
        Finite values, ``n >= 1``.
    cdf : callable or object with a ``cdf`` method
        The hypothesised CDF: a function, or a fit (:class:`NormalFit`,
        :class:`BinormalFit`, :class:`MixtureFit`).  Passing a :class:`NormalFit` also
        yields the Lilliefors p-value.

    Returns
    -------
    KSResult
    """
    x = as_finite_1d(samples, min_n=1)
    f = cdf.cdf if isinstance(cdf, _HasCdf) else cdf
    if not callable(f):
        raise TypeError("cdf must be callable or have a .cdf method")
    res = stats.kstest(x, f)
    n = int(x.size)
    crit, source = _critical_value(n)
    lf_p: float | None = None
    if isinstance(cdf, NormalFit) and n >= _LILLIEFORS_MIN_N:
        lf_p = float(lilliefors(x, dist="norm", pvalmethod="table")[1])
    d = float(res.statistic)
    return KSResult(
        statistic=d,
        n=n,
        critical=float(crit),
        critical_source=source,
        passed=bool(d < crit),
        pvalue=float(res.pvalue),
        lilliefors_pvalue=lf_p,
    )


def ks_normal(samples: npt.ArrayLike) -> KSResult:
    """Fit a normal (:func:`fit_normal`) and KS-test the samples against it.

    The Lilliefors p-value is included (this is exactly the fitted-parameters case it
    corrects).  Used for P(Y).

    Parameters
    ----------
    samples : array_like
        At least 2 finite values (non-finite ones are dropped), e.g. crossing y, m.

    Returns
    -------
    KSResult
        The KS statistic D against the fitted normal, the 5 % critical value and the
        p-values (the Lilliefors one included): see :class:`KSResult`.
    """
    x = as_finite_1d(samples, min_n=2)
    return ks_test(x, fit_normal(x))


def ks_components(samples: npt.ArrayLike, binormal_fit: BinormalFit) -> dict[str, KSResult | None]:
    """KS test of each side of a split binormal fit against its own normal.

    This is what the thesis reports as the "function 1" and "function 2" errors: the
    samples below the split are tested against ``function1``, those at or above it
    against ``function2``.

    Parameters
    ----------
    samples : array_like, shape (n,)
        The finite samples ``binormal_fit`` was fitted to.
    binormal_fit : BinormalFit
        Result of :func:`fit_binormal` on ``samples``.

    Returns
    -------
    dict
        ``{'function1': KSResult | None, 'function2': KSResult | None}``; ``None`` for a
        side the fit omitted.  Each result carries the Lilliefors p-value, since each
        component was fitted to the very samples it is tested on.
    """
    x = as_finite_1d(samples, min_n=1)
    if x.size != binormal_fit.n:
        raise ValueError(
            f"binormal_fit was fitted to {binormal_fit.n} samples but {x.size} were given"
        )
    s = binormal_fit.split
    out: dict[str, KSResult | None] = {"function1": None, "function2": None}
    if binormal_fit.function1 is not None:
        out["function1"] = ks_test(x[x < s], binormal_fit.function1)
    if binormal_fit.function2 is not None:
        out["function2"] = ks_test(x[x >= s], binormal_fit.function2)
    return out
