"""A study's result: the footprint table's layout, :class:`StudyResult` (its statistics,
risk tables, figures and folder), and reading a study folder back (:func:`load_study`,
with the checks that a saved chunk holds what it should)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from icecore import _hooks
from icecore._version import __version__
from icecore.flow.solution import FlowSolution
from icecore.montecarlo.sampling import sample
from icecore.particle.trajectory import OUTCOME_NAMES
from icecore.specs import SpecError, StudySpec, dumps_toml, loads_toml
from icecore.store import StoreError, atomic_write_bytes, read_json, read_parquet, write_parquet

__all__ = ["COLUMNS", "StudyResult", "load_study", "read_chunk"]

#: What each strike hit and how hard: the columns after the initial conditions.
#: ``component``: the component of the panel nearest the strike point (``struck``,
#: ``ingested``: the engine), "" for the other outcomes; ``panel``: that panel's index in
#: the flow's mesh, -1 otherwise; ``impact_speed`` (m/s): the piece's speed at the strike
#: (the aircraft is fixed); ``impact_normal_speed`` (m/s): its component along the panel's
#: outward normal, positive into the surface; ``impact_energy`` (J): the translational
#: kinetic energy 1/2 m v^2 (rotation not included).  0.0 where there is no impact: an
#: output table holds no NaN.  The impact point is the row's ``x, y, z``.
IMPACT_COLUMNS = ["component", "panel", "impact_speed", "impact_normal_speed", "impact_energy"]
#: Values of the impact columns in a table saved before they existed (no strike recorded).
IMPACT_DEFAULTS = {
    "component": "",
    "panel": -1,
    "impact_speed": 0.0,
    "impact_normal_speed": 0.0,
    "impact_energy": 0.0,
}

#: Where each piece was shed: ``source``, what it left (the lifting surface's
#: or the fuselage's name, ``"point"`` for ``shed.point``; ``"wing"`` on a wing-alone
#: study) and ``shed_station`` (m), where along it: the span station on a lifting surface
#: (its own frame, root to tip: ``span_y``, or the piece's own draw along a span jitter or
#: a shed line), ``station_x`` behind the nose on a fuselage, 0.0 for a point.  The shed
#: point itself is the row's ``x0, y0, z0``.
SOURCE_COLUMNS = ["source", "shed_station"]

#: The footprint table's columns, in order (one row per released piece).
COLUMNS = [
    "piece",
    "outcome",
    "x",
    "y",
    "z",
    "t",
    "u",
    "v",
    "w",
    "qw",
    "qx",
    "qy",
    "qz",
    "p",
    "q",
    "r",
    "steps",
    "x0",
    "y0",
    "z0",
    "u0",
    "v0",
    "w0",
    "roll0",
    "pitch0",
    "yaw0",
    "p0",
    "q0",
    "r0",
    "length",
    "width",
    "thickness",
    "mass",
    *SOURCE_COLUMNS,
    *IMPACT_COLUMNS,
]

#: The columns every saved footprint table holds (those written before the source and
#: impact columns: they read back with the study's source and :data:`IMPACT_DEFAULTS`).
LEGACY_COLUMNS = [c for c in COLUMNS if c not in IMPACT_COLUMNS + SOURCE_COLUMNS]
#: The footprint columns that hold text.
TEXT_COLUMNS = ["source", "component"]


@dataclass
class StudyResult:
    """A finished (or cancelled) study.

    Attributes
    ----------
    spec : StudySpec
    footprints : pandas.DataFrame
        One row per released piece, in piece order (:data:`COLUMNS`).
    complete : bool
        False when the run was cancelled before every piece flew.
    timings : dict
        ``flow_s`` (panel solution), ``field_s`` (fast-field set-up), ``trajectories_s``,
        ``total_s``.
    flow : FlowSolution or None
        The flow the pieces flew through (not saved).
    """

    spec: StudySpec
    footprints: pd.DataFrame
    complete: bool = True
    timings: dict = field(default_factory=dict)
    flow: FlowSolution | None = None

    @property
    def crossed(self) -> pd.DataFrame:
        """Rows of the pieces that crossed the plane."""
        return self.footprints[self.footprints["outcome"] == "crossed"]

    def outcome_counts(self) -> dict[str, int]:
        """Pieces per outcome.

        Returns
        -------
        dict of str to int
            ``crossed``, ``struck``, ``timeout``, ``diverged`` and ``ingested``, each
            present (0 where no piece had it); they sum to ``len(footprints)``.
        """
        counts = self.footprints["outcome"].value_counts()
        return {name: int(counts.get(name, 0)) for name in OUTCOME_NAMES[1:]}

    def plane_coordinates(self) -> tuple[np.ndarray, np.ndarray]:
        """Crossing y and z in piece order, NaN where a piece did not cross (the form the
        statistics take: the first N pieces are a study of N).

        Returns
        -------
        y, z : numpy.ndarray, shape (n_pieces,)
            Crossing coordinates on the collection plane, m.
        """
        f = self.footprints
        hit = (f["outcome"] == "crossed").to_numpy()
        return np.where(hit, f["y"].to_numpy(), np.nan), np.where(hit, f["z"].to_numpy(), np.nan)

    def stats(self, ns=(50, 200, 500, 1000, 5000), eps: float = 0.01) -> dict:
        """Fits, KS tests, convergence tables and ingestion (:func:`icecore.stats.summarize`).

        Parameters
        ----------
        ns : sequence of int, default (50, 200, 500, 1000, 5000)
            Study sizes (numbers of pieces) of the convergence tables.
        eps : float, default 0.01
            Tolerance of the thesis's convergence rule, m on the mean and m² on the
            variance, and the target of :func:`icecore.stats.n_required`.

        Returns
        -------
        dict
            As :func:`icecore.stats.summarize`: ``n_pieces``, ``n_crossed``, the fits
            (``normal_y``, ``binormal_z``, ``gmm_z``; m), the KS tests, the convergence
            tables and, with ``spec.inlet``, the ingestion probability and its interval.
        """
        from icecore.stats import summarize

        y, z = self.plane_coordinates()
        return summarize(y, z, ns=ns, eps=eps, inlet=self.spec.inlet)

    def risk(
        self,
        energy_threshold: float | None = None,
        level: float = 0.95,
        method: str = "wilson",
        *,
        by: str | None = None,
        bins=10,
    ):
        """What the pieces hit, how hard, and which engine took them in
        (:func:`icecore.stats.risk.risk_tables`): the probability of each outcome per
        component and engine with its interval, the impact energies (with the fraction
        above ``energy_threshold``, J) and ingestion per engine beside the plane-disc
        estimate of ``spec.inlet`` from the same pieces.

        Parameters
        ----------
        energy_threshold : float, optional
            Impact energy, J: add the fraction of impacts above it and the probability
            per piece of such an impact (default: none).
        level : float, default 0.95
            Confidence level of every interval.
        method : {'wilson', 'clopper-pearson'}
            Interval of every proportion.
        by : {None, 'station'}
            ``"station"``: the risk map along the study's shed line instead
            (:meth:`station_risk`).
        bins : int or sequence of float, default 10
            With ``by="station"``: equal bins over the line or their edges, m.

        Returns
        -------
        RiskTables or pandas.DataFrame
            :class:`icecore.stats.risk.RiskTables`: the outcome, impact-energy and
            ingestion tables (pandas DataFrames); with ``by="station"`` the table of
            :func:`icecore.stats.risk.station_risk`.
        """
        from icecore.stats.risk import risk_tables

        if by is not None:
            if by != "station":
                raise ValueError(
                    f"by = {by!r}: the risk is mapped by 'station' or not at all (None)"
                )
            return self.station_risk(bins, energy_threshold, level, method)
        components, engines = self.component_names()
        return risk_tables(
            self.footprints,
            components=components,
            engines=engines,
            energy_threshold=energy_threshold,
            inlet=self.spec.inlet,
            level=level,
            method=method,
        )

    def station_risk(
        self,
        bins=10,
        energy_threshold: float | None = None,
        level: float = 0.95,
        method: str = "wilson",
    ) -> pd.DataFrame:
        """The risk map along the study's shed line (``spec.shed.line``): per station bin,
        the probability of ingestion per engine, of a strike per component and of an
        impact above ``energy_threshold`` (J), each with its interval
        (:func:`icecore.stats.risk.station_risk`; an int ``bins`` divides the line's
        [start, end] equally).

        Raises
        ------
        ValueError
            A study without a shed line or a table without ``shed_station``, bad ``bins``.
        """
        from icecore.stats.risk import station_risk

        line = self.spec.shed.line
        if line is None:
            raise ValueError(
                "risk(by='station') needs a study shed along a line (spec.shed.line); "
                "this one sheds every piece from one station"
            )
        if "shed_station" not in self.footprints.columns:
            raise ValueError("risk(by='station'): the footprints have no 'shed_station' column")
        components, engines = self.component_names()
        return station_risk(
            self.footprints,
            bins,
            components,
            engines,
            energy_threshold,
            level,
            span=(line.start, line.end),
            method=method,
        )

    def component_names(self) -> tuple[list[str], list[str]]:
        """The components the pieces can strike and the engines (nacelles) that can ingest
        them, named as in the ``component`` column.

        Returns
        -------
        components, engines : list of str
            Component names (``["wing"]`` for a wing alone) and engine names (none for a
            wing alone; ``n_r`` and ``n_l`` for a mirrored nacelle ``n``).
        """
        ac = self.spec.aircraft
        if ac is None:
            names = list(self.flow.mesh.component_names) if self.flow is not None else ["wing"]
            return names, []
        engines = [
            n
            for c in ac.nacelles
            for n in ([f"{c.name}_r", f"{c.name}_l"] if c.mirror else [c.name])
        ]
        return list(ac.component_names), engines

    # ------------------------------------------------------------- notebook display
    @property
    def plot(self):
        """The app's figures of this study: ``res.plot.footprint()``, ``.density()``,
        ``.pdf()``, ``.ecdf()``, ``.convergence()``, ``.trajectories()``
        (:class:`icecore.ui.display.StudyPlots`; each returns a Plotly figure).

        icecore.ui.display sits above the Monte-Carlo layer, so this looks the class up in
        :mod:`icecore._hooks`, where icecore.ui.display registers it (``import icecore`` does)."""
        plots = _hooks.get("study_plots")
        if plots is None:
            raise RuntimeError("StudyResult.plot needs icecore.ui.display: import icecore first")
        return plots(self)

    def __repr__(self) -> str:
        return _hooks.render(
            "result_repr",
            self,
            lambda s: f"<StudyResult: {len(s.footprints)} pieces, complete={s.complete}>",
        )

    def _repr_pretty_(self, p, cycle: bool) -> None:
        p.text(repr(self) if cycle else _hooks.render("result_text", self, repr))

    def _repr_html_(self) -> str | None:
        return _hooks.render("result_html", self, lambda _: None)

    def save(self, path: str | Path) -> Path:
        """Write ``footprints.parquet`` and ``meta.json`` (with the spec as TOML) into the
        folder ``path``, atomically; :func:`load_study` reads them back exactly.

        ``meta.json`` is what makes a folder a study: an old one is removed first and the
        new one written last, so a save that fails half-way (a full disk, a read-only
        folder: an ``OSError`` naming the folder) leaves a folder that does not load,
        never footprints under another study's metadata.

        Parameters
        ----------
        path : str or Path
            The folder (created if missing; a study already there is replaced).

        Returns
        -------
        Path
            The folder, for :func:`load_study`.
        """
        path = Path(path)
        try:
            path.mkdir(parents=True, exist_ok=True)
            (path / "meta.json").unlink(missing_ok=True)
        except OSError as exc:
            raise OSError(
                exc.errno, f"cannot save the study in the folder {path} ({exc.strerror or exc})"
            ) from exc
        write_parquet(self.footprints, path / "footprints.parquet")
        meta = {
            "format": "icecore-study-1",
            "icecore_version": __version__,
            "spec_toml": dumps_toml(self.spec),
            "complete": self.complete,
            "timings": self.timings,
        }
        atomic_write_bytes(path / "meta.json", json.dumps(meta, indent=1).encode())
        return path


def check_footprints(
    frame: pd.DataFrame,
    pieces: np.ndarray,
    where: str,
    hint: str = "",
    spec: StudySpec | None = None,
) -> pd.DataFrame:
    """Refuse a footprint table that icecore did not write for these pieces: wrong or
    shuffled piece numbers, unknown outcomes, non-numeric or non-finite values.

    The one check of every table read back from disk (a saved study, a chunk of a run
    being resumed by either runner); raises :class:`~icecore.store.StoreError` naming
    ``where``, with ``hint`` (what to do about it) appended.  A table saved before the
    :data:`SOURCE_COLUMNS` existed gets them from ``spec`` (the pieces' own draws: they
    are what the run used), or ``""`` and 0.0 without a spec."""
    n = len(pieces)
    span = f"{pieces[0]} .. {pieces[-1]}" if n else "(none)"
    got = frame["piece"].to_numpy()
    if len(frame) != n or got.dtype.kind not in "iu" or not np.array_equal(got, pieces):
        raise StoreError(f"{where}: holds {len(frame)} rows, not pieces {span} in order{hint}")
    outcome = frame["outcome"].astype(str)
    unknown = sorted(set(outcome) - set(OUTCOME_NAMES[1:]))
    if unknown:
        raise StoreError(f"{where}: unknown outcomes {unknown[:5]}{hint}")
    frame = frame.copy()
    for c, value in IMPACT_DEFAULTS.items():
        if c not in frame.columns:  # a table saved before the impact columns existed
            frame[c] = value
    if any(c not in frame.columns for c in SOURCE_COLUMNS):  # ... or the source columns
        if spec is not None and n:
            ic = sample(spec, int(pieces[0]), int(pieces[-1]) + 1)
            source, station = ic.source, ic.station
        else:
            source, station = "", 0.0
        frame["source"] = source
        frame["shed_station"] = station
    frame = frame[COLUMNS]
    for c in TEXT_COLUMNS:
        col = frame[c]
        if not pd.api.types.is_string_dtype(col) or not all(isinstance(v, str) for v in col):
            raise StoreError(f"{where}: column {c!r} must hold text{hint}")
    if frame["panel"].dtype.kind not in "iu":
        raise StoreError(f"{where}: column 'panel' must hold integers{hint}")
    numeric = [c for c in COLUMNS if c not in ("piece", "outcome", *TEXT_COLUMNS)]
    for c in numeric:
        col = frame[c]
        if not pd.api.types.is_numeric_dtype(col) or not np.all(
            np.isfinite(col.to_numpy(dtype=float))
        ):
            raise StoreError(f"{where}: column {c!r} must hold finite numbers{hint}")
    frame["outcome"] = pd.Categorical(outcome, categories=list(OUTCOME_NAMES))
    # the dtype the DataFrame constructor gives text (str on pandas 3, object before)
    for c in TEXT_COLUMNS:
        frame[c] = frame[c].astype(str)
    return frame


CHUNK_HINT = "; delete it to re-run those pieces"


def _read_footprints(path: Path) -> pd.DataFrame:
    """A footprint table from disk with every column of :data:`LEGACY_COLUMNS` (the impact
    columns are added by :func:`check_footprints` where an older file lacks them)."""
    frame = read_parquet(path)
    missing = [c for c in LEGACY_COLUMNS if c not in frame.columns]
    if missing:
        raise StoreError(f"{path}: missing columns {missing}")
    return frame


def read_chunk(path: Path, start: int, stop: int, spec: StudySpec | None = None) -> pd.DataFrame:
    """The footprints of pieces ``start .. stop - 1`` read back from a run's chunk file and
    checked by :func:`check_footprints` (used by the in-process and the Dask runner alike,
    so a damaged chunk is refused with the same :class:`~icecore.store.StoreError`);
    ``spec``: the run's study (fills the source columns of an older chunk)."""
    try:
        frame = _read_footprints(path)
    except StoreError as exc:
        raise StoreError(f"{exc}{CHUNK_HINT}") from None
    return check_footprints(frame, np.arange(start, stop), str(path), CHUNK_HINT, spec)


