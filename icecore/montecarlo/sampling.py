"""Random initial conditions of the released pieces (docs/physics.md section 5, thesis 2.3).

Piece ``i`` of a study always draws from its own stream,
``SeedSequence(seed, spawn_key=(i,))`` (the i-th child of ``SeedSequence(seed).spawn``),
and always draws the same fourteen numbers in the same order, whatever the options: the
footprint of piece i is then bitwise the same for any thread count, chunk size or number of
Dask workers, and switching an optional random input on does not reshuffle the others.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from icecore.flow.fastfield import ReleaseLine
from icecore.geometry.components import fuselage_surface_point, surface_leading_edge
from icecore.geometry.wing import leading_edge, section_airfoil
from icecore.specs import FuselageSpec, ShedLineSpec, SizeSpec, StudySpec

__all__ = [
    "InitialConditions",
    "shed_point",
    "release_points",
    "sample",
    "line_stations",
    "size_scale",
    "source_name",
]

N_DRAWS = 14  # 3 angles, 3 velocity components, span jitter, size jitter, 3 spin rates, 3 for randi


@dataclass(frozen=True)
class InitialConditions:
    """Per-piece initial state, arrays of length n (or (n, 3)).

    Attributes
    ----------
    piece : (n,) int64
        Piece indices in the study.
    position, velocity : (n, 3) float64
        Release point (m) and inertial velocity (m/s).
    euler_deg : (n, 3) float64
        Roll, pitch, yaw (aerospace Z-Y-X), degrees.
    omega : (n, 3) float64
        Body rates, rad/s.
    sizes : (n, 3) float64
        The piece's length, width, thickness, m (:attr:`PlateSpec.dims` and the other
        shapes' ``dims``).
    masses : (n,) float64
        The piece's mass, kg (scaled with the volume when the size is drawn).
    source : str
        What the pieces are shed from (:func:`source_name`).
    station : (n,) float64
        Where along it, m: the span station on a lifting surface, ``station_x`` on a
        fuselage, 0 for a point (the footprint's ``shed_station``); zeros when not given.
    """

    piece: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    euler_deg: np.ndarray
    omega: np.ndarray
    sizes: np.ndarray
    masses: np.ndarray
    source: str = ""
    station: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.station is None:
            object.__setattr__(self, "station", np.zeros(len(self.piece)))


def _shed_foil(spec: StudySpec):
    """The section airfoil of the wing or surface pieces leave along a span (built once
    for many stations)."""
    wing = spec.wing if spec.aircraft is None else spec.shed_surface[0].wing
    return section_airfoil(wing)


def _leading_edge(spec: StudySpec, y: float, foil=None) -> np.ndarray:
    """The leading edge at span station ``y`` of the wing, or on an aircraft of the
    surface ``shed.surface`` (in the aircraft frame; ``name_l`` of a surface whose
    ``wing.mirror`` is set is its own port half, y -> -y in the surface's frame).
    ``foil``: :func:`_shed_foil`, when the caller has it."""
    if spec.aircraft is None:
        return leading_edge(spec.wing, y, foil).copy()
    surface, image = spec.shed_surface
    if image and not surface.mirror:
        return surface_leading_edge(surface, -y, foil=foil)
    return surface_leading_edge(surface, y, image, foil)


def _station_point(spec: StudySpec, station: float, foil=None) -> np.ndarray:
    """The release point (3,) m at a station of the study's shed line or jitter: on a
    lifting surface its leading edge at span station ``station`` moved ``shed.offset``
    upstream; on a fuselage its surface ``station`` m behind the nose tip at
    ``shed.angle_deg``, moved ``shed.offset`` out along the normal."""
    shed = spec.shed
    if spec.aircraft is not None and isinstance(spec.shed_component, FuselageSpec):
        p, n = fuselage_surface_point(spec.shed_component, station, shed.angle_deg or 0.0)
        return p + shed.offset * n
    p = _leading_edge(spec, station, foil)
    p[0] -= shed.offset
    return p


def _on_fuselage(spec: StudySpec) -> bool:
    return spec.aircraft is not None and isinstance(spec.shed_component, FuselageSpec)


def line_stations(line: ShedLineSpec, u: np.ndarray) -> np.ndarray:
    """Span stations (m) of a shed line at the uniform draws ``u`` ((n,) in [0, 1)): the
    quantile function of the line's distribution (``scipy.stats``), elementwise, so a
    piece's station depends on its own draw only."""
    u = np.asarray(u, dtype=float)
    a, b = line.start, line.end
    if line.distribution == "uniform":
        y = a + u * (b - a)
    elif line.distribution == "triangular":
        y = stats.triang.ppf(u, (line.peak - a) / (b - a), loc=a, scale=b - a)
    else:
        m, s = line.peak, line.scale
        y = stats.truncnorm.ppf(u, (a - m) / s, (b - m) / s, loc=m, scale=s)
    return np.clip(y, a, b)


def size_scale(size: SizeSpec, u: np.ndarray) -> np.ndarray:
    """Size scales of pieces at their uniform draws: the quantile function of the study's
    size distribution (``scipy.stats``), elementwise, so a piece's size depends on its own
    draw only.  A lognormal is truncated to [low, high] by drawing its quantile between
    the CDF's values there.

    Parameters
    ----------
    size : SizeSpec
        The distribution.
    u : (n,) array
        Uniform draws in [0, 1), one a piece.

    Returns
    -------
    (n,) float64
        The scale each piece's lengths are multiplied by, dimensionless, in [low, high].
    """
    u = np.asarray(u, dtype=float)
    lo, hi = size.low, size.high
    if size.distribution == "uniform":
        x = lo + u * (hi - lo)
    else:
        dist = stats.lognorm(size.sigma, scale=size.median)
        c_lo, c_hi = dist.cdf(lo), dist.cdf(hi)
        x = dist.ppf(c_lo + u * (c_hi - c_lo))
    return np.clip(x, lo, hi)


def source_name(spec: StudySpec) -> str:
    """What a study's pieces are shed from, the footprint's ``source`` column: ``"point"``
    (``shed.point``), the fuselage's or lifting surface's name (``shed.surface``, or
    ``"wing"``); a wing-alone study's is ``"wing"``."""
    if spec.aircraft is None:
        return "wing"
    if spec.shed.point is not None:
        return "point"
    return spec.shed_surface_name


def shed_point(spec: StudySpec) -> np.ndarray:
    """Release point: the leading edge at ``shed.span_y`` (or at the peak of ``shed.line``;
    of the wing, or of the aircraft's surface ``shed.surface``), moved ``shed.offset`` upstream (-x); on an aircraft's
    fuselage its surface at ``shed.station_x``, ``shed.angle_deg``, moved ``shed.offset``
    out along the normal; or ``shed.point``."""
    shed = spec.shed
    if spec.aircraft is not None:
        if shed.point is not None:
            return np.array(shed.point, dtype=float)
        if _on_fuselage(spec) and shed.line is None:
            return _station_point(spec, shed.station_x)
    if shed.line is not None:
        return _station_point(spec, shed.line.peak)
    return _station_point(spec, shed.span_y)


#: Release points tested along a shed line (both ends included).
LINE_CHECK_POINTS = 33


def release_stations(spec: StudySpec) -> np.ndarray:
    """The span stations (m) whose release points
    :func:`icecore.montecarlo.runner.check_release` tests: ``span_y``, and both ends of a
    span jitter; along a shed line (of a surface or a fuselage), :data:`LINE_CHECK_POINTS`
    evenly from end to end (a line may cross a body between its ends).  Empty for a point
    or a fuselage's one station."""
    shed = spec.shed
    if shed.line is not None:
        return np.linspace(shed.line.start, shed.line.end, LINE_CHECK_POINTS)
    if spec.aircraft is not None and (shed.point is not None or _on_fuselage(spec)):
        return np.empty(0)
    if spec.sampling.span_jitter > 0:
        return np.array([shed.span_y, *spec.release_y_range])
    return np.array([shed.span_y])


def release_points(spec: StudySpec) -> np.ndarray:
    """(k, 3) m: the shed point and, with a span jitter, the release points at both ends of
    the jittered span range, or along a shed line (:func:`release_stations`): what
    :func:`icecore.montecarlo.runner.check_release` tests."""
    ys = release_stations(spec)
    if not ys.size:
        return shed_point(spec)[None, :]
    foil = None if _on_fuselage(spec) else _shed_foil(spec)
    return np.array([_station_point(spec, float(y), foil) for y in ys])


def _surface_stations(spec: StudySpec) -> np.ndarray | None:
    """The stations of the whole leading edge of the lifting surface an aircraft study's
    pieces leave, root to tip (:data:`LINE_CHECK_POINTS` of them); None for a wing alone,
    a fuselage or a given point."""
    if spec.aircraft is None or spec.shed.point is not None or _on_fuselage(spec):
        return None
    return np.linspace(0.0, spec.shed_surface[0].wing.span, LINE_CHECK_POINTS)


def release_line(spec: StudySpec) -> ReleaseLine | None:
    """The leading edge the study's pieces leave, for the fast field's release grids: the
    release points, the edge's direction at the shed station and the chord there; None
    when they leave a fuselage or a given point."""
    if spec.aircraft is not None and (spec.shed.point is not None or _on_fuselage(spec)):
        return None
    wing = spec.wing if spec.aircraft is None else spec.shed_surface[0].wing
    y = spec.shed.line.peak if spec.shed.line is not None else spec.shed.span_y
    foil = _shed_foil(spec)
    lo, hi = (-wing.span if wing.mirror else 0.0), wing.span
    d = 1e-4 * wing.span
    y0, y1 = max(y - d, lo), min(y + d, hi)
    axis = _station_point(spec, y1, foil) - _station_point(spec, y0, foil)
    chord = wing.root_chord * (1.0 - (1.0 - wing.taper) * min(abs(y) / wing.span, 1.0))
    return ReleaseLine.of(release_points(spec), axis, chord)


def field_region(spec: StudySpec) -> dict:
    """Where the study's pieces start, as :meth:`FlowSolution.fast_field` plans its grids
    around it: the release span stations of a wing (``y_range``), the release points on an
    aircraft (``release``), and the leading edge they leave (``release_line``, its release
    grids).

    On an aircraft whose pieces leave a lifting surface, the region is that surface's
    whole leading edge, root to tip, whatever the station or shed line: every study on
    the surface then reads one fast field, whose tables are filled where the pieces go
    (a new station costs only the cells its pieces reach first).  A function of the spec
    alone, so every chunk, worker and resumed run builds the same field."""
    stations = _surface_stations(spec)
    if stations is not None:
        # no release grids along the whole edge: filled where the pieces go, they pass the
        # check on aft_engine_jet() only with a millimetre lattice across the edge and a
        # spacing along it of the order of the distance to the surface (the sheet's
        # strength steps from strip to strip), and each of their points is a tree sum next
        # to the edge (about 0.2 ms): a study shed along the whole edge then fills them
        # everywhere, 4.6 times the first study's time (docs/developer/history.md).  The
        # cluster tier serves those points
        foil = _shed_foil(spec)
        points = np.array([_station_point(spec, float(s), foil) for s in stations])
        return {"release": points, "release_line": None}
    line = {"release_line": release_line(spec)}
    if spec.aircraft is None:
        return {"y_range": spec.release_y_range, **line}
    return {"release": release_points(spec), **line}


def _draws(seed: int, pieces: np.ndarray) -> np.ndarray:
    out = np.empty((len(pieces), N_DRAWS))
    for k, i in enumerate(pieces):
        rng = np.random.Generator(
            np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(int(i),)))
        )
        out[k] = rng.random(N_DRAWS)
    return out


