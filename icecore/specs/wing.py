"""The wing: :class:`WingSpec`, a straight-tapered wing of one airfoil section."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, model_validator

from icecore.specs.base import MAX_PANELS, _fail, _Spec

#: The thesis's Table 3.2 panelling (section 3.2), see :meth:`WingSpec.thesis_mesh`.
THESIS_MESH = {"n_chord": 18, "n_span": 5, "chord_spacing": "cosine", "span_spacing": "uniform"}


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
        Panels from root to tip of the modelled surface; on an aircraft, for a surface
        buried in a body at both ends (a pylon), the panels between the two bodies.
    chord_spacing, span_spacing : str
        Node distribution around the section (``"nose"``: dense at the leading edge,
        see :func:`icecore.geometry.airfoil.stations`) and along the span.

    The default mesh, 112 x 6 with ``"nose"`` spacing, is the converged one (README,
    "Near-leading-edge flow"): the pieces start 1 cm ahead of a 1.6 cm nose, and there
    the field is within 1 % U of the converged panel solution.  The thesis's own 18 x 5
    cosine mesh is :meth:`thesis_mesh`, kept for reproduction and for quick looks.

    Examples
    --------
    >>> import icecore as ic
    >>> wing = ic.WingSpec(span=4.0, root_chord=1.2, taper=0.5, sweep_deg=10.0)
    >>> round(wing.area, 6)
    3.6
    >>> ic.WingSpec.thesis_mesh().n_chord, ic.WingSpec.thesis_mesh().n_span
    (18, 5)
    """

    airfoil: str = Field(
        "NACA0012",
        description="the section: 'NACAxxxx' (4-digit), 'NACA230xx' (5-digit) or a path to a Selig/Lednicer .dat file",
    )
    coordinates: list[tuple[float, float]] | None = Field(
        None,
        description="airfoil coordinates (x, z) given inline, in chords; they take precedence over airfoil (None: from airfoil)",
    )
    span: float = Field(
        5.0,
        gt=0,
        le=1000.0,
        description="length of the modelled surface along y, root to tip, m (the full wing spans 2 * span with mirror)",
    )
    root_chord: float = Field(
        1.0,
        gt=0,
        le=100.0,
        description="chord at y = 0, m",
    )
    taper: float = Field(
        1.0,
        gt=0,
        le=2.0,
        description="tip chord / root chord, dimensionless",
    )
    sweep_deg: float = Field(
        0.0,
        gt=-80.0,
        lt=80.0,
        description="sweep of the leading-edge line, degrees (positive: tip aft)",
    )
    dihedral_deg: float = Field(
        0.0,
        ge=-45.0,
        le=45.0,
        description="dihedral, degrees (positive: tip up)",
    )
    twist_deg: float = Field(
        0.0,
        ge=-20.0,
        le=20.0,
        description="geometric twist at the tip (linear from 0 at the root, about the local quarter chord), degrees, positive nose-up",
    )
    n_chord: int = Field(
        112,
        ge=4,
        le=400,
        description="panels around the whole section (upper + lower), even",
    )
    n_span: int = Field(
        6,
        ge=1,
        le=200,
        description="panels from root to tip of the modelled surface (between the two bodies for a surface buried at both ends)",
    )
    chord_spacing: Literal["cosine", "nose", "uniform"] = Field(
        "nose",
        description="node distribution around the section: 'nose' (dense at the leading edge), 'cosine' or 'uniform'",
    )
    span_spacing: Literal["uniform", "cosine"] = Field(
        "uniform",
        description="node distribution along the span: 'uniform' or 'cosine'",
    )
    close_tips: bool = Field(
        True,
        description="close the surface's open ends (root and tip, or both tips with mirror) with end caps",
    )
    mirror: bool = Field(
        False,
        description="model the whole wing, y in [-span, span], continuous through y = 0 (False: the half from root to tip)",
    )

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
        converged next to the leading edge; other fields as given.

        Parameters
        ----------
        **fields
            Any other :class:`WingSpec` field (m, degrees), e.g. ``span=4.0``.

        Returns
        -------
        WingSpec
        """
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
