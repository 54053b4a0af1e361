"""The ice piece: :class:`PlateSpec`, a flat plate and its aerodynamic laws."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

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
