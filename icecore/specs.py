"""Validated input models (pydantic v2), their units and bounds, and TOML load/save.

Every spec validates on construction.  A bad value raises :class:`SpecError` (a
``ValueError``) whose message names the model, the field, the value given and the allowed
range, e.g. ``WingSpec.span = -1.0: must be > 0 m``.  Kernels never see invalid input.

Units are SI; angles are degrees at this surface (names end in ``_deg``).
"""

from __future__ import annotations

import math
import tomllib
import warnings
from pathlib import Path
from typing import Annotated, Any, Literal

import tomli_w
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from icecore import _hooks

__all__ = [
    "SpecError",
    "WingSpec",
    "FlowSpec",
    "PlateSpec",
    "ShedSpec",
    "ShedLineSpec",
    "SamplingSpec",
    "InletSpec",
    "StudySpec",
    "SurfaceSpec",
    "FuselageSpec",
    "NacelleSpec",
    "ReferenceSpec",
    "AircraftSpec",
    "load_toml",
    "loads_toml",
    "dumps_toml",
    "save_toml",
]

MAX_TRAJECTORIES = 10_000_000
#: What the iterative solver handles (bench/bench_solver.py); the dense limit is
#: icecore.flow.linear.MAX_DENSE (FlowSpec.solver = "auto").
MAX_PANELS = 40_000
#: Above this Mach number the linearised compressibility rule warns (FlowSpec.mach).
MACH_LINEAR_LIMIT = 0.7


class SpecError(ValueError):
    """A spec field is out of range; the message names the field and the allowed range."""


def _describe(err: dict[str, Any]) -> str:
    ctx = err.get("ctx") or {}
    kind = err.get("type", "")
    bounds = {
        "greater_than": "must be > {gt}",
        "greater_than_equal": "must be >= {ge}",
        "less_than": "must be < {lt}",
        "less_than_equal": "must be <= {le}",
    }
    if kind in bounds:
        return bounds[kind].format(**ctx)
    if kind == "literal_error":
        return f"must be one of {ctx.get('expected')}"
    if kind == "extra_forbidden":
        return "is not a known field"
    if kind == "finite_number":
        return "must be a finite number"
    msg = err.get("msg", "is invalid")
    return msg[0].lower() + msg[1:] if msg else "is invalid"


