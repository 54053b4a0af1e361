"""Probability densities of the footprint coordinates (thesis 2.4, eq. 2.53-2.54; 3.2).

* :func:`kde_1d`, :func:`kde_2d` -- kernel density estimates of P(Y), P(Z) and P(Y, Z)
  (:class:`scipy.stats.gaussian_kde`), with MATLAB ``ksdensity``'s default bandwidth as an
  option so that the thesis's curves can be reproduced.
* :func:`fit_normal` -- the normal model the thesis uses for P(Y).
* :func:`fit_binormal` -- the thesis's "binormal" model of P(Z): split at z = 0 into
  function 1 (below the wing) and function 2 (above), one normal per side, weights equal to
  the fractions of pieces on each side.
* :func:`fit_gmm2` -- a proper two-component Gaussian mixture fitted by EM; it lets the two
  normals overlap across the split, which the split fit cannot.

All inputs are plain arrays of coordinates in metres; nothing here depends on the rest of
``icecore``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
import numpy.typing as npt
from scipy import stats
from scipy.special import logsumexp

from ._common import FloatArray, as_finite_1d

__all__ = [
    "matlab_bandwidth",
    "kde_1d",
    "kde_2d",
    "NormalFit",
    "BinormalFit",
    "MixtureFit",
    "fit_normal",
    "fit_binormal",
    "fit_gmm2",
]

# MATLAB's ksdensity uses the rounded constant 0.6745 (not 1/Phi^-1(0.75) = 0.67449...);
# keep it so that "matlab" bandwidths match MATLAB to the last digit.
_MATLAB_MAD_SCALE = 0.6745

Bandwidth = Literal["scott", "silverman", "matlab"] | float


# --------------------------------------------------------------------------------------
# Kernel density estimates
# --------------------------------------------------------------------------------------
def matlab_bandwidth(samples: npt.ArrayLike) -> float:
    """MATLAB ``ksdensity``'s default (normal-reference) bandwidth for 1-D data.

    ``sigma = MAD / 0.6745`` with MAD the median absolute deviation from the median, and
    ``h = sigma * (4 / (3 n))**(1/5)``.  This is Silverman's rule of thumb with a robust
    scale, so a few outliers do not widen the kernel.

    Parameters
    ----------
    samples : array_like, shape (n,)
        Finite sample values.

    Returns
    -------
    float
        The kernel standard deviation ``h``, in the units of ``samples``.

    Raises
    ------
    ValueError
        If ``samples`` is empty, non-finite, or has no spread at all.

    Notes
    -----
    When more than half the values are tied the MAD is zero; like ``ksdensity`` we then
    use the range ``max - min`` as ``sigma``.
    """
    x = as_finite_1d(samples, min_n=1)
    sigma = float(stats.median_abs_deviation(x, scale=1.0)) / _MATLAB_MAD_SCALE
    if sigma <= 0.0:
        sigma = float(np.ptp(x))
    if sigma <= 0.0:
        raise ValueError("samples have zero spread; a bandwidth cannot be chosen")
    return sigma * (4.0 / (3.0 * x.size)) ** 0.2


def _kde_1d_estimator(x: FloatArray, bandwidth: Bandwidth) -> stats.gaussian_kde:
    if x.size < 2:
        raise ValueError(f"a KDE needs at least 2 samples, got {x.size}")
    std = float(np.std(x, ddof=1))
    if std <= 0.0:
        raise ValueError("samples have zero spread; a KDE is undefined")
    if isinstance(bandwidth, str):
        if bandwidth == "matlab":
            # gaussian_kde's kernel sd is factor * std(ddof=1); choose the factor that
            # makes it exactly h.
            return stats.gaussian_kde(x, bw_method=matlab_bandwidth(x) / std)
        if bandwidth in ("scott", "silverman"):
            return stats.gaussian_kde(x, bw_method=bandwidth)
        raise ValueError(
            f"bandwidth must be 'scott', 'silverman', 'matlab' or a positive float, "
            f"got {bandwidth!r}"
        )
    h = float(bandwidth)
    if not np.isfinite(h) or h <= 0.0:
        raise ValueError(f"bandwidth must be a positive, finite length, got {bandwidth!r}")
    return stats.gaussian_kde(x, bw_method=h / std)


def kde_1d(
    samples: npt.ArrayLike,
    grid: npt.ArrayLike | None = None,
    bandwidth: Bandwidth = "scott",
    n_grid: int = 256,
) -> tuple[FloatArray, FloatArray]:
    """Gaussian kernel density estimate of a 1-D sample (eq. 2.53).

    Parameters
    ----------
    samples : array_like, shape (n,)
        Finite coordinates (e.g. footprint y or z, m), ``n >= 2``.
    grid : array_like, optional
        Points at which to evaluate the density.  Default: ``n_grid`` evenly spaced points
        from ``min - 3 h`` to ``max + 3 h`` (``h`` the kernel standard deviation), which
        holds all but a negligible part of the mass.
    bandwidth : {'scott', 'silverman', 'matlab'} or float, default 'scott'
        ``'scott'`` / ``'silverman'``: SciPy's rules.  ``'matlab'``: MATLAB ``ksdensity``'s
        default (:func:`matlab_bandwidth`).  A float is the kernel standard deviation
        ``h`` itself, in the units of ``samples`` (as MATLAB's ``'Bandwidth'`` option,
        *not* SciPy's dimensionless factor).
    n_grid : int, default 256
        Number of points of the default grid.

    Returns
    -------
    grid : ndarray, shape (m,)
        Evaluation points.
    density : ndarray, shape (m,)
        Estimated probability density at ``grid`` (1/units of ``samples``).
    """
    x = as_finite_1d(samples)
    kde = _kde_1d_estimator(x, bandwidth)
    if grid is None:
        h = float(np.sqrt(kde.covariance[0, 0]))
        g = np.linspace(x.min() - 3.0 * h, x.max() + 3.0 * h, int(n_grid))
    else:
        g = as_finite_1d(grid, name="grid")
    return g, kde(g)


def kde_2d(
    y: npt.ArrayLike,
    z: npt.ArrayLike,
    grid_shape: tuple[int, int] = (80, 80),
    bandwidth: Literal["scott", "silverman"] = "scott",
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Gaussian kernel density estimate of P(Y, Z) on a regular grid.

    Parameters
    ----------
    y, z : array_like, shape (n,)
        Finite footprint coordinates on the collection plane, m.
    grid_shape : (int, int), default (80, 80)
        Number of grid points along y and along z.  Each axis spans ``min - 3 h`` to
        ``max + 3 h`` with ``h`` the kernel standard deviation along that axis.
    bandwidth : {'scott', 'silverman'}, default 'scott'
        SciPy's bandwidth rule; the kernel has the sample covariance shape.

    Returns
    -------
    Y, Z : ndarray, shape (grid_shape[1], grid_shape[0])
        ``np.meshgrid`` arrays (``indexing='xy'``: rows follow z, columns follow y, the
        layout contour plots with y across and z up expect).
    density : ndarray, same shape
        Estimated density, 1/m^2.

    Raises
    ------
    ValueError
        For fewer than 3 points, mismatched lengths, or points on a line (singular
        covariance).
    """
    yy = as_finite_1d(y, name="y")
    zz = as_finite_1d(z, name="z")
    if yy.shape != zz.shape:
        raise ValueError(f"y and z must have the same length, got {yy.size} and {zz.size}")
    if yy.size < 3:
        raise ValueError(f"a 2-D KDE needs at least 3 points, got {yy.size}")
    if bandwidth not in ("scott", "silverman"):
        raise ValueError(f"bandwidth must be 'scott' or 'silverman', got {bandwidth!r}")
    data = np.vstack([yy, zz])
    try:
        kde = stats.gaussian_kde(data, bw_method=bandwidth)
    except np.linalg.LinAlgError as exc:
        raise ValueError(
            "the footprints lie on a line (singular covariance); use 1-D KDEs instead"
        ) from exc
    h = np.sqrt(np.diag(kde.covariance))
    ny, nz = (int(s) for s in grid_shape)
    gy = np.linspace(yy.min() - 3.0 * h[0], yy.max() + 3.0 * h[0], ny)
    gz = np.linspace(zz.min() - 3.0 * h[1], zz.max() + 3.0 * h[1], nz)
    Y, Z = np.meshgrid(gy, gz, indexing="xy")
    density = kde(np.vstack([Y.ravel(), Z.ravel()])).reshape(Y.shape)
    return Y, Z, density


# --------------------------------------------------------------------------------------
# Parametric fits
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class NormalFit:
    """A fitted normal distribution.

    Attributes
    ----------
    mean, std : float
        Location and scale (maximum-likelihood, so ``std`` uses ``ddof=0``).
    n : int
        Number of samples fitted.
    """

    mean: float
    std: float
    n: int

    @property
    def var(self) -> float:
        """Variance ``std**2``."""
        return self.std**2

    @property
    def dist(self) -> stats.rv_continuous:
        """The frozen :data:`scipy.stats.norm` distribution."""
        return stats.norm(loc=self.mean, scale=self.std)

    def pdf(self, x: npt.ArrayLike) -> FloatArray:
        """Probability density at ``x``.

        Parameters
        ----------
        x : array_like of float
            Values, in the unit of the fitted samples (m for a crossing coordinate).

        Returns
        -------
        numpy.ndarray or float
            Probability density, in the inverse unit of ``x`` (1/m for a coordinate in m).  Same shape as ``x`` (a float for a scalar).
        """
        return stats.norm.pdf(x, loc=self.mean, scale=self.std)

    def logpdf(self, x: npt.ArrayLike) -> FloatArray:
        """Log of the probability density at ``x``.

        Parameters
        ----------
        x : array_like of float
            Values, in the unit of the fitted samples (m for a crossing coordinate).

        Returns
        -------
        numpy.ndarray or float
            Natural log of the density (of 1/unit of ``x``).  Same shape as ``x`` (a float for a scalar).
        """
        return stats.norm.logpdf(x, loc=self.mean, scale=self.std)

    def cdf(self, x: npt.ArrayLike) -> FloatArray:
        """Cumulative distribution function at ``x``.

        Parameters
        ----------
        x : array_like of float
            Values, in the unit of the fitted samples (m for a crossing coordinate).

        Returns
        -------
        numpy.ndarray or float
            P(X <= x), in [0, 1].  Same shape as ``x`` (a float for a scalar).
        """
        return stats.norm.cdf(x, loc=self.mean, scale=self.std)


def fit_normal(samples: npt.ArrayLike) -> NormalFit:
    """Maximum-likelihood normal fit (:meth:`scipy.stats.norm.fit`).

    Parameters
    ----------
    samples : array_like, shape (n,)
        Finite values, ``n >= 2``.

    Returns
    -------
    NormalFit

    Notes
    -----
    MATLAB's ``fitdist``/``normfit`` (used in the thesis) report the unbiased
    ``std(ddof=1)``; the two differ by a factor ``sqrt(n / (n - 1))``, under 1 % for the
    thesis's N >= 50.
    """
    x = as_finite_1d(samples, min_n=2)
    loc, scale = stats.norm.fit(x)
    if not scale > 0.0:
        raise ValueError("samples have zero spread; a normal fit is degenerate")
    return NormalFit(mean=float(loc), std=float(scale), n=int(x.size))


class _Mixture1D:
    """pdf/cdf of ``sum_k w_k N(mu_k, sd_k)``; subclasses provide weights and components."""

    components: Sequence[NormalFit]
    weights: FloatArray

    def logpdf(self, x: npt.ArrayLike) -> FloatArray:
        """Log density of the mixture at ``x``."""
        xa = np.asarray(x, dtype=np.float64)
        # logsumexp keeps far-tail points finite where the plain sum would underflow to 0.
        terms = [c.logpdf(xa) for c in self.components]
        with np.errstate(divide="ignore"):
            logw = np.log(np.asarray(self.weights, dtype=np.float64))
        stacked = np.stack(terms, axis=0) + logw.reshape((-1,) + (1,) * xa.ndim)
        return logsumexp(stacked, axis=0)

    def pdf(self, x: npt.ArrayLike) -> FloatArray:
        """Density of the mixture at ``x``."""
        xa = np.asarray(x, dtype=np.float64)
        return sum(w * c.pdf(xa) for w, c in zip(self.weights, self.components))

    def cdf(self, x: npt.ArrayLike) -> FloatArray:
        """Cumulative distribution function of the mixture at ``x``."""
        xa = np.asarray(x, dtype=np.float64)
        return sum(w * c.cdf(xa) for w, c in zip(self.weights, self.components))


@dataclass(frozen=True, eq=False)
class BinormalFit(_Mixture1D):
    """The thesis's split "binormal" model of P(Z).

    Samples below ``split`` form function 1, samples at or above it function 2; each side
    gets its own maximum-likelihood normal, weighted by the fraction of samples on it.

    Attributes
    ----------
    split : float
        The split coordinate (z = 0, the wing plane, by default).
    function1, function2 : NormalFit or None
        The normal fitted below / at-or-above the split; ``None`` when that side had
        fewer than 2 samples (a normal cannot be fitted), in which case its weight is 0.
    weight1, weight2 : float
        Mixture weights.  Fractions of the samples on each fitted side; when one side is
        omitted its few samples are dropped and the other side gets weight 1, so that the
        pdf still integrates to one.
    n : int
        Number of samples given.
    n_dropped : int
        Samples on an omitted side (0 or 1).
    loglik : float
        Log-likelihood of the mixture over all ``n`` samples (comparable with
        :attr:`MixtureFit.loglik`).
    """

    split: float
    function1: NormalFit | None
    function2: NormalFit | None
    weight1: float
    weight2: float
    n: int
    n_dropped: int
    loglik: float

    @property
    def components(self) -> list[NormalFit]:  # type: ignore[override]
        """Fitted components, function 1 first; omitted sides are left out."""
        return [c for c in (self.function1, self.function2) if c is not None]

    @property
    def weights(self) -> FloatArray:  # type: ignore[override]
        """Weights matching :attr:`components`."""
        pairs = ((self.function1, self.weight1), (self.function2, self.weight2))
        return np.array([w for c, w in pairs if c is not None], dtype=np.float64)


@dataclass(frozen=True, eq=False)
class MixtureFit(_Mixture1D):
    """A two-component Gaussian mixture fitted by EM.

    Attributes
    ----------
    weights : ndarray, shape (2,)
        Mixture weights, summing to one, ordered as :attr:`components`.
    components : list of NormalFit
        The components in increasing order of mean (so the first usually corresponds to
        the thesis's function 1).  ``NormalFit.n`` is the rounded effective count.
    loglik : float
        Log-likelihood at the returned parameters.
    n : int
        Number of samples fitted.
    n_iter : int
        EM iterations of the winning start.
    converged : bool
        Whether the winning start met the tolerance within ``max_iter`` iterations.
    effective_n : ndarray, shape (2,)
        Sum of responsibilities per component (``weights * n``).
    """

    weights: FloatArray
    components: list[NormalFit]
    loglik: float
    n: int
    n_iter: int
    converged: bool
    effective_n: FloatArray = field(repr=False)


def fit_binormal(samples: npt.ArrayLike, split: float = 0.0) -> BinormalFit:
    """The thesis's split "binormal" fit (function 1 below ``split``, function 2 above).

    Parameters
    ----------
    samples : array_like, shape (n,)
        Finite values (footprint z, m).
    split : float, default 0.0
        Samples ``< split`` go to function 1, samples ``>= split`` to function 2.

    Returns
    -------
    BinormalFit

    Raises
    ------
    ValueError
        If neither side has the 2 samples a normal fit needs.

    Notes
    -----
    A side with fewer than 2 samples is omitted (its weight is 0) rather than failing the
    whole fit, since a study where almost every piece goes over the wing is legitimate.
    The split fit truncates each normal's support at the split in effect: it is only a
    good model when the two groups are well separated.  :func:`fit_gmm2` is the
    principled alternative.
    """
    x = as_finite_1d(samples, min_n=1)
    s = float(split)
    below, above = x[x < s], x[x >= s]
    f1 = fit_normal(below) if below.size >= 2 else None
    f2 = fit_normal(above) if above.size >= 2 else None
    if f1 is None and f2 is None:
        raise ValueError(
            f"fit_binormal needs at least 2 samples on one side of split={s}, got "
            f"{below.size} below and {above.size} above"
        )
    used = (below.size if f1 else 0) + (above.size if f2 else 0)
    w1 = below.size / used if f1 else 0.0
    w2 = above.size / used if f2 else 0.0
    fit = BinormalFit(s, f1, f2, w1, w2, int(x.size), int(x.size - used), loglik=np.nan)
    # The log-likelihood needs the finished mixture, hence the second step.
    return replace(fit, loglik=float(np.sum(fit.logpdf(x))))


def _em_2normal(
    x: FloatArray,
    w: FloatArray,
    mu: FloatArray,
    var: FloatArray,
    tol: float,
    max_iter: int,
    var_floor: float,
) -> tuple[FloatArray, FloatArray, FloatArray, float, int, bool]:
    """Plain EM for a 1-D two-normal mixture from the given start.

    Stops when the change of the *mean* log-likelihood per sample is below ``tol``, so
    the tolerance does not depend on the sample size.
    """
    n = x.size
    half_log_2pi = 0.5 * np.log(2.0 * np.pi)

    def log_joint(w_: FloatArray, mu_: FloatArray, var_: FloatArray) -> FloatArray:
        # Inline normal log-density, shape (2, n): this is the hot loop, and
        # scipy.stats.norm.logpdf's per-call argument handling costs several times the
        # arithmetic over hundreds of iterations.  (Tested against scipy in the tests.)
        with np.errstate(divide="ignore"):
            const = np.log(w_) - 0.5 * np.log(var_) - half_log_2pi
        return const[:, None] - 0.5 * (x[None, :] - mu_[:, None]) ** 2 / var_[:, None]

    lj = log_joint(w, mu, var)
    ll_i = np.logaddexp(lj[0], lj[1])
    ll = float(ll_i.sum())
    converged = False
    it = 0
    for it in range(1, max_iter + 1):  # noqa: B007  (the count is returned)
        resp = np.exp(lj - ll_i)
        nk = resp.sum(axis=1)
        # A component that loses all its responsibility would divide by zero; the tiny
        # floor leaves it at weight ~0, where it no longer affects the likelihood.
        nk_safe = np.maximum(nk, 1e-300)
        w = nk / n
        mu = resp @ x / nk_safe
        var = np.einsum("kn,kn->k", resp, (x[None, :] - mu[:, None]) ** 2) / nk_safe
        # The mixture likelihood is unbounded as one component shrinks onto a single
        # sample; the floor keeps EM away from that degenerate maximum.
        var = np.maximum(var, var_floor)
        lj = log_joint(w, mu, var)
        ll_i = np.logaddexp(lj[0], lj[1])
        ll_new = float(ll_i.sum())
        change = abs(ll_new - ll) / n
        ll = ll_new
        if change < tol:
            converged = True
            break
    return w, mu, var, ll, it, converged


def fit_gmm2(
    samples: npt.ArrayLike,
    seed: int = 0,
    *,
    split: float = 0.0,
    n_restarts: int = 2,
    tol: float = 1e-10,
    max_iter: int = 500,
) -> MixtureFit:
    """Two-component 1-D Gaussian mixture by expectation-maximisation.

    Parameters
    ----------
    samples : array_like, shape (n,)
        Finite values (footprint z, m), ``n >= 4``.
    seed : int, default 0
        Seeds the extra random starts; the result is deterministic for a given seed.
    split : float, default 0.0
        The first start is the split fit :func:`fit_binormal` at ``split`` (or, when a
        side of it has fewer than 2 samples, the same split at the median).
    n_restarts : int, default 2
        Extra starts, each with two distinct random samples as means, the overall
        variance and equal weights.  The start with the highest final log-likelihood is
        kept (the split start on ties), so the result is never worse than EM from the
        split fit alone.
    tol : float, default 1e-10
        Convergence tolerance on the change of the mean log-likelihood per sample.
    max_iter : int, default 500
        Iteration cap per start.

    Returns
    -------
    MixtureFit

    Notes
    -----
    EM never decreases the likelihood, so starting from the split fit gives
    ``fit_gmm2(z).loglik >= fit_binormal(z).loglik`` (up to the variance floor, a
    ``1e-12`` fraction of the sample variance that only matters for degenerate data).
    scikit-learn is not a dependency, hence the small loop here.
    """
    x = as_finite_1d(samples, min_n=4)
    total_var = float(np.var(x))
    if not total_var > 0.0:
        raise ValueError("samples have zero spread; a mixture fit is degenerate")
    var_floor = 1e-12 * total_var

    starts: list[tuple[FloatArray, FloatArray, FloatArray]] = []
    s = float(split)
    if np.count_nonzero(x < s) < 2 or np.count_nonzero(x >= s) < 2:
        s = float(np.median(x))
    lo, hi = x[x < s], x[x >= s]
    if lo.size < 2 or hi.size < 2:
        # Heavy ties at the median: split the sorted sample in halves instead.
        xs = np.sort(x)
        lo, hi = xs[: x.size // 2], xs[x.size // 2 :]
    starts.append(
        (
            np.array([lo.size, hi.size], dtype=np.float64) / x.size,
            np.array([lo.mean(), hi.mean()]),
            np.maximum(np.array([lo.var(), hi.var()]), var_floor),
        )
    )
    rng = np.random.default_rng(seed)
    for _ in range(int(n_restarts)):
        mu0 = np.sort(rng.choice(x, size=2, replace=False))
        starts.append((np.array([0.5, 0.5]), mu0, np.array([total_var, total_var])))

    best = None
    for w0, mu0, var0 in starts:
        res = _em_2normal(x, w0, mu0, var0, float(tol), int(max_iter), var_floor)
        if best is None or res[3] > best[3]:
            best = res
    assert best is not None
    w, mu, var, ll, n_iter, converged = best
    order = np.argsort(mu, kind="stable")
    w, mu, var = w[order], mu[order], var[order]
    eff = w * x.size
    comps = [
        NormalFit(mean=float(m), std=float(np.sqrt(v)), n=int(round(e)))
        for m, v, e in zip(mu, var, eff)
    ]
    return MixtureFit(
        weights=w,
        components=comps,
        loglik=float(ll),
        n=int(x.size),
        n_iter=int(n_iter),
        converged=bool(converged),
        effective_n=eff,
    )
