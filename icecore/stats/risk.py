"""Risk of a shed piece per component and per engine: outcome probabilities with intervals,
impact energies, and ingestion beside the old plane-disc estimate.

The input is a footprint table (one row per released piece, the columns of
:data:`icecore.montecarlo.runner.COLUMNS`: ``outcome``, ``component``, ``impact_energy``,
``y``, ``z``); nothing here depends on the rest of ``icecore``.

Every piece is a Bernoulli trial for each (outcome, component) pair, so the counts are
binomial and their intervals come from
:func:`statsmodels.stats.proportion.proportion_confint` (Wilson score by default; the
Clopper-Pearson "exact" interval on request).  A proportion of zero trials has the
interval [0, 1] (nothing is known), never NaN: the tables hold no NaN.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import pandas as pd
from statsmodels.stats.proportion import proportion_confint

from ._common import inlet_disc
from .ingestion import ingestion_probability

__all__ = [
    "OUTCOMES",
    "STATION_COLUMNS",
    "RiskTables",
    "proportion_interval",
    "risk_tables",
    "station_bins",
    "station_risk",
]

#: The outcomes of a piece, in the order the tables list them.
OUTCOMES = ("crossed", "struck", "ingested", "timeout", "diverged")
#: The ``component`` of a row that counts every component (or pieces with no component).
ALL = "all"

_METHODS = {"wilson": "wilson", "clopper-pearson": "beta"}


def proportion_interval(
    k: int, n: int, level: float = 0.95, method: str = "wilson"
) -> tuple[float, float]:
    """Two-sided ``level`` interval of a binomial proportion k / n (Wilson score by
    default, or ``"clopper-pearson"``); (0, 1) when ``n`` is 0.

    Parameters
    ----------
    k : int
        Successes (e.g. pieces ingested).
    n : int
        Trials (pieces released).
    level : float, default 0.95
        Confidence level, in (0, 1).
    method : {'wilson', 'clopper-pearson'}

    Returns
    -------
    low, high : float
        The interval's bounds, probabilities in [0, 1].

    Raises
    ------
    ValueError
        An unknown method or a level outside (0, 1).
    """
    if method not in _METHODS:
        raise ValueError(f"method must be 'wilson' or 'clopper-pearson', got {method!r}")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must be in (0, 1), got {level}")
    if n == 0:
        return 0.0, 1.0
    lo, hi = proportion_confint(int(k), int(n), alpha=1.0 - level, method=_METHODS[method])
    # both bounds are exact at k = 0 and k = n (the Wilson formula leaves rounding there)
    return (0.0 if k == 0 else float(lo)), (1.0 if k == n else float(hi))


@dataclass(frozen=True)
class RiskTables:
    """The risk of a study's pieces (:func:`risk_tables`).

    Attributes
    ----------
    outcomes : pandas.DataFrame
        A row per outcome with ``component = "all"`` (every piece with that outcome), then
        for ``struck`` a row per component and for ``ingested`` a row per engine.
        Columns ``outcome, component, k, n, p, low, high``: pieces with that outcome on
        that component, all pieces released, k / n and its interval.
    energy : pandas.DataFrame
        The impact energies (J, translational 1/2 m v^2) of the ``struck`` and the
        ``ingested`` pieces: a row per (outcome, component) as in ``outcomes``, columns
        ``outcome, component, impacts, median_J, p95_J, max_J`` (0.0 where there are no
        impacts; the 95th percentile interpolates linearly).  With an energy threshold
        also ``threshold_J``, ``above`` (impacts above it), ``frac_above`` (of the
        impacts) with ``frac_low, frac_high``, and ``p_above`` (per released piece) with
        ``p_low, p_high``.
    ingestion : pandas.DataFrame
        A row per engine (``model = "inlet face"``: pieces that entered its inlet face in
        the flow the nacelle draws in) and, with a plane disc, a row ``model = "plane
        disc"`` (the old estimate: pieces crossing the collection plane inside the disc,
        :func:`~icecore.stats.ingestion.ingestion_probability`) from the same pieces.
        Columns ``model, engine, k, n, p, low, high``.
    n : int
        Pieces released.
    level : float
        Confidence level of every interval.
    method : str
        ``"wilson"`` or ``"clopper-pearson"``.
    energy_threshold : float or None
        J.
    """

    outcomes: pd.DataFrame
    energy: pd.DataFrame
    ingestion: pd.DataFrame
    n: int
    level: float = 0.95
    method: str = "wilson"
    energy_threshold: float | None = None


def _row(outcome, component, k, n, level, method):
    lo, hi = proportion_interval(k, n, level, method)
    return {
        "outcome": outcome,
        "component": component,
        "k": int(k),
        "n": int(n),
        "p": k / n if n else 0.0,
        "low": lo,
        "high": hi,
    }


def _ordered(names: Sequence[str], seen) -> list[str]:
    """The given names, then any other seen in the table (sorted), without repeats."""
    out = [str(c) for c in names]
    out += sorted({str(c) for c in seen} - set(out) - {""})
    return out


def risk_tables(
    footprints: pd.DataFrame,
    *,
    components: Sequence[str] = (),
    engines: Sequence[str] = (),
    energy_threshold: float | None = None,
    inlet: Any = None,
    level: float = 0.95,
    method: Literal["wilson", "clopper-pearson"] = "wilson",
) -> RiskTables:
    """Outcome probabilities per component and engine, impact energies and ingestion.

    Parameters
    ----------
    footprints : pandas.DataFrame
        One row per released piece with ``outcome``, ``component`` and ``impact_energy``
        (and ``y``, ``z`` for the plane disc).
    components : sequence of str
        Components listed in the ``struck`` rows even where nothing struck them (the
        flow mesh's ``component_names``); others found in the table are added.
    engines : sequence of str
        Engines (nacelle components) listed in the ``ingested`` rows and the ingestion
        table even where nothing was ingested.
    energy_threshold : float, optional
        J: add the fraction of impacts above it, and the probability per piece of such an
        impact, with intervals.
    inlet : optional
        A plane disc (an object with ``y, z, radius``, a mapping or a tuple,
        :func:`~icecore.stats._common.inlet_disc`) for the old estimate beside the engines.
    level : float
        Confidence level, default 0.95.
    method : {'wilson', 'clopper-pearson'}
        Interval of every proportion.

    Returns
    -------
    RiskTables

    Raises
    ------
    ValueError
        No pieces, a negative or non-finite threshold, a bad level or method, or a table
        without the columns.
    """
    need = {"outcome", "component", "impact_energy"}
    missing = sorted(need - set(footprints.columns))
    if missing:
        raise ValueError(f"footprints lack the columns {missing} (a study's footprint table)")
    n = len(footprints)
    if n == 0:
        raise ValueError("risk_tables needs at least one piece: the risk of no piece is undefined")
    if energy_threshold is not None and not (
        np.isfinite(energy_threshold) and energy_threshold >= 0.0
    ):
        raise ValueError(f"energy_threshold = {energy_threshold!r}: must be a finite number >= 0 J")
    proportion_interval(0, 1, level, method)  # checks level and method
    outcome = footprints["outcome"].astype(str).to_numpy()
    comp = footprints["component"].astype(str).to_numpy()
    energy = footprints["impact_energy"].to_numpy(dtype=float)

    rows = []
    groups: list[tuple[str, str, np.ndarray]] = []
    for name in OUTCOMES:
        mask = outcome == name
        rows.append(_row(name, ALL, int(mask.sum()), n, level, method))
        if name in ("struck", "ingested"):
            groups.append((name, ALL, mask))
            names = _ordered(components if name == "struck" else engines, comp[mask])
            for c in names:
                m = mask & (comp == c)
                rows.append(_row(name, c, int(m.sum()), n, level, method))
                groups.append((name, c, m))
    outcomes = pd.DataFrame(rows, columns=["outcome", "component", "k", "n", "p", "low", "high"])

    erows = []
    for name, c, m in groups:
        e = energy[m]
        r = {
            "outcome": name,
            "component": c,
            "impacts": int(e.size),
            "median_J": float(np.median(e)) if e.size else 0.0,
            "p95_J": float(np.percentile(e, 95.0)) if e.size else 0.0,
            "max_J": float(e.max()) if e.size else 0.0,
        }
        if energy_threshold is not None:
            above = int(np.count_nonzero(e > energy_threshold))
            flo, fhi = proportion_interval(above, e.size, level, method)
            plo, phi = proportion_interval(above, n, level, method)
            r.update(
                threshold_J=float(energy_threshold),
                above=above,
                frac_above=above / e.size if e.size else 0.0,
                frac_low=flo,
                frac_high=fhi,
                p_above=above / n,
                p_low=plo,
                p_high=phi,
            )
        erows.append(r)
    energy_table = pd.DataFrame(erows)

    irows = []
    ingested = outcome == "ingested"
    for c in _ordered(engines, comp[ingested]):
        r = _row("ingested", c, int(np.count_nonzero(ingested & (comp == c))), n, level, method)
        irows.append(
            {
                "model": "inlet face",
                "engine": c,
                **{k: r[k] for k in ("k", "n", "p", "low", "high")},
            }
        )
    if inlet is not None:
        cy, cz, radius = inlet_disc(inlet)
        crossed = outcome == "crossed"
        y = np.where(crossed, footprints["y"].to_numpy(dtype=float), np.nan)
        z = np.where(crossed, footprints["z"].to_numpy(dtype=float), np.nan)
        d = ingestion_probability(y, z, cy, cz, radius, method=method, level=level)
        irows.append(
            {
                "model": "plane disc",
                "engine": f"disc y={cy:g} z={cz:g} r={radius:g}",
                "k": d.k,
                "n": d.n,
                "p": d.p,
                "low": d.low,
                "high": d.high,
            }
        )
    ingestion = pd.DataFrame(irows, columns=["model", "engine", "k", "n", "p", "low", "high"])
    return RiskTables(outcomes, energy_table, ingestion, n, level, method, energy_threshold)


# --------------------------------------------------------------------------------------
# risk along a shed line
# --------------------------------------------------------------------------------------
#: The columns of :func:`station_risk`'s table, in order.
STATION_COLUMNS = [
    "station_lo",
    "station_hi",
    "station_mid",
    "n",
    "quantity",
    "component",
    "k",
    "p",
    "low",
    "high",
]


def station_bins(
    bins: int | Sequence[float], span: tuple[float, float] | None = None
) -> np.ndarray:
    """The edges (m) of the station bins of :func:`station_risk`.

    Parameters
    ----------
    bins : int or sequence of float
        A number of equal bins over ``span``, or the edges themselves (m, at least two,
        finite, strictly increasing).
    span : (float, float), optional
        The line's first and last station (m, ``ShedLineSpec.start, end``); needed with
        an int ``bins``.

    Returns
    -------
    numpy.ndarray
        The edges, float, ``len(bins) + 1`` of them for an int.

    Raises
    ------
    ValueError
        A count below 1, a bool, edges that are not a 1-D increasing finite sequence of
        at least two, or an int without a span (or a span with end <= start).
    """
    if isinstance(bins, bool):
        raise ValueError(f"bins = {bins!r}: give a number of bins (int >= 1) or their edges (m)")
    if isinstance(bins, (int, np.integer)):
        if bins < 1:
            raise ValueError(f"bins = {bins}: the number of station bins must be >= 1")
        if span is None:
            raise ValueError(f"bins = {bins}: a number of bins needs the line's (start, end), m")
        lo, hi = float(span[0]), float(span[1])
        if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
            raise ValueError(f"span = {span!r}: the line's end must be finite and > its start")
        return np.linspace(lo, hi, int(bins) + 1)
    try:
        edges = np.asarray(bins, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(
            f"bins = {bins!r}: give a number of bins (int >= 1) or their edges (m)"
        ) from None
    if edges.ndim != 1 or edges.size < 2:
        raise ValueError(f"bins = {bins!r}: the edges must be a flat sequence of at least two (m)")
    if not np.all(np.isfinite(edges)):
        raise ValueError(f"bins = {bins!r}: every edge must be finite (m)")
    if not np.all(np.diff(edges) > 0.0):
        raise ValueError(f"bins = {bins!r}: the edges must be strictly increasing (m)")
    return edges


def station_risk(
    footprints: pd.DataFrame,
    bins: int | Sequence[float] = 10,
    components: Sequence[str] = (),
    engines: Sequence[str] = (),
    energy_threshold: float | None = None,
    level: float = 0.95,
    *,
    span: tuple[float, float] | None = None,
    method: Literal["wilson", "clopper-pearson"] = "wilson",
) -> pd.DataFrame:
    """The risk along a shed line: per station bin, the probability of ingestion per
    engine, of a strike per component and of an impact above an energy, with intervals.

    Each piece falls in the bin of its ``shed_station`` (bins are [lo, hi), the last one
    [lo, hi]; a piece outside every bin is in none); within a bin each piece is a
    Bernoulli trial as in :func:`risk_tables`, the interval that of
    :func:`proportion_interval`.

    Parameters
    ----------
    footprints : pandas.DataFrame
        One row per released piece with ``shed_station`` (m), ``outcome``, ``component``
        and ``impact_energy`` (J): a study's footprint table.
    bins : int or sequence of float, default 10
        A number of equal bins over ``span`` (by default the stations' own range) or the
        edges (m), :func:`station_bins`.
    components : sequence of str
        Components listed in the ``struck`` rows even where nothing struck them; others
        found in the table are added.
    engines : sequence of str
        Engines listed in the ``ingested`` rows even where nothing was ingested.
    energy_threshold : float, optional
        J: add the probability of a strike or an ingestion with ``impact_energy`` above it.
    level : float, default 0.95
        Confidence level of every interval.
    span : (float, float), optional
        The line's first and last station, m (``ShedLineSpec.start, end``).
    method : {'wilson', 'clopper-pearson'}

    Returns
    -------
    pandas.DataFrame
        A row per bin x quantity (bins in order along the line, then the quantities), the
        columns :data:`STATION_COLUMNS`: ``station_lo, station_hi, station_mid`` (m), ``n``
        (pieces in the bin), ``quantity`` (``"ingested"``, ``"struck"`` or ``"energy>X
        J"``), ``component`` (the engine, the component, ``"all"`` for any of them), ``k``
        (pieces of the bin with it), ``p = k / n`` and its interval ``low, high`` (which
        always contains p: a bound off by a rounding at k = 0 or k = n is clipped to it).  An
        empty bin has p = 0 and the interval [0, 1]: the table holds no NaN.

    Raises
    ------
    ValueError
        A table without the columns, no pieces, bad ``bins`` (:func:`station_bins`), a
        negative or non-finite threshold, a bad level or method.
    """
    need = {"shed_station", "outcome", "component", "impact_energy"}
    missing = sorted(need - set(footprints.columns))
    if missing:
        raise ValueError(
            f"footprints lack the columns {missing} (a study's footprint table, shed along a line)"
        )
    if len(footprints) == 0:
        raise ValueError("station_risk needs at least one piece: the risk of no piece is undefined")
    if energy_threshold is not None and not (
        np.isfinite(energy_threshold) and energy_threshold >= 0.0
    ):
        raise ValueError(f"energy_threshold = {energy_threshold!r}: must be a finite number >= 0 J")
    proportion_interval(0, 1, level, method)  # checks level and method
    station = footprints["shed_station"].to_numpy(dtype=float)
    if span is None and isinstance(bins, (int, np.integer)) and not isinstance(bins, bool):
        lo, hi = float(np.min(station)), float(np.max(station))
        span = (lo, hi) if hi > lo else (lo - 0.5, lo + 0.5)
    edges = station_bins(bins, span)
    # bin b holds edges[b] <= s < edges[b + 1]; the last bin also holds s == edges[-1]
    which = np.searchsorted(edges, station, side="right") - 1
    which[station == edges[-1]] = edges.size - 2
    which[(station < edges[0]) | (station > edges[-1]) | ~np.isfinite(station)] = -1

    outcome = footprints["outcome"].astype(str).to_numpy()
    comp = footprints["component"].astype(str).to_numpy()
    energy = footprints["impact_energy"].to_numpy(dtype=float)
    struck, ingested = outcome == "struck", outcome == "ingested"
    quantities: list[tuple[str, str, np.ndarray]] = []
    for name, mask, names in (
        ("ingested", ingested, engines),
        ("struck", struck, components),
    ):
        quantities.append((name, ALL, mask))
        quantities += [(name, c, mask & (comp == c)) for c in _ordered(names, comp[mask])]
    if energy_threshold is not None:
        hit = (struck | ingested) & (energy > energy_threshold)
        quantities.append((f"energy>{energy_threshold:g} J", ALL, hit))

    rows = []
    for b in range(edges.size - 1):
        in_bin = which == b
        n = int(in_bin.sum())
        lo, hi = float(edges[b]), float(edges[b + 1])
        for name, c, mask in quantities:
            k = int(np.count_nonzero(mask & in_bin))
            p = k / n if n else 0.0
            plo, phi = proportion_interval(k, n, level, method)
            # Wilson's bound at k = 0 (k = n) can miss p by a rounding (5.6e-17): clip it
            plo, phi = min(plo, p), max(phi, p)
            rows.append(
                {
                    "station_lo": lo,
                    "station_hi": hi,
                    "station_mid": 0.5 * (lo + hi),
                    "n": n,
                    "quantity": name,
                    "component": c,
                    "k": k,
                    "p": p,
                    "low": plo,
                    "high": phi,
                }
            )
    return pd.DataFrame(rows, columns=STATION_COLUMNS)
