"""The ice pieces: :class:`PlateSpec` (a flat plate and its aerodynamic laws),
:class:`ChunkSpec` (a sphere), :class:`RodSpec` (a short cylinder), :class:`DiscSpec`."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Discriminator, Field, Tag, model_validator

from icecore.specs.base import _fail, _Spec


class PlateSpec(_Spec):
    """A homogeneous rectangular flat ice plate.

    ``length`` (body x) >= ``width`` (body y) > ``thickness`` (body z, the normal), m.
    Give ``mass`` (kg) or ``density`` (kg/m³), not both; the default is the thesis's
    Table 3.2 plate (0.2122 x 0.1061 x 0.002 m, 7.6 g).

    Aerodynamic model (docs/physics.md, section 3):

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

    length: float = Field(
        0.2122,
        gt=0,
        le=5.0,
        description="plate length along body x, m",
    )
    width: float = Field(
        0.1061,
        gt=0,
        le=5.0,
        description="plate width along body y, m (<= length)",
    )
    thickness: float = Field(
        0.002,
        gt=0,
        le=1.0,
        description="plate thickness along body z (the normal), m (<= width)",
    )
    mass: float | None = Field(
        None,
        gt=0,
        le=1000.0,
        description="plate mass, kg (None: from density, or the thesis's 7.6 g; give mass or density, not both)",
    )
    density: float | None = Field(
        None,
        gt=0,
        le=20000.0,
        description="ice density, kg/m³ (None: from mass; give mass or density, not both)",
    )
    cn_law: Literal["lindenburg", "sin", "table"] = Field(
        "lindenburg",
        description="normal-force law: 'lindenburg' (aspect-ratio dependent), 'sin' (C_N = cn90 sin alpha) or 'table' (cn_table)",
    )
    cn90: float = Field(
        1.18,
        gt=0,
        le=3.0,
        description="normal-force coefficient at alpha = 90 degrees of the 'sin' law, dimensionless",
    )
    cn_table: str | None = Field(
        None,
        description="C_N(alpha, beta) as CSV text: a header row of beta and a first column of alpha, degrees (cn_law 'table')",
    )
    cp_law: Literal["linear"] = Field(
        "linear",
        description="centre-of-pressure law: 'linear' (from the quarter chord at alpha = 0 to the centroid at 90 degrees)",
    )
    cp_offset: float = Field(
        0.25,
        ge=0.0,
        le=0.5,
        description="centre of pressure's offset from the centroid at alpha = 0, fraction of the wind chord, dimensionless",
    )
    cn_scale: float = Field(
        1.0,
        gt=0,
        le=5.0,
        description="factor on C_N of every law, dimensionless (1: the law as published)",
    )
    moment_law: Literal["linear", "damping", "none"] = Field(
        "linear",
        description="damping-moment law: 'linear' (F_DM(x) = k_dm (1 - x)), 'damping' (F_DM(x) = -k_damp x) or 'none'",
    )
    k_dm: float = Field(
        0.1,
        ge=0.0,
        le=10.0,
        description="coefficient of the 'linear' moment law, dimensionless",
    )
    k_damp: float = Field(
        0.1,
        ge=0.0,
        le=10.0,
        description="coefficient of the 'damping' moment law, dimensionless",
    )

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

    @property
    def shape(self) -> str:
        """The piece's shape, ``"plate"`` (the other shapes carry it as a field)."""
        return "plate"

    @property
    def dims(self) -> tuple[float, float, float]:
        """(length, width, thickness), m."""
        return (self.length, self.width, self.thickness)


#: Nominal densities of accreted ice, kg/m³: ISO 12494:2001 (Atmospheric icing of
#: structures), Table 1: glaze 900; hard rime 600-900 and soft rime 200-600, of which
#: we take the middle.  Pure bubble-free ice is 917 kg/m³.
ICE_DENSITY = {"glaze": 900.0, "hard_rime": 750.0, "soft_rime": 400.0}
#: The ranges those nominal values stand for (ISO 12494:2001, Table 1), kg/m³.
ICE_DENSITY_RANGE = {
    "glaze": (900.0, 917.0),
    "hard_rime": (600.0, 900.0),
    "soft_rime": (200.0, 600.0),
}

IceKind = Literal["glaze", "hard_rime", "soft_rime"]


class _SolidPiece(_Spec):
    """Mass of a piece: ``mass`` (kg) given, or its volume times ``density`` (kg/m³), or
    times the nominal density of the ``ice`` kind (:data:`ICE_DENSITY`) when neither is
    given."""

    mass: float | None = Field(
        None,
        gt=0,
        le=1000.0,
        description="mass, kg (None: the volume times density, or times the ice kind's density)",
    )
    density: float | None = Field(
        None,
        gt=0,
        le=1000.0,
        description="density, kg/m³ (None: from mass, or the ice kind's; accreted ice is 200 to 917)",
    )
    ice: IceKind = Field(
        "glaze",
        description="kind of ice whose nominal density gives the mass when neither mass nor density is given (ISO 12494: glaze 900, hard_rime 750, soft_rime 400 kg/m³)",
    )

    def _check_mass(self) -> None:
        if self.mass is not None and self.density is not None:
            _fail(type(self).__name__, "density", self.density, "give mass or density, not both")

    @property
    def volume(self) -> float:
        """The piece's volume, m³ (each shape defines it)."""
        raise NotImplementedError(type(self).__name__)

    @property
    def density_kg_m3(self) -> float:
        """The density the mass follows from, kg/m³."""
        if self.mass is not None:
            return self.mass / self.volume
        if self.density is not None:
            return self.density
        return ICE_DENSITY[self.ice]

    @property
    def mass_kg(self) -> float:
        if self.mass is not None:
            return self.mass
        return self.density_kg_m3 * self.volume


