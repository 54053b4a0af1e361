"""Where the pieces leave: :class:`ShedSpec` and its shed line, :class:`ShedLineSpec`."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from icecore.specs.base import _fail, _Spec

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

    start: float = Field(
        ge=0.0,
        le=1000.0,
        description="first station of the shed line, m (span station from the root, or on a fuselage behind the nose tip)",
    )
    end: float = Field(
        ge=0.0,
        le=1000.0,
        description="last station of the shed line, m (> start)",
    )
    distribution: Literal["uniform", "normal", "triangular"] = Field(
        "uniform",
        description="distribution of the pieces along the line: 'uniform', 'normal' (truncated) or 'triangular'",
    )
    mode: float | None = Field(
        None,
        ge=0.0,
        le=1000.0,
        description="peak of the 'normal' or 'triangular' distribution, m (None: the middle of the line)",
    )
    sd: float | None = Field(
        None,
        gt=0.0,
        le=1000.0,
        description="standard deviation of the 'normal' distribution, m (None: a quarter of the line's length)",
    )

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

    span_y: float = Field(
        3.0,
        ge=0.0,
        description="span station of the release point on the leading edge, from the root, m",
    )
    offset: float = Field(
        0.01,
        ge=0.0,
        le=10.0,
        description="distance the release point is moved upstream along -x (on a fuselage: out along the surface normal), m",
    )
    surface: str | None = Field(
        None,
        pattern=r"^[A-Za-z][A-Za-z0-9_]{0,39}$",
        description="on an aircraft, the lifting surface or fuselage the pieces leave (None: the surface named 'wing')",
    )
    station_x: float | None = Field(
        None,
        gt=0.0,
        le=1000.0,
        description="on a fuselage, the release station behind the nose tip, m",
    )
    angle_deg: float | None = Field(
        None,
        ge=-180.0,
        le=180.0,
        description="on a fuselage, the release point's angle round the section, degrees (0 on top, 90 starboard, 180 underneath, -90 port; None: 0)",
    )
    point: tuple[float, float, float] | None = Field(
        None,
        description="on an aircraft, a release point (x, y, z) in the aircraft frame, m (surface, span_y and offset are then not used)",
    )
    line: ShedLineSpec | None = Field(
        None,
        description="a shed line along the leading edge (or a fuselage) instead of the one station span_y (None: one station)",
    )
