"""The components of a whole aircraft: lifting surfaces (:class:`SurfaceSpec`),
fuselages (:class:`FuselageSpec`), nacelles (:class:`NacelleSpec`), and the coefficients'
reference values (:class:`ReferenceSpec`); :class:`~icecore.specs.aircraft.AircraftSpec`
unites them.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, model_validator

from icecore.specs.base import _NAME, Vec3, _fail, _Spec
from icecore.specs.wing import WingSpec

# Components of a whole aircraft (issue "The whole aircraft in one flow").  Frame as for the
# wing: x downstream, y to starboard, z up, origin at a stated reference point (the preset's
# docstring says which).  Every component is a closed body; they are united into one
# watertight surface by :func:`icecore.geometry.aircraft.aircraft_mesh`.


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

    kind: Literal["surface"] = Field(
        "surface",
        description="discriminator of the aircraft's components, always 'surface'",
    )
    name: str = Field(
        "wing",
        pattern=_NAME,
        description="the component's name, unique on the aircraft (a mirrored one becomes name_r and name_l)",
    )
    wing: WingSpec = Field(
        WingSpec(),
        description="planform, section and panelling, in the surface's own frame (x along the root chord, y along the span)",
    )
    position: Vec3 = Field(
        (0.0, 0.0, 0.0),
        description="where the root leading edge is placed, (x, y, z) in the aircraft frame, m",
    )
    incidence_deg: float = Field(
        0.0,
        ge=-20.0,
        le=20.0,
        description="nose-up rotation about the surface's y axis through the root leading edge, degrees",
    )
    roll_deg: float = Field(
        0.0,
        ge=-180.0,
        le=180.0,
        description="rotation about the x axis, positive rolling the span from +y towards +z, degrees (90: a fin whose span runs up)",
    )
    mirror: bool = Field(
        False,
        description="add the image in y -> -y (a wing continuous through y = 0 is wing.mirror instead)",
    )
    lifting: bool = Field(
        True,
        description="shed a Kutta wake from the trailing edge (False for a thin fairing)",
    )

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

    kind: Literal["fuselage"] = Field(
        "fuselage",
        description="discriminator of the aircraft's components, always 'fuselage'",
    )
    name: str = Field(
        "fuselage",
        pattern=_NAME,
        description="the component's name, unique on the aircraft",
    )
    position: Vec3 = Field(
        (0.0, 0.0, 0.0),
        description="the nose tip, (x, y, z) in the aircraft frame, m",
    )
    length: float = Field(
        17.0,
        gt=0.0,
        le=200.0,
        description="length nose to tail, m",
    )
    width: float = Field(
        1.8,
        gt=0.0,
        le=20.0,
        description="width of the cylindrical part, m",
    )
    height: float = Field(
        1.8,
        gt=0.0,
        le=20.0,
        description="height of the cylindrical part, m",
    )
    nose_length: float = Field(
        3.0,
        gt=0.0,
        le=100.0,
        description="length of the elliptic nose, m",
    )
    tail_length: float = Field(
        6.0,
        gt=0.0,
        le=100.0,
        description="length of the tail cone, m",
    )
    tail_upsweep: float = Field(
        0.0,
        ge=-10.0,
        le=10.0,
        description="height of the tail cone's end point above the axis, m",
    )
    radius_profile: list[tuple[float, float]] | None = Field(
        None,
        description="(x from the nose, radius) points, m, from 0 to length, radius 0 at both ends: a body of revolution instead of the parameters (None: the parameters)",
    )
    n_axial: int = Field(
        60,
        ge=6,
        le=400,
        description="panels from nose to tail (clustered at both ends)",
    )
    n_around: int = Field(
        32,
        ge=8,
        le=256,
        description="panels round the section",
    )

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

    def sections(self, s):
        """Section half-width, half-height and centre-line height (m) at ``s`` (m behind
        the nose tip, a float or an array): the radius profile (a body of revolution) or
        the nose / cylinder / tail-cone shape.

        Parameters
        ----------
        s : float or array_like
            Stations behind the nose tip, m.

        Returns
        -------
        half_width, half_height, centre_z : numpy.ndarray
            Each the shape of ``s``, m.
        """
        import numpy as np

        s = np.asarray(s, dtype=float)
        if self.radius_profile is not None:
            px, pr = np.asarray(self.radius_profile, dtype=float).T
            r = np.interp(s, px, pr)
            return r, r, np.zeros_like(s)
        L, ln, lt = self.length, self.nose_length, self.tail_length
        shape = np.ones_like(s)
        nose = s < ln
        # an elliptic nose: r / R = sqrt(1 - (1 - x/Ln)^2), round at the tip
        shape[nose] = np.sqrt(np.clip(1.0 - (1.0 - s[nose] / ln) ** 2, 0.0, 1.0))
        xi = np.clip((s - (L - lt)) / lt, 0.0, 1.0)
        tail = xi > 0
        # a tail cone r / R = 1 - xi^2: tangent to the cylinder, closing to a point
        shape[tail] = 1.0 - xi[tail] ** 2
        return 0.5 * self.width * shape, 0.5 * self.height * shape, self.tail_upsweep * xi**2

    def contains(self, point) -> bool:
        """Whether ``point`` (3,) m, in the aircraft frame, lies inside the smooth shape
        the mesh is drawn from.

        Parameters
        ----------
        point : (3,) array_like
            m, aircraft frame.

        Returns
        -------
        bool
        """
        x, y, z = (float(v) - float(o) for v, o in zip(point, self.position))
        if not 0.0 < x < self.length:
            return False
        a, b, zc = (float(v) for v in self.sections(x))
        return a > 0.0 and b > 0.0 and (y / a) ** 2 + ((z - zc) / b) ** 2 < 1.0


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

    kind: Literal["nacelle"] = Field(
        "nacelle",
        description="discriminator of the aircraft's components, always 'nacelle'",
    )
    name: str = Field(
        "nacelle",
        pattern=_NAME,
        description="the component's name, unique on the aircraft (a mirrored one becomes name_r and name_l)",
    )
    position: Vec3 = Field(
        (0.0, 0.0, 0.0),
        description="centre of the inlet highlight, (x, y, z) in the aircraft frame, m",
    )
    length: float = Field(
        2.5,
        gt=0.0,
        le=50.0,
        description="length from the highlight to the exhaust face, m",
    )
    highlight_radius: float = Field(
        0.45,
        gt=0.0,
        le=10.0,
        description="radius of the inlet lip (highlight), m",
    )
    max_radius: float = Field(
        0.55,
        gt=0.0,
        le=10.0,
        description="largest radius of the outer cowl, m",
    )
    fan_radius: float = Field(
        0.40,
        gt=0.0,
        le=10.0,
        description="radius of the fan (inlet) face, m",
    )
    exit_radius: float = Field(
        0.40,
        gt=0.0,
        le=10.0,
        description="radius of the exhaust face, m",
    )
    fan_depth: float = Field(
        0.5,
        gt=0.0,
        le=20.0,
        description="distance of the fan face behind the highlight, m",
    )
    mfr: float = Field(
        0.7,
        ge=0.0,
        le=3.0,
        description="mass-flow ratio A_inf / A_highlight of the captured stream tube, dimensionless",
    )
    mirror: bool = Field(
        False,
        description="add the image nacelle in y -> -y",
    )
    n_meridian: int = Field(
        40,
        ge=12,
        le=400,
        description="panels along the cowl's meridian",
    )
    n_around: int = Field(
        24,
        ge=8,
        le=256,
        description="panels round the axis",
    )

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
        ``speed``: Q / A_fan and Q / A_exit with Q = mfr * A_highlight * speed.

        Parameters
        ----------
        speed : float
            Free-stream speed, m/s.

        Returns
        -------
        inlet, exhaust : float
            Normal speed into the fan face and out of the exhaust face, m/s.
        """
        q = self.mfr * self.highlight_area * speed
        return q / self.fan_area, q / self.exit_area


class ReferenceSpec(_Spec):
    """Reference values of the aircraft's coefficients: area (m²), chord (m), span (m) and the
    moment reference point (m).  Zeros: taken from the first lifting surface."""

    area: float = Field(
        0.0,
        ge=0.0,
        le=1e5,
        description="reference area of the coefficients, m² (0: the first lifting surface's)",
    )
    chord: float = Field(
        0.0,
        ge=0.0,
        le=1e3,
        description="reference chord, m (0: the first lifting surface's mean chord)",
    )
    span: float = Field(
        0.0,
        ge=0.0,
        le=1e4,
        description="reference span, m (0: the first lifting surface's)",
    )
    moment_ref: Vec3 = Field(
        (0.0, 0.0, 0.0),
        description="moment reference point, (x, y, z) in the aircraft frame, m",
    )