def sample(spec: StudySpec, start: int, stop: int) -> InitialConditions:
    """Initial conditions of pieces ``start .. stop - 1`` of the study."""
    pieces = np.arange(start, stop, dtype=np.int64)
    u = _draws(spec.seed, pieces)
    s = spec.sampling
    if s.recipe == "uniform":
        angles = (2.0 * u[:, 0:3] - 1.0) * s.angle_range_deg
    else:
        # the thesis's MATLAB (R - 0.5) * randi(180), randi(180) an integer in 1..180:
        # not uniform (it piles up near 0)
        k = np.floor(u[:, 11:14] * 180.0) + 1.0
        angles = (u[:, 0:3] - 0.5) * k
    velocity = s.speed_max * u[:, 3:6]
    n = len(pieces)
    shed = spec.shed
    ys = None
    if shed.line is not None:
        ys = line_stations(shed.line, u[:, 6])  # StudySpec keeps the line on the surface
    elif s.span_jitter > 0:
        dy = (2.0 * u[:, 6] - 1.0) * s.span_jitter
        ys = shed.span_y + dy  # StudySpec keeps span_y +- span_jitter on the wing
    if ys is not None:
        foil = _shed_foil(spec) if n and not _on_fuselage(spec) else None
        position = np.array([_station_point(spec, y, foil) for y in ys]).reshape(n, 3)
        station = np.asarray(ys, dtype=float)
    else:
        position = np.repeat(shed_point(spec)[None, :], n, axis=0)
        if spec.aircraft is not None and shed.point is not None:
            station = np.zeros(n)
        elif _on_fuselage(spec):
            station = np.full(n, float(shed.station_x))
        else:
            station = np.full(n, float(shed.span_y))
    plate = spec.plate
    if s.size is not None:
        scale = size_scale(s.size, u[:, 7])
    else:
        scale = 1.0 + (2.0 * u[:, 7] - 1.0) * s.size_jitter
    a, b, c = plate.dims
    sizes = np.column_stack([a * scale, b * scale, c * scale])
    omega = (2.0 * u[:, 8:11] - 1.0) * s.spin_max
    masses = plate.mass_kg * scale**3
    return InitialConditions(
        pieces, position, velocity, angles, omega, sizes, masses, source_name(spec), station
    )