class _Spec(BaseModel):
    """Frozen pydantic model that reports errors as :class:`SpecError`."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    def __init__(self, /, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            lines = []
            for err in exc.errors():
                if err.get("type") == "value_error" and "error" in (err.get("ctx") or {}):
                    lines.append(str(err["ctx"]["error"]))
                    continue
                loc = ".".join(str(p) for p in err.get("loc", ())) or "(model)"
                value = err.get("input")
                shown = "" if isinstance(value, dict) else f" = {value!r}"
                lines.append(f"{type(self).__name__}.{loc}{shown}: {_describe(err)}")
            raise SpecError("; ".join(lines)) from None

    def replace(self, **changes: Any):
        """A copy with some fields changed (validated again)."""
        data = self.model_dump()
        data.update(changes)
        return type(self)(**data)

    # notebook display: renderers that icecore.display registers in icecore._hooks (it sits
    # above the specs, which never import it); __repr__ stays pydantic's
    def _repr_pretty_(self, p, cycle: bool) -> None:
        p.text(repr(self) if cycle else _hooks.render("spec_text", self, repr))

    def _repr_html_(self) -> str | None:
        return _hooks.render("spec_html", self, lambda _: None)


#: The thesis's Table 3.2 panelling (section 3.2), see :meth:`WingSpec.thesis_mesh`.
THESIS_MESH = {"n_chord": 18, "n_span": 5, "chord_spacing": "cosine", "span_spacing": "uniform"}


def _fail(model: str, field: str, value: Any, rule: str) -> None:
    raise ValueError(f"{model}.{field} = {value!r}: {rule}")


class WingSpec(_Spec):
    """A straight-tapered wing built from one airfoil section.

    Parameters
    ----------
    airfoil : str
        ``"NACAxxxx"`` (4-digit), ``"NACA230xx"`` (5-digit) or a path to a Selig/Lednicer
        ``.dat`` file.
    coordinates : list of (x, z), optional
        Airfoil coordinates given inline (an uploaded file, already parsed); they take
        precedence over ``airfoil`` and are kept so the spec round-trips through TOML.
    span : float
        Length of the modelled surface along y, root to tip, m.  With ``mirror`` the
        full wing spans ``2 * span``.
    root_chord : float
        Chord at y = 0, m.
    taper : float
        Tip chord / root chord.
    sweep_deg : float
        Sweep of the leading-edge line, degrees (positive: tip aft).
    dihedral_deg : float
        Dihedral, degrees (positive: tip up).  Sections stay parallel to the x-z plane.
    twist_deg : float
        Geometric twist at the tip (linear from 0 at the root), degrees, positive nose-up,
        about the local quarter chord.
    n_chord : int
        Panels around the whole section (upper + lower), even.
    n_span : int
        Panels from root to tip of the modelled surface.
    chord_spacing, span_spacing : str
        Node distribution around the section (``"nose"``: dense at the leading edge,
        see :func:`icecore.geometry.airfoil.stations`) and along the span.

    The default mesh, 112 x 6 with ``"nose"`` spacing, is the converged one (README,
    "Near-leading-edge flow"): the pieces start 1 cm ahead of a 1.6 cm nose, and there
    the field is within 1 % U of the converged panel solution.  The thesis's own 18 x 5
    cosine mesh is :meth:`thesis_mesh`, kept for reproduction and for quick looks.
    """

    airfoil: str = "NACA0012"
    coordinates: list[tuple[float, float]] | None = None
    span: float = Field(5.0, gt=0, le=1000.0)
    root_chord: float = Field(1.0, gt=0, le=100.0)
    taper: float = Field(1.0, gt=0, le=2.0)
    sweep_deg: float = Field(0.0, gt=-80.0, lt=80.0)
    dihedral_deg: float = Field(0.0, ge=-45.0, le=45.0)
    twist_deg: float = Field(0.0, ge=-20.0, le=20.0)
    n_chord: int = Field(112, ge=4, le=400)
    n_span: int = Field(6, ge=1, le=200)
    chord_spacing: Literal["cosine", "nose", "uniform"] = "nose"
    span_spacing: Literal["uniform", "cosine"] = "uniform"
    close_tips: bool = True
    mirror: bool = False

    @model_validator(mode="after")
    def _check(self) -> WingSpec:
        if self.n_chord % 2:
            _fail("WingSpec", "n_chord", self.n_chord, "must be even (upper + lower surface)")
        n_panels = self.n_chord * self.n_span * (2 if self.mirror else 1) + (
            2 * self.n_chord if self.close_tips else 0
        )
        if n_panels > MAX_PANELS:
            _fail(
                "WingSpec",
                "n_chord x n_span",
                f"{self.n_chord} x {self.n_span}{' x 2 (mirror)' if self.mirror else ''}",
                f"gives {n_panels} panels; the limit is {MAX_PANELS}",
            )
        if self.coordinates is not None and len(self.coordinates) < 10:
            _fail("WingSpec", "coordinates", f"{len(self.coordinates)} points", "need >= 10 points")
        return self

    @classmethod
    def thesis_mesh(cls, **fields: Any) -> WingSpec:
        """The thesis's Table 3.2 panelling (18 x 5, cosine chordwise): coarse, not
        converged next to the leading edge; other fields as given."""
        return cls(**{**THESIS_MESH, **fields})

    @property
    def tip_chord(self) -> float:
        return self.root_chord * self.taper

    @property
    def area(self) -> float:
        """Planform area of the whole wing (both halves with ``mirror``), m²."""
        half = 0.5 * (self.root_chord + self.tip_chord) * self.span
        return 2.0 * half if self.mirror else half

    @property
    def full_span(self) -> float:
        return 2.0 * self.span if self.mirror else self.span

    @property
    def mean_chord(self) -> float:
        return self.area / self.full_span


class FlowSpec(_Spec):
    """Free stream and panel-method settings.

    The free stream is ``speed * (cos aoa, 0, sin aoa)``; gravity is ``-z``.
    ``wake_length`` is in spans of the modelled surface.  ``far_factor``: beyond this many
    panel sizes a panel acts as a point source and doublet (0 disables the switch).
    ``core_ratio``: the regularisation core of the field-velocity kernel, as a fraction of
    each panel's size (bounded velocity near edges and vertices; 0 gives the bare kernel).
    ``solver``: the linear solve, ``"direct"`` (dense LU), ``"iterative"`` (GMRES with a
    matrix-free operator, :mod:`icecore.flow.linear`) or ``"auto"`` (direct up to
    ``icecore.flow.linear.MAX_DENSE`` panels); ``solver_tol``: GMRES's relative residual.

    ``mach``: the free-stream Mach number, 0 <= mach < 1 (default 0: incompressible, the
    thesis's flow, which ``icecore reproduce`` and the default footprints keep; M = 0 takes
    the incompressible code path unchanged).  Above 0 the flow is the linearised
    compressible one of the Prandtl-Glauert / Gothert transformation
    (:mod:`icecore.flow.compressibility`, ``docs/compressibility.md``).  The linear rule
    holds while the flow stays subcritical; it loses accuracy towards transonic flow, so a
    Mach number above :data:`MACH_LINEAR_LIMIT` (0.7) warns, and ``solve_flow`` warns when
    the lowest Cp passes the critical Cp*.  :meth:`at_altitude` sets density and Mach from
    the ISA.
    ``cp_rule``: the pressure coefficient at M > 0: ``"prandtl_glauert"`` (Gothert's form
    Cp_i / beta² of the stretched body), ``"karman_tsien"`` or ``"laitone"`` (the rules
    applied to the same body's incompressible Cp); the velocity field is the same for all.
    """

    speed: float = Field(113.0, gt=0, le=400.0)
    aoa_deg: float = Field(5.0, ge=-30.0, le=30.0)
    density: float = Field(0.77, ge=0.0, le=2.0)
    gravity: float = Field(9.671, ge=0.0, le=30.0)
    wake_length: float = Field(30.0, ge=1.0, le=1000.0)
    wake_direction: Literal["chord", "freestream"] = "chord"
    far_factor: float = Field(10.0, ge=0.0, le=1000.0)
    core_ratio: float = Field(0.1, ge=0.0, le=1.0)
    solver: Literal["auto", "direct", "iterative"] = "auto"
    solver_tol: float = Field(1e-10, gt=0.0, le=1e-3)
    mach: float = 0.0
    cp_rule: Literal["prandtl_glauert", "karman_tsien", "laitone"] = "prandtl_glauert"

    @field_validator("mach")
    @classmethod
    def _check_mach(cls, v: float) -> float:
        if not (0.0 <= v < 1.0):
            raise ValueError(
                f"FlowSpec.mach = {v!r}: must be in [0, 1) (subsonic; the linearised "
                f"compressibility rule holds below about {MACH_LINEAR_LIMIT})"
            )
        if v > MACH_LINEAR_LIMIT:
            warnings.warn(
                f"FlowSpec.mach = {v!r}: above {MACH_LINEAR_LIMIT} the linearised "
                "(Prandtl-Glauert / Gothert) compressibility rule loses accuracy: the flow "
                "near the body is transonic",
                stacklevel=2,
            )
        return v

    @classmethod
    def at_altitude(cls, altitude_m: float, speed: float, **fields: Any) -> FlowSpec:
        """The flow at ``speed`` (m/s) at a geometric altitude (m) of the ICAO standard
        atmosphere (``ambiance``): density and Mach number (speed over the ISA speed of
        sound) set from it, other fields as given (gravity stays the default unless
        given).  The thesis's 113 m/s at 0.77 kg/m³ is about 4,580 m, M = 0.35."""
        from ambiance import Atmosphere

        if not (isinstance(altitude_m, (int, float)) and -5000.0 <= altitude_m <= 80000.0):
            raise SpecError(
                f"FlowSpec.at_altitude altitude_m = {altitude_m!r}: must be in "
                "[-5000, 80000] m (the ISA's range)"
            )
        atm = Atmosphere(float(altitude_m))
        a = float(atm.speed_of_sound[0])
        return cls(
            **{
                "speed": speed,
                "density": float(atm.density[0]),
                "mach": float(speed) / a,
                **fields,
            }
        )

    @property
    def beta(self) -> float:
        """The Prandtl-Glauert factor sqrt(1 - mach²)."""
        return math.sqrt(1.0 - self.mach * self.mach)

    @property
    def freestream(self) -> tuple[float, float, float]:
        a = math.radians(self.aoa_deg)
        return (self.speed * math.cos(a), 0.0, self.speed * math.sin(a))


class PlateSpec(_Spec):
    """A homogeneous rectangular flat ice plate.

    ``length`` (body x) >= ``width`` (body y) > ``thickness`` (body z, the normal), m.
    Give ``mass`` (kg) or ``density`` (kg/m³), not both; the default is the thesis's
    Table 3.2 plate (0.2122 x 0.1061 x 0.002 m, 7.6 g).

    Aerodynamic model (PHYSICS.md section 3):

    ``cn_law``: ``"lindenburg"`` (default, aspect-ratio dependent large-angle model),
    ``"sin"`` (C_N = ``cn90`` sin alpha) or ``"table"`` (C_N(alpha, beta) from
    ``cn_table``, a CSV text with a header row of beta in degrees and a first column of
    alpha in degrees).
    ``cp_law``: ``"linear"`` (quarter chord at alpha = 0 to the centroid at 90 deg).
    ``cp_offset``: the centre of pressure's offset from the centroid at alpha = 0, as a
    fraction of the wind chord (0.25: the quarter chord of eq. 2.44); the law scales with it.
    ``cn_scale``: a factor on C_N of every law (1: the law as published), for sensitivity
    studies and calibration of the thesis's unpublished correlation.
    ``moment_law``: ``"linear"`` (F_DM(x) = ``k_dm`` (1 - x), autorotation at x = 1),
    ``"damping"`` (F_DM(x) = -``k_damp`` x) or ``"none"``.
    """

    length: float = Field(0.2122, gt=0, le=5.0)
    width: float = Field(0.1061, gt=0, le=5.0)
    thickness: float = Field(0.002, gt=0, le=1.0)
    mass: float | None = Field(None, gt=0, le=1000.0)
    density: float | None = Field(None, gt=0, le=20000.0)
    cn_law: Literal["lindenburg", "sin", "table"] = "lindenburg"
    cn90: float = Field(1.18, gt=0, le=3.0)
    cn_table: str | None = None
    cp_law: Literal["linear"] = "linear"
    cp_offset: float = Field(0.25, ge=0.0, le=0.5)
    cn_scale: float = Field(1.0, gt=0, le=5.0)
    moment_law: Literal["linear", "damping", "none"] = "linear"
    k_dm: float = Field(0.1, ge=0.0, le=10.0)
    k_damp: float = Field(0.1, ge=0.0, le=10.0)

    @model_validator(mode="after")
    def _check(self) -> PlateSpec:
        if self.width > self.length:
            _fail("PlateSpec", "width", self.width, f"must be <= length ({self.length})")
        if self.thickness > self.width:
            _fail("PlateSpec", "thickness", self.thickness, f"must be <= width ({self.width})")
        if self.mass is not None and self.density is not None:
            _fail("PlateSpec", "density", self.density, "give mass or density, not both")
        if self.cn_law == "table" and not self.cn_table:
            _fail("PlateSpec", "cn_table", self.cn_table, "required when cn_law = 'table'")
        return self

    @property
    def volume(self) -> float:
        return self.length * self.width * self.thickness

    @property
    def mass_kg(self) -> float:
        if self.mass is not None:
            return self.mass
        if self.density is not None:
            return self.density * self.volume
        return 0.0076

    @property
    def inertia(self) -> tuple[float, float, float]:
        """Principal inertias (I_x, I_y, I_z) about the centroid, kg m²."""
        m, L, w, e = self.mass_kg, self.length, self.width, self.thickness
        return (m * (w * w + e * e) / 12.0, m * (L * L + e * e) / 12.0, m * (L * L + w * w) / 12.0)


#: The distributions a shed line draws its span stations from (:class:`ShedLineSpec`).
SPAN_DISTRIBUTIONS = ("uniform", "normal", "triangular")


class ShedLineSpec(_Spec):
    """A shed line along a lifting surface's leading edge: the span stations from ``start``
    to ``end`` (m, in the surface's own frame, root to tip, as ``ShedSpec.span_y``), with
    a distribution of the pieces along it; or along a fuselage, its stations behind the
    nose tip (as ``ShedSpec.station_x``) at ``ShedSpec.angle_deg`` round the section.

    ``distribution``:

    * ``"uniform"``: every station in [start, end] equally likely;
    * ``"normal"``: a normal of mean ``mode`` and standard deviation ``sd``, truncated to
      [start, end] (``scipy.stats.truncnorm``);
    * ``"triangular"``: a triangle from ``start`` to ``end`` with its peak at ``mode``
      (``scipy.stats.triang``).

    ``mode`` (m) defaults to the middle of the line, ``sd`` (m) to a quarter of its length.
    Piece i's station is the distribution's quantile at piece i's own uniform draw (the one
    ``SamplingSpec.span_jitter`` uses), so it is the same for any thread count, chunk size
    or number of Dask workers.
    """

    start: float = Field(ge=0.0, le=1000.0)
    end: float = Field(ge=0.0, le=1000.0)
    distribution: Literal["uniform", "normal", "triangular"] = "uniform"
    mode: float | None = Field(None, ge=0.0, le=1000.0)
    sd: float | None = Field(None, gt=0.0, le=1000.0)

    @model_validator(mode="after")
    def _check(self) -> ShedLineSpec:
        if not self.end > self.start:
            _fail("ShedLineSpec", "end", self.end, f"must be > start ({self.start})")
        if self.mode is not None:
            if self.distribution == "uniform":
                _fail(
                    "ShedLineSpec",
                    "mode",
                    self.mode,
                    "is not used by a uniform distribution: leave it unset",
                )
            if not self.start <= self.mode <= self.end:
                _fail(
                    "ShedLineSpec",
                    "mode",
                    self.mode,
                    f"must lie on the line: {self.start} <= mode <= {self.end}",
                )
        if self.sd is not None and self.distribution != "normal":
            _fail(
                "ShedLineSpec",
                "sd",
                self.sd,
                f"is the normal distribution's only, not {self.distribution!r}: leave it unset",
            )
        return self

    @property
    def peak(self) -> float:
        """The distribution's mode (m): ``mode`` or the middle of the line."""
        return 0.5 * (self.start + self.end) if self.mode is None else self.mode

    @property
    def scale(self) -> float:
        """The normal distribution's standard deviation (m): ``sd`` or a quarter of the
        line's length."""
        return 0.25 * (self.end - self.start) if self.sd is None else self.sd


class ShedSpec(_Spec):
    """Where pieces leave the wing: the leading edge at span station ``span_y`` (m from the
    root), moved ``offset`` (m) upstream along -x.

    On an aircraft (:attr:`StudySpec.aircraft`):

    * ``surface`` names a lifting surface (a :class:`SurfaceSpec`'s name; ``name_l`` for
      the image of a mirrored one) and ``span_y`` is measured in that surface's own
      frame, root to tip; ``None`` (default) is the surface named ``"wing"``.  The offset
      is along the aircraft's -x.
    * or ``surface`` names a fuselage (the nose, the windshield): the pieces leave its
      surface ``station_x`` m behind the nose tip, at ``angle_deg`` round the section (0
      on top, 90 on the starboard side, 180 underneath, -90 port; default 0), moved
      ``offset`` out along the surface's normal; ``span_y`` is not used.
    * or ``point`` (m, aircraft frame): every piece leaves this point (``surface``,
      ``span_y`` and ``offset`` are not used).

    ``line`` (a :class:`ShedLineSpec`): a shed line along the leading edge of the wing or
    of the lifting surface ``surface`` instead of the one station ``span_y`` (which is then
    not used): each piece draws its span station from the line's distribution.  On a
    fuselage the line runs along its surface at ``angle_deg``, its stations measured
    behind the nose tip as ``station_x`` (which is then unset): the nose's top, a side or
    its underside, a windshield.

    A wing-alone study has no surface to name and no point.
    """

    span_y: float = Field(3.0, ge=0.0)
    offset: float = Field(0.01, ge=0.0, le=10.0)
    surface: str | None = Field(None, pattern=r"^[A-Za-z][A-Za-z0-9_]{0,39}$")
    station_x: float | None = Field(None, gt=0.0, le=1000.0)
    angle_deg: float | None = Field(None, ge=-180.0, le=180.0)
    point: tuple[float, float, float] | None = None
    line: ShedLineSpec | None = None


class SamplingSpec(_Spec):
    """How each piece's random initial conditions are drawn (PHYSICS.md section 5).

    ``recipe``: ``"uniform"`` (each Euler angle uniform in +-``angle_range_deg``, each
    velocity component uniform in [0, ``speed_max``]) or ``"thesis"`` (the MATLAB recipe
    (R - 0.5) * randi(180) degrees).  Optional extra random inputs: ``span_jitter`` (m,
    uniform +-), ``size_jitter`` (relative, uniform +-, applied to length, width and
    thickness together), ``spin_max`` (rad/s, each body rate uniform +-).
    """

    recipe: Literal["uniform", "thesis"] = "uniform"
    angle_range_deg: float = Field(90.0, ge=0.0, le=180.0)
    speed_max: float = Field(0.7, ge=0.0, le=50.0)
    span_jitter: float = Field(0.0, ge=0.0, le=100.0)
    size_jitter: float = Field(0.0, ge=0.0, lt=1.0)
    spin_max: float = Field(0.0, ge=0.0, le=5000.0)


class InletSpec(_Spec):
    """An engine inlet: a disc on the collection plane, centre (y, z) and radius, m."""

    y: float = 3.0
    z: float = 0.5
    radius: float = Field(0.5, gt=0, le=100.0)


class StudySpec(_Spec):
    """A Monte-Carlo footprint study (the thesis's Table 3.2 case by default).

    ``aircraft``: fly the pieces past a whole aircraft (:class:`AircraftSpec`) instead of
    ``wing`` (which must then be left at its default); they are shed from the lifting
    surface ``shed.surface`` and can strike every component or be ingested by an engine
    (docs/aircraft.md, "Ice past the aircraft").
    """

    wing: WingSpec = WingSpec()
    aircraft: AircraftSpec | None = None
    flow: FlowSpec = FlowSpec()
    plate: PlateSpec = PlateSpec()
    shed: ShedSpec = ShedSpec()
    sampling: SamplingSpec = SamplingSpec()
    inlet: InletSpec | None = None
    #: the collection plane, m (6.5: the thesis's; on an aircraft whose shed point lies
    #: behind it, the aftmost fan face unless given)
    plane_x: float = Field(6.5, le=1e4)
    n_trajectories: int = Field(500, ge=1, le=MAX_TRAJECTORIES)
    seed: int = Field(1, ge=0, lt=2**63)
    dt: float = Field(2e-4, gt=0, le=0.01)
    t_end: float = Field(1.0, gt=0, le=100.0)
    contact_distance: float = Field(0.002, ge=0.0, le=1.0)
    velocity_model: Literal["fast", "exact"] = "fast"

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


def _drop_none(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _drop_none(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, (list, tuple)):
        return [_drop_none(v) for v in obj]
    return obj


def save_toml(spec: _Spec, path: str | Path) -> None:
    """Write a spec as TOML (floats written with full precision: it round-trips exactly)."""
    from icecore.store import atomic_write_bytes

    atomic_write_bytes(Path(path), dumps_toml(spec).encode())


def dumps_toml(spec: _Spec) -> str:
    return tomli_w.dumps({type(spec).__name__: _drop_none(spec.model_dump())})


MAX_TOML_BYTES = 1_000_000


def loads_toml(text: str, kind: type[_Spec] | None = None) -> _Spec:
    """Parse TOML text made by :func:`save_toml` (or written by hand) into a spec."""
    if not isinstance(text, str):
        raise SpecError(f"TOML must be text (str), not {type(text).__name__}")
    if len(text) > MAX_TOML_BYTES:
        raise SpecError(f"TOML text is {len(text)} bytes: the limit is {MAX_TOML_BYTES}")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"not valid TOML: {exc}") from None
    except RecursionError:
        raise SpecError("not valid TOML for a spec: nested too deeply") from None
    kinds = {
        k.__name__: k
        for k in (
            WingSpec,
            FlowSpec,
            PlateSpec,
            ShedSpec,
            ShedLineSpec,
            SamplingSpec,
            InletSpec,
            StudySpec,
            SurfaceSpec,
            FuselageSpec,
            NacelleSpec,
            AircraftSpec,
        )
    }
    if kind is None:
        names = [k for k in data if k in kinds]
        if len(names) != 1:
            raise SpecError(
                f"TOML must hold exactly one table named one of {sorted(kinds)}; found {sorted(data)}"
            )
        kind = kinds[names[0]]
        body = data[names[0]]
    else:
        body = data.get(kind.__name__, data)
    if not isinstance(body, dict):
        raise SpecError(f"TOML table {kind.__name__} must be a table")
    return kind(**body)


def load_toml(path: str | Path, kind: type[_Spec] | None = None) -> _Spec:
    p = Path(path)
    if p.stat().st_size > MAX_TOML_BYTES:
        raise SpecError(f"{p}: {p.stat().st_size} bytes, the limit is {MAX_TOML_BYTES}")
    return loads_toml(p.read_text(encoding="utf-8", errors="strict"), kind)


# --------------------------------------------------------------------------- the aircraft
# Components of a whole aircraft (issue "The whole aircraft in one flow").  Frame as for the
# wing: x downstream, y to starboard, z up, origin at a stated reference point (the preset's
# docstring says which).  Every component is a closed body; they are united into one
# watertight surface by :func:`icecore.geometry.aircraft.aircraft_mesh`.

Vec3 = tuple[float, float, float]
_NAME = r"^[A-Za-z][A-Za-z0-9_]{0,39}$"


def _check_position(model: str, value: Vec3) -> None:
    if any(abs(v) > 1000.0 for v in value):
        _fail(model, "position", value, "each coordinate must lie within +-1000 m")


def surface_point(surface: SurfaceSpec, local) -> tuple[float, float, float]:
    """A point given in a lifting surface's own frame (x along the root chord from the root
    leading edge, y along the span, m) placed on the aircraft: the incidence (nose up,
    about y), then the roll (about x), then the move of the root leading edge to
    ``position`` -- the placement of :func:`icecore.geometry.components.surface_mesh`
    (a test checks that the two agree).  The mirror image is not applied."""
    x, y, z = (float(v) for v in local)
    a = math.radians(surface.incidence_deg)
    x, z = x * math.cos(a) + z * math.sin(a), -x * math.sin(a) + z * math.cos(a)
    r = math.radians(surface.roll_deg)
    y, z = y * math.cos(r) - z * math.sin(r), y * math.sin(r) + z * math.cos(r)
    px, py, pz = surface.position
    return (x + px, y + py, z + pz)


class SurfaceSpec(_Spec):
    """A lifting surface (main wing, horizontal or vertical tail, pylon) placed on the aircraft.

    The planform, section and panelling are a :class:`WingSpec` (its conventions hold in
    the surface's own frame: x along the root chord from the root leading edge, y along
    the span).  The surface is then rotated and placed:

    1. ``incidence_deg``: nose-up rotation about the surface's y axis through the root
       leading edge (a tail's setting angle; the wing's twist is on top of it);
    2. ``roll_deg``: rotation about the x axis, positive rolling the span from +y towards
       +z (90: a vertical fin whose span runs up; -90: a ventral fin or a pylon hanging down);
    3. translation of the root leading edge to ``position`` (m).

    ``mirror``: add the image in y -> -y (a pylon or a tail half placed off the centre
    line).  A wing continuous through y = 0 is ``wing.mirror=True`` instead.  ``lifting``:
    shed a Kutta wake from the trailing edge (False for a thin fairing).
    """

    kind: Literal["surface"] = "surface"
    name: str = Field("wing", pattern=_NAME)
    wing: WingSpec = WingSpec()
    position: Vec3 = (0.0, 0.0, 0.0)
    incidence_deg: float = Field(0.0, ge=-20.0, le=20.0)
    roll_deg: float = Field(0.0, ge=-180.0, le=180.0)
    mirror: bool = False
    lifting: bool = True

    @model_validator(mode="after")
    def _check(self) -> SurfaceSpec:
        _check_position("SurfaceSpec", self.position)
        if self.mirror and self.wing.mirror:
            _fail("SurfaceSpec", "mirror", True, "wing.mirror is already set: give one of them")
        return self


class FuselageSpec(_Spec):
    """A closed fuselage: a body of elliptic sections along x.

    Either ``radius_profile``, a list of (x from the nose, radius) points in m from 0 to
    ``length`` (radius 0 at both ends, a body of revolution), or the parameters: an
    elliptic nose of ``nose_length``, a cylinder of ``width`` x ``height``, and a tail cone
    of ``tail_length`` that ends in a point ``tail_upsweep`` (m) above the axis (the tail
    cone's centre line rises linearly, as on a real aft fuselage).  ``position`` is the nose
    tip (m).  ``n_axial`` panels nose to tail (clustered at both ends), ``n_around`` round.
    """

    kind: Literal["fuselage"] = "fuselage"
    name: str = Field("fuselage", pattern=_NAME)
    position: Vec3 = (0.0, 0.0, 0.0)
    length: float = Field(17.0, gt=0.0, le=200.0)
    width: float = Field(1.8, gt=0.0, le=20.0)
    height: float = Field(1.8, gt=0.0, le=20.0)
    nose_length: float = Field(3.0, gt=0.0, le=100.0)
    tail_length: float = Field(6.0, gt=0.0, le=100.0)
    tail_upsweep: float = Field(0.0, ge=-10.0, le=10.0)
    radius_profile: list[tuple[float, float]] | None = None
    n_axial: int = Field(60, ge=6, le=400)
    n_around: int = Field(32, ge=8, le=256)

    @model_validator(mode="after")
    def _check(self) -> FuselageSpec:
        _check_position("FuselageSpec", self.position)
        if self.nose_length + self.tail_length >= self.length:
            _fail(
                "FuselageSpec",
                "nose_length + tail_length",
                self.nose_length + self.tail_length,
                f"must be < length ({self.length})",
            )
        if self.radius_profile is not None:
            pts = self.radius_profile
            xs = [p[0] for p in pts]
            if len(pts) < 4:
                _fail("FuselageSpec", "radius_profile", f"{len(pts)} points", "need >= 4 points")
            if abs(xs[0]) > 1e-9 or abs(xs[-1] - self.length) > 1e-9:
                _fail(
                    "FuselageSpec",
                    "radius_profile",
                    (xs[0], xs[-1]),
                    f"x must run 0 to {self.length}",
                )
            if any(b <= a for a, b in zip(xs, xs[1:])):
                _fail("FuselageSpec", "radius_profile", xs, "x must increase strictly")
            rs = [p[1] for p in pts]
            if rs[0] != 0.0 or rs[-1] != 0.0 or min(rs[1:-1]) <= 0.0:
                _fail(
                    "FuselageSpec",
                    "radius_profile",
                    rs,
                    "radius must be 0 at both ends and > 0 in between",
                )
        return self


class NacelleSpec(_Spec):
    """A through-flow engine nacelle: a cowl of revolution about an axis along x, with an
    inlet (fan) face and an exhaust face that carry a normal velocity.

    Geometry (m; ``position`` is the centre of the inlet highlight): the lip at
    ``highlight_radius``; the inner lip runs back to the fan face, a disc of ``fan_radius``
    ``fan_depth`` behind the highlight; the outer cowl swells to ``max_radius`` and closes
    to ``exit_radius`` at ``length``, where the exhaust face (a disc) is.

    The air drawn in is set by the mass-flow ratio ``mfr`` = A_inf / A_highlight (the
    free-stream area of the captured stream tube over the highlight area): the inlet face
    takes the volume flux Q = mfr * pi * highlight_radius^2 * U_inf, and the exhaust face
    returns the same Q (incompressible: mass balances over the two faces).  ``mirror``
    adds the image nacelle in y -> -y.
    """

    kind: Literal["nacelle"] = "nacelle"
    name: str = Field("nacelle", pattern=_NAME)
    position: Vec3 = (0.0, 0.0, 0.0)
    length: float = Field(2.5, gt=0.0, le=50.0)
    highlight_radius: float = Field(0.45, gt=0.0, le=10.0)
    max_radius: float = Field(0.55, gt=0.0, le=10.0)
    fan_radius: float = Field(0.40, gt=0.0, le=10.0)
    exit_radius: float = Field(0.40, gt=0.0, le=10.0)
    fan_depth: float = Field(0.5, gt=0.0, le=20.0)
    mfr: float = Field(0.7, ge=0.0, le=3.0)
    mirror: bool = False
    n_meridian: int = Field(40, ge=12, le=400)
    n_around: int = Field(24, ge=8, le=256)

    @model_validator(mode="after")
    def _check(self) -> NacelleSpec:
        _check_position("NacelleSpec", self.position)
        if not self.fan_radius < self.highlight_radius < self.max_radius:
            _fail(
                "NacelleSpec",
                "highlight_radius",
                self.highlight_radius,
                f"must lie between fan_radius ({self.fan_radius}) and max_radius ({self.max_radius})",
            )
        if self.exit_radius >= self.max_radius:
            _fail(
                "NacelleSpec",
                "exit_radius",
                self.exit_radius,
                f"must be < max_radius ({self.max_radius})",
            )
        if self.fan_depth >= 0.6 * self.length:
            _fail(
                "NacelleSpec", "fan_depth", self.fan_depth, f"must be < 0.6 length ({self.length})"
            )
        if self.mirror and abs(self.position[1]) < self.max_radius:
            _fail(
                "NacelleSpec",
                "mirror",
                True,
                f"needs |position y| >= max_radius ({self.max_radius}) so the images do not overlap",
            )
        return self

    @property
    def highlight_area(self) -> float:
        return math.pi * self.highlight_radius**2

    @property
    def fan_area(self) -> float:
        return math.pi * self.fan_radius**2

    @property
    def exit_area(self) -> float:
        return math.pi * self.exit_radius**2

    def face_speeds(self, speed: float) -> tuple[float, float]:
        """Normal speeds (m/s) into the inlet face and out of the exhaust face at free-stream
        ``speed``: Q / A_fan and Q / A_exit with Q = mfr * A_highlight * speed."""
        q = self.mfr * self.highlight_area * speed
        return q / self.fan_area, q / self.exit_area


Component = Annotated[SurfaceSpec | FuselageSpec | NacelleSpec, Field(discriminator="kind")]


class ReferenceSpec(_Spec):
    """Reference values of the aircraft's coefficients: area (m²), chord (m), span (m) and the
    moment reference point (m).  Zeros: taken from the first lifting surface."""

    area: float = Field(0.0, ge=0.0, le=1e5)
    chord: float = Field(0.0, ge=0.0, le=1e3)
    span: float = Field(0.0, ge=0.0, le=1e4)
    moment_ref: Vec3 = (0.0, 0.0, 0.0)


class AircraftSpec(_Spec):
    """A whole aircraft: named components united into one watertight panel surface.

    ``components``: lifting surfaces (:class:`SurfaceSpec`), fuselages
    (:class:`FuselageSpec`) and nacelles (:class:`NacelleSpec`); names must be unique
    (a mirrored component ``n`` becomes ``n_r`` at +y and ``n_l`` at -y).  Where they meet,
    the surface is trimmed (:func:`icecore.geometry.aircraft.aircraft_mesh`).
    """

    name: str = "aircraft"
    components: list[Component] = Field(min_length=1, max_length=32)
    reference: ReferenceSpec = ReferenceSpec()

    @model_validator(mode="after")
    def _check(self) -> AircraftSpec:
        names = self.component_names
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            _fail("AircraftSpec", "components", dup, "names must be unique")
        return self

    @property
    def component_names(self) -> list[str]:
        out = []
        for c in self.components:
            out += [f"{c.name}_r", f"{c.name}_l"] if getattr(c, "mirror", False) else [c.name]
        return out

    def component(self, name: str):
        for c in self.components:
            if name in (c.name, f"{c.name}_r", f"{c.name}_l"):
                return c
        raise KeyError(f"no component {name!r}; components: {self.component_names}")

    @property
    def surfaces(self) -> list[SurfaceSpec]:
        return [c for c in self.components if isinstance(c, SurfaceSpec)]

    @property
    def nacelles(self) -> list[NacelleSpec]:
        return [c for c in self.components if isinstance(c, NacelleSpec)]

    @classmethod
    def aft_engine_jet(cls, **fields: Any) -> AircraftSpec:
        """A generic twin jet with engines on the rear fuselage, a T-tail and a low wing,
        sized on the Learjet 45.

        Frame: origin at the nose tip, x aft along the fuselage axis, y to starboard, z up.
        Public data (Jane's All the World's Aircraft 2004-05, Learjet 45 entry; the same
        figures are in Bombardier's Learjet 45 fact sheet): length 17.68 m (58 ft 0 in),
        wing span 14.58 m (47 ft 9 in), height 4.29 m (14 ft 1 in), wing area 28.95 m²
        (311.6 ft²), quarter-chord sweep 13 deg, two Honeywell TFE731-20 turbofans on the
        rear fuselage, T-tail.  Estimated by us from the published three-view (not public
        figures; change them for your aircraft): taper 0.4 (root chord 2.84 m from the
        area and span), dihedral 2.5 deg, washout 2 deg, fuselage 1.75 m across (the cabin
        is 1.55 m wide), nacelle highlight radius 0.42 m and length 2.6 m, fin and
        tailplane sizes and positions, and the sections (NACA 23012 wing, NACA 0012 tails
        and pylons: the real sections are not public).  ``fields`` override
        :class:`AircraftSpec` fields (e.g. ``components``).
        """
        semi = 14.58 / 2
        taper = 0.4
        c_root = 2 * 28.95 / (2 * semi * (1 + taper))
        tan_le = math.tan(math.radians(13.0)) + 0.25 * c_root * (1 - taper) / semi
        wing = WingSpec(
            airfoil="NACA23012",
            span=semi,
            root_chord=c_root,
            taper=taper,
            sweep_deg=math.degrees(math.atan(tan_le)),
            dihedral_deg=2.5,
            twist_deg=-2.0,
            n_chord=112,
            n_span=6,
            mirror=True,
        )
        tail = {"airfoil": "NACA0012", "n_chord": 32}
        components = [
            FuselageSpec(
                length=17.0,
                width=1.75,
                height=1.75,
                nose_length=2.6,
                tail_length=6.5,
                tail_upsweep=0.45,
                n_axial=48,
                n_around=24,
            ),
            SurfaceSpec(name="wing", wing=wing, position=(6.9, 0.0, -0.55)),
            SurfaceSpec(
                name="fin",
                wing=WingSpec(
                    span=2.6, root_chord=2.6, taper=0.7, sweep_deg=38.0, n_span=5, **tail
                ),
                position=(13.6, 0.0, 0.3),
                roll_deg=90.0,
            ),
            SurfaceSpec(
                name="htail",
                wing=WingSpec(
                    span=2.3,
                    root_chord=1.5,
                    taper=0.55,
                    sweep_deg=25.0,
                    n_span=4,
                    mirror=True,
                    **tail,
                ),
                position=(15.5, 0.0, 2.6),
                incidence_deg=-2.0,
            ),
            NacelleSpec(
                position=(11.8, 1.45, 0.35),
                length=2.6,
                highlight_radius=0.42,
                max_radius=0.50,
                fan_radius=0.36,
                exit_radius=0.33,
                fan_depth=0.5,
                mirror=True,
                n_meridian=30,
                n_around=20,
            ),
            SurfaceSpec(
                name="pylon",
                wing=WingSpec(span=1.0, root_chord=1.6, n_span=2, **{**tail, "n_chord": 24}),
                position=(12.3, 0.5, 0.35),
                mirror=True,
            ),
        ]
        data = {
            "name": "aft-engine jet (Learjet 45 size)",
            "components": components,
            "reference": ReferenceSpec(
                area=28.95,
                chord=28.95 / 14.58,
                span=14.58,
                moment_ref=(6.9 + 0.25 * c_root, 0.0, 0.0),
            ),
        }
        return cls(**{**data, **fields})

    @classmethod
    def small_wing_body(cls, **fields: Any) -> AircraftSpec:
        """A small, coarse aircraft for tests, CI and quick looks (584 panels once
        united): a 24 x 5 Table 3.2 wing on a slim fuselage (1 m, from x = -3 to 6 m),
        with one through-flow nacelle 2.5 m behind the shed station y = 3 m, its
        highlight (radius 0.5 m) centred 0.2 m above the chord plane.  Pieces shed at
        y = 3 m strike the wing, are ingested, or cross the plane x = 6.5 m."""
        data = dict(
            name="small wing-body",
            components=[
                SurfaceSpec(name="wing", wing=WingSpec(n_chord=24, n_span=5)),
                FuselageSpec(
                    position=(-3.0, 0.0, 0.0),
                    length=9.0,
                    width=1.0,
                    height=1.0,
                    nose_length=1.5,
                    tail_length=3.0,
                    n_axial=16,
                    n_around=12,
                ),
                NacelleSpec(
                    position=(2.5, 3.0, 0.2),
                    length=2.0,
                    highlight_radius=0.5,
                    max_radius=0.6,
                    fan_radius=0.43,
                    exit_radius=0.42,
                    fan_depth=0.5,
                    n_meridian=16,
                    n_around=12,
                ),
            ],
        )
        return cls(**{**data, **fields})

    @classmethod
    def thesis_wing_body(cls, **fields: Any) -> AircraftSpec:
        """The thesis's Table 3.2 wing on a fuselage, with an engine at today's inlet.

        The wing is :class:`WingSpec`'s default (NACA 0012, chord 1 m, 5 m from the root,
        112 x 6 panels) with its mirror image (``mirror=True``: a 10 m wing through the
        body), root leading edge at the origin as in the wing-alone case.  A fuselage
        1.6 m across from x = -4 to 10 m on the wing's chord plane (mid wing).  One
        through-flow nacelle whose fan (inlet) face is at the collection plane x = 6.5 m,
        centred on today's inlet disc (y = 3, z = 0.5 m) with its highlight radius equal
        to the disc's 0.5 m, on a pylon from the rear fuselage.  The shed station
        (y = 3 m) and the pieces are the wing-alone case's, so the two compare directly.
        """
        tail = {"airfoil": "NACA0012", "n_chord": 32}
        components = [
            SurfaceSpec(name="wing", wing=WingSpec(mirror=True)),
            FuselageSpec(
                position=(-4.0, 0.0, 0.0),
                length=14.0,
                width=1.6,
                height=1.6,
                nose_length=2.0,
                tail_length=5.0,
                n_axial=40,
                n_around=24,
            ),
            NacelleSpec(
                position=(6.0, 3.0, 0.5),
                length=2.5,
                highlight_radius=0.5,
                max_radius=0.6,
                fan_radius=0.43,
                exit_radius=0.42,
                fan_depth=0.5,
                n_meridian=36,
                n_around=24,
            ),
            SurfaceSpec(
                name="pylon",
                wing=WingSpec(span=2.8, root_chord=1.5, n_span=4, **tail),
                # behind the fan face, so its tip ends inside the engine, clear of the duct
                position=(6.7, 0.2, 0.5),
            ),
        ]
        data = {
            "name": "thesis wing-body",
            "components": components,
            "reference": ReferenceSpec(
                area=10.0, chord=1.0, span=10.0, moment_ref=(0.25, 0.0, 0.0)
            ),
        }
        return cls(**{**data, **fields})


# StudySpec refers to AircraftSpec, defined after it
StudySpec.model_rebuild()