#: Sphere drag correlations of the ``fluids`` package a chunk may use (each valid to
#: Re = 1e6): Clift, Grace & Weber (1978), no drag crisis; Morrison (2013) and Barati et
#: al. (2014, ``Barati_high``), smooth spheres with the drag crisis near Re = 3e5.
SPHERE_CD_LAWS = ("Clift", "Morrison", "Barati_high")


class ChunkSpec(_SolidPiece):
    """A compact ice chunk: a sphere of ``diameter`` (m).

    Drag along the relative wind, ``D = 0.5 rho |V_r|² (pi d² / 4) C_D(Re)``,
    ``Re = rho |V_r| d / air_viscosity``, C_D from the ``fluids`` package's sphere
    correlation ``cd_law`` (docs/physics.md, "Pieces that are not plates").  No moment:
    a sphere's rotation does not change its drag in this model, and the Magnus lift of a
    spinning sphere is left out.
    """

    shape: Literal["chunk"] = Field("chunk", description="the piece's shape: 'chunk' (a sphere)")
    diameter: float = Field(0.03, gt=0, le=2.0, description="sphere diameter, m")
    cd_law: Literal["Clift", "Morrison", "Barati_high"] = Field(
        "Clift",
        description="sphere drag correlation of the fluids package: 'Clift' (no drag crisis), 'Morrison' or 'Barati_high' (smooth sphere, drag crisis near Re 3e5)",
    )
    air_viscosity: float = Field(
        1.67e-5,
        gt=0,
        le=1e-3,
        description="dynamic viscosity of the air for the Reynolds number, Pa s (1.67e-5: air at -10 C)",
    )

    @model_validator(mode="after")
    def _check(self) -> ChunkSpec:
        self._check_mass()
        return self

    @property
    def volume(self) -> float:
        return math.pi * self.diameter**3 / 6.0

    @property
    def dims(self) -> tuple[float, float, float]:
        """(length, width, thickness) as the footprints record them: (d, d, d), m."""
        return (self.diameter, self.diameter, self.diameter)

    @property
    def inertia(self) -> tuple[float, float, float]:
        """Principal inertias about the centre, kg m²: ``m d² / 10`` each."""
        i = self.mass_kg * self.diameter**2 / 10.0
        return (i, i, i)


class RodSpec(_SolidPiece):
    """A rod of runback ice: a solid circular cylinder, ``length`` (body x, its axis) and
    ``diameter`` (m), ``length >= diameter``.

    Cross-flow principle (Hoerner, *Fluid-Dynamic Drag*, 1965, ch. 3; Allen & Perkins,
    NACA Report 1048, 1951) applied strip by strip along the axis: each strip feels the
    drag of the wind component normal to the axis there (the body rates included),
    ``0.5 rho |v_n| v_n d C_Dc eta(L/d) ds``, with ``cd_cross`` the 2D cylinder's C_D and
    eta the finite-length factor of White, *Fluid Mechanics* (7th ed., 2011), Table 7.3;
    along the axis, the drag of a blunt cylinder in axial flow on its end area (same
    table).  The moments follow from where the strip forces act; none about the axis.
    """

    shape: Literal["rod"] = Field("rod", description="the piece's shape: 'rod' (a cylinder)")
    length: float = Field(0.06, gt=0, le=5.0, description="rod length along its axis (body x), m")
    diameter: float = Field(0.01, gt=0, le=1.0, description="rod diameter, m (<= length)")
    cd_cross: float = Field(
        1.2,
        gt=0,
        le=3.0,
        description="drag coefficient of the infinite circular cylinder in cross flow on d x L, dimensionless (1.2: subcritical, Hoerner)",
    )

    munk_moment: bool = Field(
        False,
        description="add Munk's potential-flow moment, which turns a yawed rod broadside (k2 - k1 of the prolate spheroid of the same L/d; Munk 1924), or not",
    )

    @model_validator(mode="after")
    def _check(self) -> RodSpec:
        if self.diameter > self.length:
            _fail("RodSpec", "diameter", self.diameter, f"must be <= length ({self.length})")
        if self.length > 50.0 * self.diameter:
            _fail(
                "RodSpec",
                "length",
                self.length,
                f"must be <= 50 diameters ({50.0 * self.diameter:g})",
            )
        self._check_mass()
        return self

    @property
    def volume(self) -> float:
        return 0.25 * math.pi * self.diameter**2 * self.length

    @property
    def dims(self) -> tuple[float, float, float]:
        """(length, width, thickness) as the footprints record them: (L, d, d), m."""
        return (self.length, self.diameter, self.diameter)

    @property
    def inertia(self) -> tuple[float, float, float]:
        """Principal inertias about the centroid, kg m²: ``m d² / 8`` about the axis,
        ``m (3 d² / 4 + L²) / 12`` across it."""
        m, d, L = self.mass_kg, self.diameter, self.length
        i = m * (0.75 * d * d + L * L) / 12.0
        return (m * d * d / 8.0, i, i)


