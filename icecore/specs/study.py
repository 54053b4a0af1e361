"""A Monte-Carlo study: :class:`StudySpec` (the wing or aircraft, flow, piece, shed
point, sampling and collection plane) with its sampling (:class:`SamplingSpec`) and the
engine inlet disc (:class:`InletSpec`)."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, model_validator

from icecore.specs.aircraft import AircraftSpec
from icecore.specs.base import MAX_TRAJECTORIES, SpecError, _fail, _Spec
from icecore.specs.components import FuselageSpec, SurfaceSpec, surface_point
from icecore.specs.flow import FlowSpec
from icecore.specs.piece import PieceSpec, PlateSpec
from icecore.specs.shed import ShedLineSpec, ShedSpec
from icecore.specs.wing import WingSpec


class SizeSpec(_Spec):
    """A distribution of the pieces' size scale: every length of a piece (a plate's length,
    width and thickness; a sphere's diameter; ...) is multiplied by the piece's draw, and its
    mass by the draw cubed (same density).

    ``distribution``: ``"uniform"`` in [``low``, ``high``], or ``"lognormal"`` with
    ``median`` and ``sigma`` (of the log), truncated to [``low``, ``high``] (scipy.stats).
    Each piece's draw is the distribution's quantile at its own uniform draw, so it depends
    on the piece's own random stream only.
    """

    distribution: Literal["uniform", "lognormal"] = Field(
        "lognormal",
        description="'uniform' in [low, high] or 'lognormal' (median, sigma) truncated to [low, high]",
    )
    low: float = Field(0.5, gt=0.0, le=10.0, description="smallest size scale, dimensionless")
    high: float = Field(
        2.0, gt=0.0, le=10.0, description="largest size scale, dimensionless (> low)"
    )
    median: float = Field(
        1.0, gt=0.0, le=10.0, description="median size scale of the 'lognormal', dimensionless"
    )
    sigma: float = Field(
        0.3,
        gt=0.0,
        le=3.0,
        description="standard deviation of the log of the size scale ('lognormal'), dimensionless",
    )

    @model_validator(mode="after")
    def _check(self) -> SizeSpec:
        if not self.high > self.low:
            _fail("SizeSpec", "high", self.high, f"must be > low ({self.low})")
        if self.distribution == "lognormal" and not self.low <= self.median <= self.high:
            _fail(
                "SizeSpec",
                "median",
                self.median,
                f"must lie in [low, high] = [{self.low}, {self.high}]",
            )
        return self


class SamplingSpec(_Spec):
    """How each piece's random initial conditions are drawn (docs/physics.md, section 5).

    ``recipe``: ``"uniform"`` (each Euler angle uniform in +-``angle_range_deg``, each
    velocity component uniform in [0, ``speed_max``]) or ``"thesis"`` (the MATLAB recipe
    (R - 0.5) * randi(180) degrees).  Optional extra random inputs: ``span_jitter`` (m,
    uniform +-), ``size_jitter`` (relative, uniform +-, applied to length, width and
    thickness together), ``spin_max`` (rad/s, each body rate uniform +-).
    """

    recipe: Literal["uniform", "thesis"] = Field(
        "uniform",
        description="how the Euler angles are drawn: 'uniform' (each uniform in +-angle_range_deg) or 'thesis' (the MATLAB recipe (R - 0.5) * randi(180) degrees)",
    )
    angle_range_deg: float = Field(
        90.0,
        ge=0.0,
        le=180.0,
        description="half-range of each initial Euler angle with recipe 'uniform', degrees",
    )
    speed_max: float = Field(
        0.7,
        ge=0.0,
        le=50.0,
        description="each initial velocity component of a piece is uniform in [0, speed_max], m/s",
    )
    span_jitter: float = Field(
        0.0,
        ge=0.0,
        le=100.0,
        description="release span station uniform in span_y +- span_jitter, m (0: every piece at span_y)",
    )
    size_jitter: float = Field(
        0.0,
        ge=0.0,
        lt=1.0,
        description="relative size spread: length, width and thickness scaled together by 1 + uniform(+-size_jitter), dimensionless",
    )
    spin_max: float = Field(
        0.0,
        ge=0.0,
        le=5000.0,
        description="each initial body rate uniform in +-spin_max, rad/s",
    )
    size: SizeSpec | None = Field(
        None,
        description="a distribution of the size scale of the pieces (None: size_jitter, or every piece at the spec's size)",
    )

    @model_validator(mode="after")
    def _check_size(self) -> SamplingSpec:
        if self.size is not None and self.size_jitter > 0:
            _fail("SamplingSpec", "size_jitter", self.size_jitter, "must be 0 when size is given")
        return self


class InletSpec(_Spec):
    """An engine inlet: a disc on the collection plane, centre (y, z) and radius, m."""

    y: float = Field(
        3.0,
        description="centre of the inlet disc on the collection plane, spanwise coordinate y, m",
    )
    z: float = Field(
        0.5,
        description="centre of the inlet disc on the collection plane, vertical coordinate z, m",
    )
    radius: float = Field(
        0.5,
        gt=0,
        le=100.0,
        description="radius of the inlet disc, m",
    )


#: The default number of pieces of an aircraft study, shed along the wing's whole leading
#: edge: about 200 pieces in each tenth of the span, so that each bin of the spanwise risk
#: map (:meth:`StudyResult.risk` with ``by="station"``) reads a probability of a few per
#: cent to within about +-3 points (the 95 % Wilson interval at 4 % and 200 pieces is
#: 1.9-7.7 %), and the whole line's ingestion of under 1 % to within about half its value.
AIRCRAFT_N_TRAJECTORIES = 2000

#: The default shed line starts this fraction of the root chord outboard of where the
#: leading edge leaves the fuselage, so that every piece starts outside the body's facets.
ROOT_CLEARANCE = 0.02


def default_shed_line(aircraft: AircraftSpec, surface: str = "wing") -> ShedLineSpec | None:
    """The shed line along the whole leading edge of ``surface``, root to tip: from where
    it leaves every fuselage (plus :data:`ROOT_CLEARANCE` root chords) to its tip, in the
    surface's own span stations (m); None when the aircraft has no such surface or the
    whole edge lies inside a body.

    Parameters
    ----------
    aircraft : AircraftSpec
    surface : str
        The lifting surface's name.

    Returns
    -------
    ShedLineSpec or None
    """
    surf = next((c for c in aircraft.surfaces if c.name == surface), None)
    if surf is None:
        return None
    w = surf.wing
    fuselages = [c for c in aircraft.components if isinstance(c, FuselageSpec)]
    t_sweep, t_dih = math.tan(math.radians(w.sweep_deg)), math.tan(math.radians(w.dihedral_deg))

    def inside(y: float) -> bool:
        p = surface_point(surf, (y * t_sweep, y, y * t_dih))
        return any(f.contains(p) for f in fuselages)

    n = 2000
    root = next((w.span * k / n for k in range(n + 1) if not inside(w.span * k / n)), None)
    if root is None:
        return None
    start = math.ceil((root + ROOT_CLEARANCE * w.root_chord * (root > 0.0)) * 1000.0) / 1000.0
    if start >= w.span:
        return None
    return ShedLineSpec(start=start, end=w.span)


class StudySpec(_Spec):
    """A Monte-Carlo footprint study (the thesis's Table 3.2 case by default).

    ``aircraft``: fly the pieces past a whole aircraft (:class:`AircraftSpec`) instead of
    ``wing`` (which must then be left at its default); they are shed from the lifting
    surface ``shed.surface`` and can strike every component or be ingested by an engine
    (docs/aircraft.md, "Ice past the aircraft").

    Every field, its unit and its default is listed under Attributes (from each field's
    ``Field(description=...)``, also in ``StudySpec.model_json_schema()``).

    Examples
    --------
    >>> import icecore as ic
    >>> spec = ic.StudySpec(n_trajectories=20, seed=7, dt=1e-4)
    >>> spec.plane_x, spec.t_end
    (6.5, 1.0)
    >>> spec.replace(n_trajectories=50).n_trajectories
    50
    >>> ic.StudySpec(dt=-1.0)
    Traceback (most recent call last):
    ...
    icecore.specs.base.SpecError: StudySpec.dt = -1.0: must be > 0.0
    """

    wing: WingSpec = Field(
        WingSpec(),
        description="the wing of a wing-alone study (left at its default with aircraft)",
    )
    aircraft: AircraftSpec | None = Field(
        None,
        description="a whole aircraft to fly the pieces past instead of wing (None: the wing alone)",
    )
    flow: FlowSpec = Field(
        FlowSpec(),
        description="free stream and panel-method settings",
    )
    plate: PieceSpec = Field(
        PlateSpec(),
        description="the ice piece and its aerodynamic laws: a PlateSpec (the flat plate), ChunkSpec, RodSpec or DiscSpec",
    )
    shed: ShedSpec = Field(
        ShedSpec(),
        description="where the pieces leave the wing or aircraft",
    )
    sampling: SamplingSpec = Field(
        SamplingSpec(),
        description="how each piece's random initial conditions are drawn",
    )
    inlet: InletSpec | None = Field(
        None,
        description="an engine inlet disc on the collection plane, for the ingestion probability (None: no inlet)",
    )
    plane_x: float = Field(
        6.5,
        le=1e4,
        description="the collection plane's x, m (6.5: the thesis's; on an aircraft whose shed point lies behind it, the aftmost fan face unless given)",
    )
    n_trajectories: int = Field(
        500,
        ge=1,
        le=MAX_TRAJECTORIES,
        description="number of pieces (trajectories) simulated, dimensionless count",
    )
    seed: int = Field(
        1,
        ge=0,
        lt=2**63,
        description="seed of the random draws; piece i's draws depend on (seed, i) only, so results do not depend on threads, chunks or workers",
    )
    dt: float = Field(
        2e-4,
        gt=0,
        le=0.01,
        description="integration time step, s",
    )
    t_end: float = Field(
        1.0,
        gt=0,
        le=100.0,
        description="longest flight time of a piece, s (a piece still flying then is 'timeout')",
    )
    contact_distance: float = Field(
        0.002,
        ge=0.0,
        le=1.0,
        description="a piece strikes the surface when its centroid comes within this distance of it, m",
    )
    velocity_model: Literal["fast", "exact"] = Field(
        "fast",
        description="the flow velocity along the trajectories: 'fast' (tabulated field, interpolated) or 'exact' (the panel sums at every step)",
    )

    @model_validator(mode="after")
    def _check(self) -> StudySpec:
        if self.aircraft is not None:
            return self._check_aircraft()
        for name in ("surface", "station_x", "angle_deg", "point"):
            value = getattr(self.shed, name)
            if value is not None:
                _fail(
                    "StudySpec",
                    f"shed.{name}",
                    value,
                    "places pieces on an aircraft: set StudySpec.aircraft (a wing-alone study sheds from its wing)",
                )
        w = self.wing
        stations = self._check_stations(w.span, "the wing")
        x_shed = max(y * math.tan(math.radians(w.sweep_deg)) for y in stations) - self.shed.offset
        return self._check_plane_and_steps(x_shed)

    def _check_stations(self, span: float, where: str) -> tuple[float, ...]:
        """The span stations (m) that bound a release along a lifting surface of ``span``
        (``where`` names it): ``span_y``, the ends of ``span_y +- span_jitter`` or of
        ``shed.line``, each checked to lie on the surface."""
        shed, jit = self.shed, self.sampling.span_jitter
        line = shed.line
        if line is not None:
            if jit:
                _fail(
                    "StudySpec",
                    "sampling.span_jitter",
                    jit,
                    "must be 0 with shed.line (the line's distribution places the pieces along the span)",
                )
            if line.end > span:
                _fail(
                    "StudySpec",
                    "shed.line.end",
                    line.end,
                    f"must keep the shed line on {where}: 0 <= start < end <= span ({span})",
                )
            return (line.start, line.end)
        if shed.span_y > span:
            _fail(
                "StudySpec",
                "shed.span_y",
                shed.span_y,
                f"must be within {where}: 0 <= span_y <= span ({span})",
            )
        if jit and not (0.0 <= shed.span_y - jit and shed.span_y + jit <= span):
            _fail(
                "StudySpec",
                "sampling.span_jitter",
                jit,
                f"must keep span_y +- span_jitter within {where} [0, {span}] (span_y = {shed.span_y})",
            )
        return (shed.span_y - jit, shed.span_y + jit) if jit else (shed.span_y,)

    def _fan_faces_x(self) -> list[float]:
        """x (m) of the fan faces of the aircraft's engines (none for a wing)."""
        return (
            [n.position[0] + n.fan_depth for n in self.aircraft.nacelles] if self.aircraft else []
        )

    def _engine_plane_hint(self) -> str:
        """On an aircraft with engines, where their fan faces are (the usual plane)."""
        fans = self._fan_faces_x()
        return f"; the aircraft's aftmost fan face is at x = {max(fans):.4g} m" if fans else ""

    def _check_plane_and_steps(self, x_shed: float) -> StudySpec:
        """The collection plane downstream of the shed point (x_shed, m), and a bounded
        number of steps: common to wing and aircraft studies.

        On an aircraft whose shed point lies behind the wing's default plane (x = 6.5 m,
        ``aft_engine_jet``'s wing root is at 7.8 m), a plane left at its default moves to
        the aftmost fan face, the engines' own plane, when that is downstream of the shed
        point; a plane the user gave is never moved."""
        fans = self._fan_faces_x()
        if (
            "plane_x" not in self.model_fields_set
            and self.plane_x <= x_shed
            and fans
            and max(fans) > x_shed
        ):
            object.__setattr__(self, "plane_x", float(max(fans)))
            self.model_fields_set.add("plane_x")
        if self.plane_x <= x_shed:
            along = ""
            if self.shed.line is not None:
                along = " and every point of the shed line"
            elif self.sampling.span_jitter:
                along = " and both ends of the span jitter"
            _fail(
                "StudySpec",
                "plane_x",
                self.plane_x,
                f"must be downstream of the shed point{along} (x > {x_shed:.4g} m)"
                + self._engine_plane_hint(),
            )
        if self.t_end / self.dt > 5e6:
            _fail(
                "StudySpec", "dt", self.dt, f"t_end/dt must be <= 5e6 steps (t_end = {self.t_end})"
            )
        return self

    def _check_aircraft(self) -> StudySpec:
        # the defaults of an aircraft study: the wing's whole leading edge, and enough
        # pieces to read its spanwise risk map (AIRCRAFT_N_TRAJECTORIES)
        given = self.model_fields_set
        if "shed" not in given and not self.sampling.span_jitter:
            line = default_shed_line(self.aircraft)
            if line is not None:
                object.__setattr__(self, "shed", ShedSpec(line=line))
        if "n_trajectories" not in given:
            object.__setattr__(self, "n_trajectories", AIRCRAFT_N_TRAJECTORIES)
        if self.wing != WingSpec():
            _fail(
                "StudySpec",
                "wing",
                "(set)",
                "give the wing or an aircraft, not both: the aircraft's surfaces are its wings",
            )
        shed = self.shed
        if shed.point is not None:
            if any(abs(v) > 1000.0 for v in shed.point):
                _fail(
                    "StudySpec",
                    "shed.point",
                    shed.point,
                    "each coordinate must lie within +-1000 m",
                )
            if self.sampling.span_jitter:
                _fail(
                    "StudySpec",
                    "sampling.span_jitter",
                    self.sampling.span_jitter,
                    "must be 0 when shedding from a point (a station along a lifting surface only)",
                )
            self._no_line("a point")
            x_shed = shed.point[0]
        elif isinstance(self.shed_component, FuselageSpec):
            fus = self.shed_component
            if shed.line is not None:
                return self._check_fuselage_line(fus)
            if shed.station_x is None or shed.station_x >= fus.length:
                _fail(
                    "StudySpec",
                    "shed.station_x",
                    shed.station_x,
                    f"must be set within the fuselage {fus.name!r}: 0 < station_x < length ({fus.length})",
                )
            if self.sampling.span_jitter:
                _fail(
                    "StudySpec",
                    "sampling.span_jitter",
                    self.sampling.span_jitter,
                    "must be 0 when shedding from a fuselage (a station along a lifting surface only)",
                )
            x_shed = fus.position[0] + shed.station_x - shed.offset
        else:
            for name in ("station_x", "angle_deg"):
                if getattr(shed, name) is not None:
                    _fail(
                        "StudySpec",
                        f"shed.{name}",
                        getattr(shed, name),
                        f"places pieces on a fuselage; {self.shed_surface_name!r} is a lifting surface (use span_y)",
                    )
            x_shed = self._surface_x_shed()
        return self._check_plane_and_steps(x_shed)

    def _no_line(self, what: str) -> None:
        if self.shed.line is not None:
            _fail(
                "StudySpec",
                "shed.line",
                "(set)",
                f"must be unset when shedding from {what}: a shed line runs along a lifting surface's leading edge or a fuselage",
            )

    def _check_fuselage_line(self, fus: FuselageSpec) -> StudySpec:
        """A shed line along a fuselage: stations behind its nose tip at ``angle_deg``."""
        line = self.shed.line
        if self.shed.station_x is not None:
            _fail(
                "StudySpec",
                "shed.station_x",
                self.shed.station_x,
                "must be unset with a shed line: the line gives the stations",
            )
        if self.sampling.span_jitter:
            _fail(
                "StudySpec",
                "sampling.span_jitter",
                self.sampling.span_jitter,
                "must be 0 with a shed line (the line is the spread)",
            )
        if not (0.0 < line.start and line.end < fus.length):
            _fail(
                "StudySpec",
                "shed.line",
                f"{line.start}..{line.end}",
                f"must keep the shed line on the fuselage {fus.name!r}: 0 < start < end < length ({fus.length})",
            )
        return self._check_plane_and_steps(fus.position[0] + line.end - self.shed.offset)

    def _surface_x_shed(self) -> float:
        """The most downstream x (m) of the release points along the lifting surface."""
        surf, _ = self.shed_surface
        w = surf.wing
        stations = self._check_stations(w.span, f"the surface {self.shed_surface_name!r}")
        # the leading edge without the section's twist: enough to place the plane (x does
        # not depend on the half of a mirrored surface)
        xs = [
            surface_point(
                surf,
                (
                    y * math.tan(math.radians(w.sweep_deg)),
                    y,
                    y * math.tan(math.radians(w.dihedral_deg)),
                ),
            )[0]
            for y in stations
        ]
        return max(xs) - self.shed.offset

    @property
    def shed_surface_name(self) -> str:
        """The name of the lifting surface pieces are shed from (``shed.surface`` or
        ``"wing"``); meaningful with an aircraft only."""
        return self.shed.surface or "wing"

    @property
    def shed_component(self):
        """With an aircraft and no ``shed.point``: the component pieces leave, a
        :class:`SurfaceSpec` or a :class:`FuselageSpec` (:class:`SpecError` naming
        ``shed.surface`` for any other name)."""
        ac = self.aircraft
        name = self.shed_surface_name
        if ac is not None:
            for c in ac.components:
                if isinstance(c, FuselageSpec) and c.name == name:
                    return c
        return self.shed_surface[0]

    @property
    def shed_surface(self) -> tuple[SurfaceSpec, bool]:
        """With an aircraft: the :class:`SurfaceSpec` pieces are shed from and whether it is
        the mirror image (``name_l``: the image of a ``mirror`` surface, or the port half,
        y < 0 in its own frame, of a surface whose ``wing.mirror`` is set).  Raises :class:`SpecError`
        naming ``shed.surface`` when the aircraft has no such lifting surface."""
        ac = self.aircraft
        name = self.shed_surface_name
        if ac is None:
            raise SpecError("StudySpec.aircraft is None: a wing-alone study sheds from `wing`")
        for c in ac.surfaces:
            if name == c.name or (c.mirror and name == f"{c.name}_r"):
                return c, False
            if (c.mirror or c.wing.mirror) and name == f"{c.name}_l":
                return c, True
        names = []
        for c in ac.surfaces:
            if c.mirror:
                names += [f"{c.name}_r", f"{c.name}_l"]
            else:
                names += [c.name, f"{c.name}_l"] if c.wing.mirror else [c.name]
        names += [c.name for c in ac.components if isinstance(c, FuselageSpec)]
        raise SpecError(
            f"StudySpec.shed.surface = {name!r}: must name a lifting surface or a fuselage of the aircraft, one of {names}"
        )

    @property
    def release_y_range(self) -> tuple[float, float]:
        """Span stations (m) pieces are released from: ``span_y`` +- ``span_jitter``, or the
        ends of ``shed.line``."""
        line = self.shed.line
        if line is not None:
            return (line.start, line.end)
        jit = self.sampling.span_jitter
        return (self.shed.span_y - jit, self.shed.span_y + jit)
