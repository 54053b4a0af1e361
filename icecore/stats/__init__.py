"""Statistics of footprint maps (thesis 2.4 and 3.2).

Inputs are plain arrays of crossing coordinates on the collection plane (y spanwise,
z vertical, m), one entry per shed piece, NaN for pieces that never crossed; nothing here
depends on the rest of ``icecore``.

* :mod:`.pdf` -- KDEs, the normal fit of P(Y), the split "binormal" and EM mixture of P(Z).
* :mod:`.ks` -- Kolmogorov-Smirnov tests (Massey's critical value, Lilliefors p-value).
* :mod:`.convergence` -- mean and variance against N, the thesis's eps rule, standard
  errors and the N needed for a given precision.
* :mod:`.ingestion` -- the fraction of pieces entering an inlet disc, with an interval.
* :mod:`.risk` -- outcome probabilities per component and engine, impact energies.

:func:`summarize` runs all of it on one study.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from ._common import as_1d, finite_values, inlet_disc
from .convergence import (
    DEFAULT_NS,
    RequiredN,
    RunningStats,
    component_convergence,
    convergence_table,
    n_required,
    running_mean_variance,
)
from .ingestion import IngestionResult, ingestion_probability
from .ks import MASSEY_C_005, KSResult, ks_components, ks_normal, ks_test
from .pdf import (
    BinormalFit,
    MixtureFit,
    NormalFit,
    fit_binormal,
    fit_gmm2,
    fit_normal,
    kde_1d,
    kde_2d,
    matlab_bandwidth,
)
from .risk import RiskTables, proportion_interval, risk_tables

__all__ = [
    # pdf
    "matlab_bandwidth",
    "kde_1d",
    "kde_2d",
    "NormalFit",
    "BinormalFit",
    "MixtureFit",
    "fit_normal",
    "fit_binormal",
    "fit_gmm2",
    # ks
    "MASSEY_C_005",
    "KSResult",
    "ks_test",
    "ks_normal",
    "ks_components",
    # convergence
    "DEFAULT_NS",
    "convergence_table",
    "component_convergence",
    "RequiredN",
    "n_required",
    "RunningStats",
    "running_mean_variance",
    # ingestion
    "IngestionResult",
    "ingestion_probability",
    # risk
    "RiskTables",
    "proportion_interval",
    "risk_tables",
    # inputs
    "finite_values",
    "inlet_disc",
    # all together
    "summarize",
]


def summarize(
    y: npt.ArrayLike,
    z: npt.ArrayLike,
    ns: Sequence[int] = DEFAULT_NS,
    eps: float = 0.01,
    inlet: Any = None,
    *,
    split: float = 0.0,
    ingestion_method: str = "wilson",
    seed: int = 0,
) -> dict[str, Any]:
    """All the statistics of one footprint study, as the thesis reports them and better.

    Parameters
    ----------
    y, z : array_like, shape (n_pieces,)
        Crossing coordinates in piece order; NaN (or inf) for pieces that did not cross.
    ns : sequence of int, default (50, 200, 500, 1000, 5000)
        Study sizes for the convergence tables.
    eps : float, default 0.01
        Tolerance of the convergence rule and target of :func:`n_required`.
    inlet : optional
        Inlet disc: an object with ``y``, ``z``, ``radius`` (an ``InletSpec``), a mapping
        with those keys, or a ``(centre_y, centre_z, radius)`` tuple.  ``None`` skips the
        ingestion estimate.
    split : float, keyword-only, default 0.0
        Split of P(Z) into function 1 (below) and function 2.
    ingestion_method : {'wilson', 'clopper-pearson'}, keyword-only
        Interval for the ingestion probability.
    seed : int, keyword-only, default 0
        Seed of :func:`fit_gmm2`'s extra starts.

    Returns
    -------
    dict
        - ``n_pieces``: pieces in the study.
        - ``n_crossed``: pieces with finite y and z (used by the fits).
        - ``n_dropped``: ``n_pieces - n_crossed``: pieces ignored by the fits.
        - ``normal_y``: :class:`NormalFit` of y, or None.
        - ``binormal_z``: :class:`BinormalFit` of z, or None.
        - ``gmm_z``: :class:`MixtureFit` of z, or None.
        - ``ks_y``: :class:`KSResult` of y against ``normal_y``, or None.
        - ``ks_z``: ``{'function1': KSResult | None, 'function2': ...}``
          (:func:`ks_components`); both None if no binormal fit.
        - ``ks_z_gmm``: :class:`KSResult` of z against ``gmm_z``, or None.
        - ``convergence_y``: :func:`convergence_table` of y (DataFrame).
        - ``convergence_z``: :func:`component_convergence` of z (DataFrame).
        - ``n_required``: ``{'y': RequiredN | None, 'z_function1': ...,
          'z_function2': ...}``.
        - ``ingestion``: :class:`IngestionResult` or None (no inlet given).
        - ``notes``: list of str: why any entry above is None.

    Notes
    -----
    A fit that cannot be made (too few crossings, zero spread) gives ``None`` and a note
    instead of an exception, so that a small or failed study still gets a summary.
    The ingestion estimate uses all pieces (non-crossing ones count as not ingested).
    """
    yy = as_1d(y, "y")
    zz = as_1d(z, "z")
    if yy.shape != zz.shape:
        raise ValueError(f"y and z must have the same length, got {yy.size} and {zz.size}")
    crossed = np.isfinite(yy) & np.isfinite(zz)
    yc, zc = yy[crossed], zz[crossed]
    notes: list[str] = []

    def attempt(label: str, func: Any, *args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except ValueError as exc:
            notes.append(f"{label}: {exc}")
            return None

    normal_y = attempt("normal_y", fit_normal, yc)
    binormal_z = attempt("binormal_z", fit_binormal, zc, split=split)
    gmm_z = attempt("gmm_z", fit_gmm2, zc, seed, split=split)
    ks_y = ks_test(yc, normal_y) if normal_y is not None else None
    ks_z: dict[str, KSResult | None] = {"function1": None, "function2": None}
    if binormal_z is not None:
        ks_z = ks_components(zc, binormal_z)
    ks_z_gmm = ks_test(zc, gmm_z) if gmm_z is not None else None

    # Convergence works in piece order, so keep non-crossing pieces as NaN in place.
    y_pieces = np.where(crossed, yy, np.nan)
    z_pieces = np.where(crossed, zz, np.nan)
    convergence_y = convergence_table(y_pieces, ns, eps)
    convergence_z = component_convergence(z_pieces, ns, split=split, eps=eps)
    required = {
        "y": attempt("n_required.y", n_required, yc, eps),
        "z_function1": attempt("n_required.z_function1", n_required, zc[zc < split], eps),
        "z_function2": attempt("n_required.z_function2", n_required, zc[zc >= split], eps),
    }

    ingestion = None
    if inlet is not None:
        cy, cz, r = inlet_disc(inlet)
        ingestion = attempt(
            "ingestion", ingestion_probability, yy, zz, cy, cz, r, method=ingestion_method
        )

    return {
        "n_pieces": int(yy.size),
        "n_crossed": int(crossed.sum()),
        "n_dropped": int(yy.size - crossed.sum()),
        "normal_y": normal_y,
        "binormal_z": binormal_z,
        "gmm_z": gmm_z,
        "ks_y": ks_y,
        "ks_z": ks_z,
        "ks_z_gmm": ks_z_gmm,
        "convergence_y": convergence_y,
        "convergence_z": convergence_z,
        "n_required": required,
        "ingestion": ingestion,
        "notes": notes,
    }
