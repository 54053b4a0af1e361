"""Ice pieces that are not flat plates, packed for the kernels: a compact chunk (a sphere),
a rod (a short cylinder) and a disc (docs/physics.md, "Pieces that are not plates").

* Chunk (:class:`~icecore.specs.ChunkSpec`): drag along the relative wind with C_D(Re) of
  a sphere correlation of the ``fluids`` package (Clift, Grace & Weber 1978; Morrison 2013;
  Barati et al. 2014).  ``fluids`` is plain Python, so :func:`sphere_cd_table` tabulates the
  chosen correlation once, at :data:`CD_TABLE_PER_DECADE` points a decade in log10(Re) from
  Re = :data:`~icecore.particle.kernels.aero.RE_STOKES` to 1e6 (the correlations' range),
  and the kernel interpolates linearly in log10(Re); tested against ``fluids`` itself.
* Rod (:class:`~icecore.specs.RodSpec`): the cross-flow principle strip by strip
  (Hoerner 1965 ch. 3; Allen & Perkins, NACA Report 1048), the strip C_D being
  ``cd_cross`` times the finite-length factor :func:`finite_cylinder_factor`; the axial
  drag of a blunt cylinder, :func:`axial_cylinder_cd`.  Both tables are White,
  *Fluid Mechanics* (7th ed., 2011), Table 7.3, after Hoerner.
* Disc (:class:`~icecore.specs.DiscSpec`): the plate's normal-force law on the disc's area
  at its aspect ratio 4/pi, the plate's linear centre-of-pressure law with the diameter as
  the chord, rotary damping.
"""

from __future__ import annotations

import functools

import numpy as np

from icecore.particle.kernels import aero
from icecore.particle.plate import cn_table_arrays, plate_params
from icecore.specs import ChunkSpec, DiscSpec, FlowSpec, PlateSpec, RodSpec, SpecError

__all__ = [
    "CD_TABLE_PER_DECADE",
    "sphere_cd_table",
    "finite_cylinder_factor",
    "axial_cylinder_cd",
    "piece_params",
    "piece_tables",
    "piece_dims",
    "spheroid_inertia_coefficients",
]

#: Points a decade of the tabulated sphere C_D (linear interpolation in log10 Re between
#: them is within 1e-4 of the correlation: tests/unit/test_particle_shapes.py).
CD_TABLE_PER_DECADE = 500
RE_TABLE_MAX = 1e6

# White, Fluid Mechanics (7th ed., 2011), Table 7.3 (after Hoerner): drag of a finite
# circular cylinder in cross flow over that of the infinite one, against L/d, read here
# against d/L so that the infinite cylinder (d/L = 0, factor 1) closes the table.
_FINITE_L_OVER_D = np.array([1.0, 2.0, 5.0, 10.0, 20.0, 40.0])
_FINITE_FACTOR = np.array([0.63, 0.68, 0.74, 0.82, 0.90, 0.98])
# Same table: a blunt circular cylinder in axial flow, C_D on its end area, against L/d.
_AXIAL_L_OVER_D = np.array([0.5, 1.0, 2.0, 4.0, 8.0])
_AXIAL_CD = np.array([1.15, 0.90, 0.85, 0.87, 0.99])


@functools.lru_cache(maxsize=8)
def _sphere_table(law: str) -> tuple[np.ndarray, np.ndarray]:
    import fluids.drag

    f = fluids.drag.drag_sphere_correlations[law][0]
    lo = np.log10(aero.RE_STOKES)
    hi = np.log10(RE_TABLE_MAX)
    x = np.linspace(lo, hi, int(round((hi - lo) * CD_TABLE_PER_DECADE)) + 1)
    cd = np.array([f(float(10.0**v)) for v in x])
    return x, cd


def sphere_cd_table(law: str) -> tuple[np.ndarray, np.ndarray]:
    """The sphere correlation ``law`` of ``fluids.drag`` tabulated for the kernel.

    Parameters
    ----------
    law : str
        One of :data:`icecore.specs.piece.SPHERE_CD_LAWS` (a ``fluids`` method name).

    Returns
    -------
    log10_re : (na,) float64
        log10 of the Reynolds number, from log10(RE_STOKES) to 6.
    cd : (na,) float64
        C_D there, dimensionless.
    """
    x, cd = _sphere_table(law)
    return x.copy(), cd.copy()


