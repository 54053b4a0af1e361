"""Validated input models (pydantic v2), their units and bounds, and TOML load/save.

Every spec validates on construction.  A bad value raises :class:`SpecError` (a
``ValueError``) whose message names the model, the field, the value given and the allowed
range, e.g. ``WingSpec.span = -1.0: must be > 0 m``.  Kernels never see invalid input.

Units are SI; angles are degrees at this surface (names end in ``_deg``).
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any, Literal

import tomli_w
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

__all__ = [
    "SpecError",
    "WingSpec",
    "FlowSpec",
    "PlateSpec",
    "ShedSpec",
    "SamplingSpec",
    "InletSpec",
    "StudySpec",
    "load_toml",
    "loads_toml",
    "dumps_toml",
    "save_toml",
]

MAX_TRAJECTORIES = 10_000_000
#: What the iterative solver handles (bench/bench_solver.py); the dense limit is
#: icecore.flow.linear.MAX_DENSE (FlowSpec.solver = "auto").
MAX_PANELS = 40_000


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

    # notebook display (icecore.display); __repr__ stays pydantic's
    def _repr_pretty_(self, p, cycle: bool) -> None:
        from icecore.display import spec_text

        p.text(repr(self) if cycle else spec_text(self))

    def _repr_html_(self) -> str:
        from icecore.display import spec_html

        return spec_html(self)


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


class ShedSpec(_Spec):
    """Where pieces leave the wing: the leading edge at span station ``span_y`` (m from the
    root), moved ``offset`` (m) upstream along -x."""

    span_y: float = Field(3.0, ge=0.0)
    offset: float = Field(0.01, ge=0.0, le=10.0)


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
    """A Monte-Carlo footprint study (the thesis's Table 3.2 case by default)."""

    wing: WingSpec = WingSpec()
    flow: FlowSpec = FlowSpec()
    plate: PlateSpec = PlateSpec()
    shed: ShedSpec = ShedSpec()
    sampling: SamplingSpec = SamplingSpec()
    inlet: InletSpec | None = None
    plane_x: float = Field(6.5, le=1e4)
    n_trajectories: int = Field(500, ge=1, le=MAX_TRAJECTORIES)
    seed: int = Field(1, ge=0, lt=2**63)
    dt: float = Field(2e-4, gt=0, le=0.01)
    t_end: float = Field(1.0, gt=0, le=100.0)
    contact_distance: float = Field(0.002, ge=0.0, le=1.0)
    velocity_model: Literal["fast", "exact"] = "fast"

    @model_validator(mode="after")
    def _check(self) -> StudySpec:
        w = self.wing
        if self.shed.span_y > w.span:
            _fail(
                "StudySpec",
                "shed.span_y",
                self.shed.span_y,
                f"must be within the wing: 0 <= span_y <= span ({w.span})",
            )
        jit = self.sampling.span_jitter
        if jit and not (0.0 <= self.shed.span_y - jit and self.shed.span_y + jit <= w.span):
            _fail(
                "StudySpec",
                "sampling.span_jitter",
                jit,
                f"must keep span_y +- span_jitter within the wing [0, {w.span}] (span_y = {self.shed.span_y})",
            )
        x_shed = self.shed.span_y * math.tan(math.radians(w.sweep_deg)) - self.shed.offset
        if self.plane_x <= x_shed:
            _fail(
                "StudySpec",
                "plane_x",
                self.plane_x,
                f"must be downstream of the shed point (x > {x_shed:.4g} m)",
            )
        if self.t_end / self.dt > 5e6:
            _fail(
                "StudySpec", "dt", self.dt, f"t_end/dt must be <= 5e6 steps (t_end = {self.t_end})"
            )
        return self

    @property
    def release_y_range(self) -> tuple[float, float]:
        """Span stations (m) pieces are released from: ``span_y`` +- ``span_jitter``."""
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
        for k in (WingSpec, FlowSpec, PlateSpec, ShedSpec, SamplingSpec, InletSpec, StudySpec)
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