def load_study(path: str | Path) -> StudyResult:
    """Read a study saved by :meth:`StudyResult.save`.  Files are parsed as data (JSON,
    TOML, Parquet), never executed or unpickled; anything that is not what icecore wrote
    raises :class:`~icecore.store.StoreError` naming the file.

    Parameters
    ----------
    path : str or Path
        The study's folder (``footprints.parquet`` and ``meta.json``), as given to
        :meth:`StudyResult.save` or to ``run_study(results_dir=...)``.

    Returns
    -------
    StudyResult
        The saved spec, footprints, ``complete`` flag and timings, exactly as saved;
        ``flow`` is None (a flow is not saved: ``ic.solve_flow`` gives it again).

    Raises
    ------
    StoreError
        A file that is missing, not what icecore wrote, or of another format.

    Examples
    --------
    >>> import tempfile
    >>> import icecore as ic
    >>> res = ic.run_study(ic.StudySpec(wing=ic.WingSpec.thesis_mesh(), n_trajectories=20), progress=False)
    >>> folder = res.save(tempfile.mkdtemp())
    >>> back = ic.load_study(folder)
    >>> back.spec == res.spec, back.footprints.equals(res.footprints)
    (True, True)
    """
    path = Path(path)
    meta_path = path / "meta.json"
    meta = read_json(meta_path)
    if meta.get("format") != "icecore-study-1":
        raise StoreError(f"{meta_path}: unknown format {meta.get('format')!r}")
    if not isinstance(meta.get("spec_toml"), str):
        raise StoreError(f"{meta_path}: 'spec_toml' must be the study's TOML text")
    timings = meta.get("timings", {})
    if not isinstance(timings, dict) or not all(
        isinstance(v, (int, float)) for v in timings.values()
    ):
        raise StoreError(f"{meta_path}: 'timings' must map names to numbers")
    try:
        spec = loads_toml(meta["spec_toml"], StudySpec)
    except SpecError as exc:
        raise StoreError(f"{meta_path}: {exc}") from None
    complete = bool(meta.get("complete", True))
    footprints = _read_footprints(path / "footprints.parquet")
    n = spec.n_trajectories if complete else len(footprints)
    footprints = check_footprints(
        footprints, np.arange(n), str(path / "footprints.parquet"), spec=spec
    )
    return StudyResult(spec, footprints, complete, dict(timings))