class DiscSpec(_SolidPiece):
    """A thin circular disc, ``diameter`` (body x and y) and ``thickness`` (body z, the
    normal), m.

    Normal force ``0.5 rho |V_r|² (pi d² / 4) C_N sign(w_r)``: ``cn_law`` ``"lindenburg"``
    (the plate's large-angle law at the disc's aspect ratio 4/pi; C_N(90 deg) = 1.18, and
    Hoerner's disc normal to the flow has C_D = 1.17) or ``"sin"`` (``cn90 sin alpha``).
    Centre of pressure: the plate's linear law with the diameter as the chord (``cp_offset``
    of it upwind at alpha = 0, the centre at 90 deg).  Rotation: ``moment_law``
    ``"damping"`` (the plate's damping law about both in-plane axes, rate scale
    ``0.8 |V_r| / d``) or ``"none"``; no autorotation law is known to us for discs.
    """

    shape: Literal["disc"] = Field("disc", description="the piece's shape: 'disc'")
    diameter: float = Field(0.1, gt=0, le=5.0, description="disc diameter, m")
    thickness: float = Field(
        0.003,
        gt=0,
        le=1.0,
        description="disc thickness along its normal (body z), m (<= diameter / 4)",
    )
    cn_law: Literal["lindenburg", "sin"] = Field(
        "lindenburg",
        description="normal-force law: 'lindenburg' (aspect ratio 4/pi) or 'sin' (C_N = cn90 sin alpha)",
    )
    cn90: float = Field(
        1.17,
        gt=0,
        le=3.0,
        description="C_N at alpha = 90 degrees of the 'sin' law (1.17: Hoerner's disc), dimensionless",
    )
    cn_scale: float = Field(
        1.0, gt=0, le=5.0, description="factor on C_N, dimensionless (1: the law as published)"
    )
    cp_offset: float = Field(
        0.25,
        ge=0.0,
        le=0.5,
        description="centre of pressure's offset from the centre at alpha = 0, fraction of the diameter, dimensionless",
    )
    moment_law: Literal["damping", "none"] = Field(
        "damping",
        description="rotational moment: 'damping' (M = -k_damp 0.5 rho |V_r|² d³ omega / (0.8 |V_r| / d)) or 'none'",
    )
    k_damp: float = Field(
        0.1, ge=0.0, le=10.0, description="coefficient of the 'damping' law, dimensionless"
    )

    @model_validator(mode="after")
    def _check(self) -> DiscSpec:
        if self.thickness > 0.25 * self.diameter:
            _fail(
                "DiscSpec",
                "thickness",
                self.thickness,
                f"must be <= diameter / 4 ({0.25 * self.diameter:g}) for a thin disc",
            )
        self._check_mass()
        return self

    @property
    def volume(self) -> float:
        return 0.25 * math.pi * self.diameter**2 * self.thickness

    @property
    def dims(self) -> tuple[float, float, float]:
        """(length, width, thickness) as the footprints record them: (d, d, e), m."""
        return (self.diameter, self.diameter, self.thickness)

    @property
    def inertia(self) -> tuple[float, float, float]:
        """Principal inertias about the centre, kg m²: ``m (d²/16 + e²/12)`` about the
        in-plane axes, ``m d² / 8`` about the normal."""
        m, d, e = self.mass_kg, self.diameter, self.thickness
        i = m * (d * d / 16.0 + e * e / 12.0)
        return (i, i, m * d * d / 8.0)


def _piece_kind(value: Any) -> str:
    if isinstance(value, dict):
        return str(value.get("shape", "plate"))
    return str(getattr(value, "shape", "plate"))


#: Any ice piece a study can fly, told apart by its ``shape`` (a plate has none in TOML).
PieceSpec = Annotated[
    Annotated[PlateSpec, Tag("plate")]
    | Annotated[ChunkSpec, Tag("chunk")]
    | Annotated[RodSpec, Tag("rod")]
    | Annotated[DiscSpec, Tag("disc")],
    Discriminator(
        _piece_kind,
        custom_error_type="piece_shape",
        custom_error_message="shape must be one of 'plate', 'chunk', 'rod', 'disc' (no curved shell: docs/physics.md says why)",
    ),
]
#: The piece classes by shape.
PIECE_SPECS = {"plate": PlateSpec, "chunk": ChunkSpec, "rod": RodSpec, "disc": DiscSpec}
