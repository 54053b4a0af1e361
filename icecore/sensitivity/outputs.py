"""Scalar outputs of one footprint study, each with its standard error.

These are what the sensitivity indices are computed for, and what calibration fits.  With
``n`` pieces of which ``k`` cross the plane (crossing points y, z):

==================  ==========================================  ============================
name                value                                       standard error
==================  ==========================================  ============================
crossed_fraction    k / n                                       sqrt(p (1 - p) / n)
struck_fraction     pieces that struck the wing / n             sqrt(p (1 - p) / n)
y_mean, z_mean      mean of the crossings' y, z                 s / sqrt(k)
y_std, z_std        standard deviation (ddof = 0, as the fits)  s / sqrt(2 (k - 1))
below_fraction      crossings with z < 0 / k                    sqrt(p (1 - p) / k)
ingestion           crossings inside the inlet disc / n         sqrt(p (1 - p) / n)
                    (only when the spec has an inlet)
y_var               variance of y (the thesis's P(Y) fit)       s² sqrt(2 / (k - 1))
z_mean_below,       the thesis's split binormal of P(Z): mean   as above, over the pieces
z_var_below,        and variance of the crossings below z = 0   of each side
z_mean_above,       (function 1) and at or above it
z_var_above         (function 2)
==================  ==========================================  ============================

A statistic that cannot be formed (no crossings, fewer than two on a side) is NaN, and so
is its standard error.  The variance standard errors assume normal data (the thesis's
hypothesis); they are the weights of the calibration misfit.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "SENSITIVITY_OUTPUTS",
    "CALIBRATION_STATISTICS",
    "ALL_STATISTICS",
    "footprint_statistics",
    "study_statistics",
]

#: The outputs the sensitivity indices are reported for (``ingestion`` only with an inlet).
SENSITIVITY_OUTPUTS = (
    "crossed_fraction",
    "struck_fraction",
    "y_mean",
    "y_std",
    "z_mean",
    "z_std",
    "below_fraction",
    "ingestion",
)
#: The thesis's statistics (Table of 3.2.1): what calibration targets can name, with the above.
CALIBRATION_STATISTICS = (
    "z_mean_below",
    "z_var_below",
    "z_mean_above",
    "z_var_above",
    "y_mean",
    "y_var",
)
ALL_STATISTICS = tuple(dict.fromkeys(SENSITIVITY_OUTPUTS + CALIBRATION_STATISTICS))


def _fraction(k: int, n: int) -> tuple[float, float]:
    if n <= 0:
        return math.nan, math.nan
    p = k / n
    return p, math.sqrt(p * (1.0 - p) / n)


def _mean_std_var(x: np.ndarray) -> dict[str, tuple[float, float]]:
    k = x.size
    if k < 2:
        nan = (math.nan, math.nan)
        return {"mean": (float(x[0]), math.nan) if k == 1 else nan, "std": nan, "var": nan}
    s = float(np.std(x))
    s1 = float(np.std(x, ddof=1))
    return {
        "mean": (float(np.mean(x)), s1 / math.sqrt(k)),
        "std": (s, s1 / math.sqrt(2.0 * (k - 1))),
        "var": (s * s, s1 * s1 * math.sqrt(2.0 / (k - 1))),
    }


def footprint_statistics(
    y, z, n_struck: int | None = None, inlet=None
) -> dict[str, tuple[float, float]]:
    """Every statistic of :data:`ALL_STATISTICS` as ``name -> (value, standard error)``.

    Parameters
    ----------
    y, z : (n,) array
        Crossing coordinates in piece order, m, NaN for pieces that did not cross.
    n_struck : int, optional
        Pieces that struck the wing (``struck_fraction`` is NaN without it).
    inlet : InletSpec or (y, z, radius), optional
        Adds ``ingestion``: the inlet disc's centre and radius in the plane, m.

    Returns
    -------
    dict of str to (float, float)
        ``name -> (value, standard error)`` for every statistic of the module table
        (``ingestion`` only with ``inlet``); fractions are dimensionless, means and
        standard deviations in m, variances in m².  NaN where a statistic cannot be formed.
    """
    y = np.asarray(y, dtype=float).reshape(-1)
    z = np.asarray(z, dtype=float).reshape(-1)
    n = y.size
    ok = np.isfinite(y) & np.isfinite(z)
    yc, zc = y[ok], z[ok]
    k = int(ok.sum())
    out: dict[str, tuple[float, float]] = {}
    out["crossed_fraction"] = _fraction(k, n)
    out["struck_fraction"] = (
        _fraction(int(n_struck), n) if n_struck is not None else (math.nan, math.nan)
    )
    sy, sz = _mean_std_var(yc), _mean_std_var(zc)
    out["y_mean"], out["y_std"], out["y_var"] = sy["mean"], sy["std"], sy["var"]
    out["z_mean"], out["z_std"] = sz["mean"], sz["std"]
    below = zc < 0.0
    out["below_fraction"] = _fraction(int(below.sum()), k)
    if inlet is not None:
        cy, cz, r = (inlet.y, inlet.z, inlet.radius) if hasattr(inlet, "radius") else tuple(inlet)
        inside = (yc - cy) ** 2 + (zc - cz) ** 2 <= r * r
        out["ingestion"] = _fraction(int(inside.sum()), n)
    lo, hi = _mean_std_var(zc[below]), _mean_std_var(zc[~below])
    out["z_mean_below"], out["z_var_below"] = lo["mean"], lo["var"]
    out["z_mean_above"], out["z_var_above"] = hi["mean"], hi["var"]
    return out


def study_statistics(result) -> dict[str, tuple[float, float]]:
    """:func:`footprint_statistics` of a :class:`~icecore.montecarlo.runner.StudyResult`.

    Parameters
    ----------
    result : StudyResult
        A finished study; its plane coordinates, its ``struck`` count and its spec's inlet
        are used.

    Returns
    -------
    dict of str to (float, float)
        ``name -> (value, standard error)``, as :func:`footprint_statistics`.
    """
    y, z = result.plane_coordinates()
    counts = result.outcome_counts()
    return footprint_statistics(y, z, n_struck=counts.get("struck", 0), inlet=result.spec.inlet)