def finite_cylinder_factor(l_over_d) -> np.ndarray:
    """Cross-flow drag of a finite circular cylinder over the infinite one's, against its
    length over diameter (White 2011, Table 7.3, after Hoerner): linear in d/L between the
    table's points, 1 at L/d -> infinity; L/d >= 1 (a rod).

    Parameters
    ----------
    l_over_d : float or array
        Length over diameter, >= 1.

    Returns
    -------
    ndarray
        The factor, dimensionless (0.63 at L/d = 1, 0.82 at 10).
    """
    r = 1.0 / np.asarray(l_over_d, dtype=float)
    xs = np.concatenate([[0.0], 1.0 / _FINITE_L_OVER_D[::-1]])
    ys = np.concatenate([[1.0], _FINITE_FACTOR[::-1]])
    return np.interp(r, xs, ys)


def axial_cylinder_cd(l_over_d) -> np.ndarray:
    """C_D on the end area of a blunt circular cylinder in axial flow, against length over
    diameter (White 2011, Table 7.3): linear between the table's points (L/d 0.5 to 8),
    held at the ends.

    Parameters
    ----------
    l_over_d : float or array
        Length over diameter.

    Returns
    -------
    ndarray
        C_D, dimensionless (0.90 at L/d = 1, 0.87 at 4).
    """
    return np.interp(np.asarray(l_over_d, dtype=float), _AXIAL_L_OVER_D, _AXIAL_CD)


def spheroid_inertia_coefficients(fineness) -> tuple[np.ndarray, np.ndarray]:
    """Lamb's added-mass coefficients of a prolate spheroid (Lamb, *Hydrodynamics*, 6th ed.,
    1932, section 373): k1 along the axis, k2 across it.

    Parameters
    ----------
    fineness : float or array
        Length over diameter, > 1.

    Returns
    -------
    k1, k2 : ndarray
        Dimensionless (0.045 and 0.918 at a fineness of 6).
    """
    f = np.asarray(fineness, dtype=float)
    e = np.sqrt(1.0 - 1.0 / (f * f))
    lg = np.log((1.0 + e) / (1.0 - e))
    a0 = 2.0 * (1.0 - e * e) / e**3 * (0.5 * lg - e)
    b0 = 1.0 / (e * e) - (1.0 - e * e) / (2.0 * e**3) * lg
    return a0 / (2.0 - a0), b0 / (2.0 - b0)


def piece_dims(piece) -> tuple[float, float, float]:
    """A piece's (length, width, thickness) as the kernels and footprints carry it.

    Parameters
    ----------
    piece : PlateSpec, ChunkSpec, RodSpec or DiscSpec
        The piece.

    Returns
    -------
    tuple of float
        m: a plate's (L, l, e), a sphere's (d, d, d), a rod's (L, d, d), a disc's (d, d, e).
    """
    return piece.dims


