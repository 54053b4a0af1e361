"""The free stream and the panel method's settings: :class:`FlowSpec`."""

from __future__ import annotations

import math
import warnings
from typing import Any, Literal

from pydantic import Field, field_validator

from icecore.specs.base import MACH_LINEAR_LIMIT, SpecError, _Spec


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

    Examples
    --------
    >>> import icecore as ic
    >>> flow = ic.FlowSpec(speed=90.0, aoa_deg=3.0)
    >>> round(flow.freestream[0], 3)
    89.877
    >>> high = ic.FlowSpec.at_altitude(6000.0, speed=150.0)
    >>> 0.4 < high.mach < 0.5, high.density < 0.77
    (True, True)
    """

    speed: float = Field(
        113.0,
        gt=0,
        le=400.0,
        description="free-stream speed, m/s",
    )
    aoa_deg: float = Field(
        5.0,
        ge=-30.0,
        le=30.0,
        description="angle of attack of the free stream, degrees (free stream speed * (cos aoa, 0, sin aoa))",
    )
    density: float = Field(
        0.77,
        ge=0.0,
        le=2.0,
        description="air density, kg/m³",
    )
    gravity: float = Field(
        9.671,
        ge=0.0,
        le=30.0,
        description="gravitational acceleration along -z, m/s²",
    )
    wake_length: float = Field(
        30.0,
        ge=1.0,
        le=1000.0,
        description="length of the Kutta wake, in spans of the modelled surface",
    )
    wake_direction: Literal["chord", "freestream"] = Field(
        "chord",
        description="the wake's direction: 'chord' (along the chord, every angle of attack from one basis) or 'freestream'",
    )
    far_factor: float = Field(
        10.0,
        ge=0.0,
        le=1000.0,
        description="beyond this many panel sizes a panel acts as a point source and doublet, dimensionless (0 disables the switch)",
    )
    core_ratio: float = Field(
        0.1,
        ge=0.0,
        le=1.0,
        description="regularisation core of the field-velocity kernel, as a fraction of each panel's size (0: the bare kernel)",
    )
    solver: Literal["auto", "direct", "iterative"] = Field(
        "auto",
        description="the linear solve: 'direct' (dense LU), 'iterative' (GMRES, matrix-free) or 'auto' (direct up to icecore.flow.linear.MAX_DENSE panels)",
    )
    solver_tol: float = Field(
        1e-10,
        gt=0.0,
        le=1e-3,
        description="GMRES's relative residual tolerance, dimensionless",
    )
    mach: float = Field(
        0.0,
        description="free-stream Mach number, 0 <= mach < 1, dimensionless (0: incompressible; warns above 0.7)",
    )
    cp_rule: Literal["prandtl_glauert", "karman_tsien", "laitone"] = Field(
        "prandtl_glauert",
        description="the pressure coefficient at mach > 0: 'prandtl_glauert', 'karman_tsien' or 'laitone'",
    )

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
        given).  The thesis's 113 m/s at 0.77 kg/m³ is about 4,580 m, M = 0.35.

        Parameters
        ----------
        altitude_m : float
            Geometric altitude, m, in [-5000, 80000].
        speed : float
            Free-stream speed, m/s.
        **fields
            Any other :class:`FlowSpec` field (e.g. ``aoa_deg``), overriding these.

        Returns
        -------
        FlowSpec

        Raises
        ------
        SpecError
            An altitude outside the ISA's range, or a field out of range.
        """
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
