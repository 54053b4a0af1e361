"""Input checks shared by the statistics modules (private)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


def as_1d(samples: npt.ArrayLike, name: str = "samples") -> FloatArray:
    """Return ``samples`` as a 1-D float64 array (NaN allowed), or raise ``ValueError``."""
    arr = np.asarray(samples, dtype=np.float64)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {arr.shape}")
    return arr


def as_finite_1d(samples: npt.ArrayLike, name: str = "samples", min_n: int = 1) -> FloatArray:
    """Return ``samples`` as a finite 1-D float64 array with at least ``min_n`` values.

    The fitting functions refuse NaN rather than drop it silently: a NaN footprint means a
    piece that never reached the plane, and whether to drop it is the caller's decision
    (:func:`icecore.stats.summarize` drops and counts them).
    """
    arr = as_1d(samples, name)
    bad = int(np.count_nonzero(~np.isfinite(arr)))
    if bad:
        raise ValueError(
            f"{name} contains {bad} non-finite value(s); drop pieces that did not cross "
            "the plane before fitting (e.g. samples[np.isfinite(samples)])"
        )
    if arr.size < min_n:
        raise ValueError(f"{name} needs at least {min_n} value(s), got {arr.size}")
    return arr


def finite_values(values: npt.ArrayLike) -> FloatArray:
    """The finite entries of ``values``, flattened to a 1-D float64 array (NaN -- a piece
    that did not cross the plane -- and inf dropped).  Shared by the plots and the app.

    Parameters
    ----------
    values : array_like
        Any shape; e.g. crossing coordinates, m.

    Returns
    -------
    numpy.ndarray, shape (k,)
        The finite values, float64, in their order.
    """
    a = np.asarray(values, dtype=np.float64).ravel()
    return a[np.isfinite(a)]


def inlet_disc(inlet: Any) -> tuple[float, float, float]:
    """(centre_y, centre_z, radius) of an engine inlet given as an object with ``y``, ``z``
    and ``radius`` (an :class:`~icecore.specs.InletSpec`), a mapping with those keys, or a
    ``(centre_y, centre_z, radius)`` tuple.  Shared by the statistics and the plots.

    Parameters
    ----------
    inlet : InletSpec, mapping or tuple
        The disc, m.

    Returns
    -------
    centre_y, centre_z, radius : float
        m.

    Raises
    ------
    TypeError
        Anything else.
    """
    if isinstance(inlet, Mapping):
        return float(inlet["y"]), float(inlet["z"]), float(inlet["radius"])
    if all(hasattr(inlet, a) for a in ("y", "z", "radius")):
        return float(inlet.y), float(inlet.z), float(inlet.radius)
    try:
        cy, cz, r = inlet
    except (TypeError, ValueError):
        raise TypeError(
            "inlet must have y, z and radius (e.g. an InletSpec), be a mapping with those "
            "keys, or a (centre_y, centre_z, radius) tuple"
        ) from None
    return float(cy), float(cz), float(r)