def piece_tables(piece) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The kernel's table arguments of a piece.

    Parameters
    ----------
    piece : PlateSpec, ChunkSpec, RodSpec or DiscSpec
        The piece.

    Returns
    -------
    ta, tb, tcn : ndarray
        A plate's C_N table (:func:`icecore.particle.plate.cn_table_arrays`); a chunk's
        C_D table (``ta`` (na,) log10 Re, ``tb`` (1,) zero, ``tcn`` (na, 1) C_D); a 1 x 1
        dummy for a rod or a disc.
    """
    if isinstance(piece, PlateSpec):
        return cn_table_arrays(piece)
    if isinstance(piece, ChunkSpec):
        x, cd = _sphere_table(piece.cd_law)
        return x.copy(), np.zeros(1), np.ascontiguousarray(cd[:, None])
    return np.zeros(1), np.zeros(1), np.zeros((1, 1))


def _per_piece(piece, n, sizes, masses):
    dims = piece_dims(piece)
    if sizes is None:
        s = np.tile(np.asarray(dims, dtype=float), (n, 1))
    else:
        s = np.asarray(sizes, dtype=np.float64)
        if s.shape != (n, 3):
            raise SpecError(
                f"piece sizes must have shape ({n}, 3) (length, width, thickness); got {s.shape}"
            )
        if not np.all(np.isfinite(s)) or np.any(s <= 0.0):
            raise SpecError("piece sizes must be finite and > 0 m")
        s = s.copy()
    if masses is None:
        if sizes is None:
            m = np.full(n, piece.mass_kg)
        else:
            # the spec's density: the mass scales with the volume
            m = piece.mass_kg * np.prod(s / np.asarray(dims), axis=1)
    else:
        m = np.asarray(masses, dtype=np.float64).reshape(-1)
        if m.shape != (n,):
            raise SpecError(f"piece masses must have shape ({n},); got {m.shape}")
        if not np.all(np.isfinite(m)) or np.any(m <= 0.0):
            raise SpecError("piece masses must be finite and > 0 kg")
    return s, m


def piece_params(piece, flow: FlowSpec, n: int = 1, sizes=None, masses=None) -> np.ndarray:
    """Per-piece kernel parameter vectors (n, N_PARAMS) of any piece spec.

    Parameters
    ----------
    piece : PlateSpec, ChunkSpec, RodSpec or DiscSpec
        The shape, its laws and, unless overridden, its size and mass.
    flow : FlowSpec
        The flow (a plate's spin law is checked against it).
    n : int
        Number of pieces.
    sizes : (n, 3) array, optional
        Per-piece (length, width, thickness), m, as :func:`piece_dims` orders them (a
        chunk's three are its diameter, a rod's (L, d, d), a disc's (d, d, e)).  Without
        ``masses`` the mass scales with the volume.
    masses : (n,) array, optional
        Per-piece mass, kg.

    Returns
    -------
    (n, N_PARAMS) float64

    Raises
    ------
    SpecError
        Sizes or masses that are not positive and finite, or a shape's size rule broken.
    TypeError
        For anything that is not a piece spec.
    """
    n = int(n)
    if isinstance(piece, PlateSpec):
        return plate_params(piece, flow, n, sizes=sizes, masses=masses)
    if not isinstance(piece, (ChunkSpec, RodSpec, DiscSpec)):
        raise TypeError(
            f"piece must be a PlateSpec, ChunkSpec, RodSpec or DiscSpec, not {type(piece).__name__}"
        )
    s, m = _per_piece(piece, n, sizes, masses)
    p = np.zeros((n, aero.N_PARAMS))
    p[:, aero.P_LENGTH] = s[:, 0]
    p[:, aero.P_WIDTH] = s[:, 1]
    p[:, aero.P_THICKNESS] = s[:, 2]
    p[:, aero.P_MASS] = m
    p[:, aero.P_CN_SCALE] = 1.0
    p[:, aero.P_MOMENT_LAW] = aero.MOMENT_NONE
    if isinstance(piece, ChunkSpec):
        d = s[:, 0]
        p[:, aero.P_SHAPE] = aero.SHAPE_CHUNK
        p[:, aero.P_VISCOSITY] = piece.air_viscosity
        p[:, aero.P_IX] = p[:, aero.P_IY] = p[:, aero.P_IZ] = m * d * d / 10.0
    elif isinstance(piece, RodSpec):
        L, d = s[:, 0], s[:, 1]
        if np.any(d > L):
            raise SpecError("rod sizes: diameter must be <= length for every piece")
        p[:, aero.P_SHAPE] = aero.SHAPE_ROD
        p[:, aero.P_CD_CROSS] = piece.cd_cross * finite_cylinder_factor(L / d)
        p[:, aero.P_CD_AXIAL] = axial_cylinder_cd(L / d)
        if piece.munk_moment:
            k1, k2 = spheroid_inertia_coefficients(L / d)
            p[:, aero.P_MUNK] = k2 - k1
        p[:, aero.P_IX] = m * d * d / 8.0
        p[:, aero.P_IY] = p[:, aero.P_IZ] = m * (0.75 * d * d + L * L) / 12.0
    else:
        d, e = s[:, 0], s[:, 2]
        p[:, aero.P_SHAPE] = aero.SHAPE_DISC
        p[:, aero.P_CN_LAW] = aero.CN_SIN if piece.cn_law == "sin" else aero.CN_LINDENBURG
        p[:, aero.P_CN90] = piece.cn90
        p[:, aero.P_CN_SCALE] = piece.cn_scale
        p[:, aero.P_CP_OFFSET] = piece.cp_offset
        p[:, aero.P_MOMENT_LAW] = (
            aero.MOMENT_DAMPING if piece.moment_law == "damping" else aero.MOMENT_NONE
        )
        p[:, aero.P_K] = piece.k_damp
        p[:, aero.P_IX] = p[:, aero.P_IY] = m * (d * d / 16.0 + e * e / 12.0)
        p[:, aero.P_IZ] = m * d * d / 8.0
    return np.ascontiguousarray(p)
