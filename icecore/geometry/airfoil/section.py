"""The airfoil section: :class:`Airfoil` (a closed unit-chord contour in Selig order, see
:mod:`icecore.geometry.airfoil`), its error type, the input limits, chordwise stations and
the small helpers the generators, readers and resampler share, and the contour spline
(:class:`_ContourSpline`, used for the thickness and by :func:`.resample.resample`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize_scalar

MAX_DAT_BYTES = 200_000
"""Largest ``.dat`` text accepted, bytes (UTF-8).  Real files are < 20 kB."""
MAX_DAT_POINTS = 5000
"""Most coordinate points accepted from a file or coordinate list."""
MIN_DAT_POINTS = 10
"""Fewest points that still describe both surfaces and a rounded nose."""
MAX_TE_GAP = 0.02
"""Largest trailing-edge gap, in chords, that is closed rather than rejected."""
MAX_N_PER_SIDE = 2500
"""Most panels per surface from the generators and :func:`resample` (5001 nodes)."""
FRAME_TOL = 2e-3
"""A file whose TE midpoint is within this of (1, 0) and whose minimum x is within this
of 0 is taken to be in its own chord frame already and is not rotated (chords)."""

Spacing = Literal["cosine", "nose", "uniform"]

# How far x may step backwards along a surface (chords) before the surface is taken to
# double back; allows for round-off in files written through a rotation.
_MONO_TOL = 1e-6
_BISECT_ITERS = 64


class AirfoilError(ValueError):
    """Airfoil input that cannot be used; the message says what and, for files, where."""


# ======================================================================================
# The section
# ======================================================================================
@dataclass(frozen=True, eq=False, repr=False)
class Airfoil:
    """A closed airfoil contour of unit chord in Selig order (see the module docstring).

    Parameters
    ----------
    name : str
        Label, e.g. ``"NACA0012"`` or a file's header line.
    x, z : numpy.ndarray
        Node coordinates, chords, shape (N,), TE -> upper -> LE -> lower -> TE with
        ``x[0] == x[-1]`` and ``z[0] == z[-1]``.  Stored as read-only float64 copies.

    Raises
    ------
    AirfoilError
        If the arrays differ in shape, hold fewer than 4 nodes or non-finite values, the
        contour is not closed, or it runs clockwise.

    Notes
    -----
    The constructor checks only what is cheap; unit chord, LE at the origin and a
    non-self-intersecting contour are guaranteed by this module's builders
    (:func:`naca4`, :func:`naca5`, :func:`parse_dat`, :func:`from_coordinates`,
    :func:`resample`), not re-checked here.
    """

    name: str
    x: np.ndarray
    z: np.ndarray

    def __post_init__(self) -> None:
        x = np.array(self.x, dtype=float)
        z = np.array(self.z, dtype=float)
        if x.ndim != 1 or x.shape != z.shape:
            raise AirfoilError(
                f"Airfoil {self.name!r}: x and z must be 1-D arrays of equal length, "
                f"got shapes {x.shape} and {z.shape}"
            )
        if x.size < 4:
            raise AirfoilError(f"Airfoil {self.name!r}: needs at least 4 nodes, got {x.size}")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(z))):
            raise AirfoilError(f"Airfoil {self.name!r}: coordinates must be finite (no NaN or inf)")
        if x[0] != x[-1] or z[0] != z[-1]:
            raise AirfoilError(
                f"Airfoil {self.name!r}: contour is open; the first and last node "
                f"must be the same TE point, got ({x[0]}, {z[0]}) and ({x[-1]}, {z[-1]})"
            )
        if _signed_area(x, z) <= 0.0:
            raise AirfoilError(
                f"Airfoil {self.name!r}: nodes must run TE -> upper -> LE -> lower -> TE "
                "(counter-clockwise, positive shoelace area)"
            )
        x.setflags(write=False)
        z.setflags(write=False)
        object.__setattr__(self, "name", str(self.name))
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "z", z)

    def __repr__(self) -> str:
        return f"Airfoil(name={self.name!r}, n_nodes={self.x.size})"

    @property
    def n_nodes(self) -> int:
        """Number of nodes, the closing TE node included."""
        return int(self.x.size)

    @property
    def le_index(self) -> int:
        """Index of the LE node: the node of minimum x (the first one on a tie)."""
        return int(np.argmin(self.x))

    @property
    def upper(self) -> tuple[np.ndarray, np.ndarray]:
        """Upper surface ``(x, z)``, LE to TE, chords (read-only views)."""
        k = self.le_index
        return self.x[k::-1], self.z[k::-1]

    @property
    def lower(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower surface ``(x, z)``, LE to TE, chords (read-only views)."""
        k = self.le_index
        return self.x[k:], self.z[k:]

    @property
    def area(self) -> float:
        """Signed (shoelace) area enclosed by the contour, chords²; > 0 in Selig order."""
        return _signed_area(self.x, self.z)

    @property
    def thickness_max(self) -> float:
        """Largest thickness, chords, measured along z (perpendicular to the chord line)."""
        return self._thickness[0]

    @property
    def thickness_max_x(self) -> float:
        """Chordwise position of :attr:`thickness_max`, chords."""
        return self._thickness[1]

    @cached_property
    def _thickness(self) -> tuple[float, float]:
        # On the interpolated surfaces, not the nodes, so the value does not depend on where
        # the nodes happen to fall.
        spl = _ContourSpline(self.x, self.z, self.name)
        span = spl.x_te - spl.x_le

        def thick(xs: np.ndarray) -> np.ndarray:
            xt = spl.x_le + xs * span
            return spl.z_upper(xt) - spl.z_lower(xt)

        xs = stations(400, "cosine")
        t = thick(xs)
        k = int(np.argmax(t))
        lo, hi = xs[max(k - 1, 0)], xs[min(k + 1, xs.size - 1)]
        res = minimize_scalar(
            lambda u: -float(thick(np.array([u]))[0]),
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-10},
        )
        x_best, t_best = (
            (float(res.x), -float(res.fun)) if -res.fun > t[k] else (float(xs[k]), float(t[k]))
        )
        return t_best, spl.x_le + x_best * span


# ======================================================================================
# Shared helpers
# ======================================================================================
def _signed_area(x: np.ndarray, z: np.ndarray) -> float:
    return 0.5 * float(np.sum(x * np.roll(z, -1) - np.roll(x, -1) * z))


def _check_n(n_per_side: int) -> int:
    if isinstance(n_per_side, bool):
        raise AirfoilError(f"n_per_side = {n_per_side!r}: must be an integer")
    try:
        n = int(n_per_side)
    except (TypeError, ValueError):
        raise AirfoilError(f"n_per_side = {n_per_side!r}: must be an integer") from None
    if n != n_per_side or not 2 <= n <= MAX_N_PER_SIDE:
        raise AirfoilError(
            f"n_per_side = {n_per_side!r}: must be an integer in [2, {MAX_N_PER_SIDE}]"
        )
    return n


def stations(n_per_side: int, spacing: Spacing = "cosine") -> np.ndarray:
    """Chordwise stations 0 = x_0 < ... < x_n = 1 for ``n_per_side`` panels per surface.

    Parameters
    ----------
    n_per_side : int
        Panels per surface, 2 .. ``MAX_N_PER_SIDE``.
    spacing : {"cosine", "nose", "uniform"}
        ``"cosine"``: ``x_i = (1 - cos(pi i / n)) / 2``, dense at the LE and TE where the
        surface curvature and the pressure gradients are largest; ``"nose"``:
        ``x_i = 1 - cos(pi i / (2 n))``, dense at the LE only (its first panels are 1/sqrt(2)
        of the cosine ones in arc length, for flows probed next to the nose), near uniform
        at the TE; ``"uniform"``: ``i / n``.

    Returns
    -------
    numpy.ndarray
        Shape (n_per_side + 1,), chords, with the end points exactly 0 and 1.
    """
    n = _check_n(n_per_side)
    i = np.arange(n + 1, dtype=float)
    if spacing == "cosine":
        xs = 0.5 * (1.0 - np.cos(np.pi * i / n))
    elif spacing == "nose":
        xs = 1.0 - np.cos(0.5 * np.pi * i / n)
    elif spacing == "uniform":
        xs = i / n
    else:
        raise AirfoilError(f"spacing = {spacing!r}: must be 'cosine', 'nose' or 'uniform'")
    xs[0], xs[-1] = 0.0, 1.0
    return xs


def _bisect(f: Callable[[np.ndarray], np.ndarray], lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Root of f between ``lo`` (f <= 0) and ``hi`` (f >= 0), elementwise.

    Bisection rather than Newton: near the LE dx/ds -> 0, where Newton steps blow up, and
    64 halvings of a unit bracket reach round-off for every station at once.
    """
    lo = np.array(lo, dtype=float)
    hi = np.array(hi, dtype=float)
    for _ in range(_BISECT_ITERS):
        mid = 0.5 * (lo + hi)
        pos = f(mid) > 0.0
        hi = np.where(pos, mid, hi)
        lo = np.where(pos, lo, mid)
    return 0.5 * (lo + hi)


def _assemble(xs: np.ndarray, z_up: np.ndarray, z_lo: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Selig-ordered contour from surfaces given LE -> TE at the shared stations ``xs``."""
    x = np.concatenate([xs[::-1], xs[1:]])
    z = np.concatenate([z_up[::-1], z_lo[1:]])
    return x, z


# A node within this (relative to the chord) of the spline's minimum x is taken as the LE.
_LE_SNAP = 1e-8


class _ContourSpline:
    """Cubic splines x(s), z(s) through a closed Selig contour, s = cumulative chord length.

    One spline over both surfaces, rather than one per surface, keeps the nose smooth
    (the LE is an interior point of the curve); the TE corner is the two free ends.
    """

    def __init__(self, x: np.ndarray, z: np.ndarray, name: str = ""):
        seg = np.hypot(np.diff(x), np.diff(z))
        if np.any(seg <= 0.0):
            k = int(np.flatnonzero(seg <= 0.0)[0])
            raise AirfoilError(f"{name or 'airfoil'}: duplicate consecutive nodes {k} and {k + 1}")
        s = np.concatenate([[0.0], np.cumsum(seg)])
        self.s = s
        self.fx = CubicSpline(s, x)
        self.fz = CubicSpline(s, z)
        self.name = name or "airfoil"
        i = int(np.argmin(x))
        if i == 0 or i == x.size - 1:
            raise AirfoilError(
                f"{self.name}: the minimum-x node is the TE node; not a Selig contour"
            )
        lo, hi = s[i - 1], s[i + 1]
        roots = self.fx.derivative().roots(extrapolate=False)
        cands = np.concatenate([[lo, s[i], hi], roots[(roots > lo) & (roots < hi)]])
        s_le = float(cands[np.argmin(self.fx(cands))])
        # The nose is ill-conditioned: x is quadratic in s there, so a 1e-9 c dip of the
        # spline between nodes moves its minimum ~5e-6 c along the nose.  A node that close
        # to the minimum is the LE, which makes resampling a resampled section a no-op.
        if x[i] - float(self.fx(s_le)) <= _LE_SNAP * (x[0] - x[i]):
            s_le = float(s[i])
        self.s_le = s_le
        self.x_le = float(self.fx(self.s_le))
        self.z_le = float(self.fz(self.s_le))
        self.x_te = float(x[0])
        self.z_te = float(z[0])
        self._check_monotonic()

    def _check_monotonic(self) -> None:
        # Between-node samples too: the spline, not just the nodes, must not double back, or
        # a station would have two candidate points on one surface.
        frac = np.linspace(0.0, 1.0, 5)[:-1]
        ss = (self.s[:-1, None] + frac[None, :] * np.diff(self.s)[:, None]).ravel()
        ss = np.sort(np.concatenate([ss, [self.s_le, self.s[-1]]]))
        xx = self.fx(ss)
        up = xx[ss <= self.s_le][::-1]  # LE -> TE
        lo = xx[ss >= self.s_le]
        for label, seq in (("upper", up), ("lower", lo)):
            back = np.maximum.accumulate(seq) - seq
            if back.max() > _MONO_TOL:
                raise AirfoilError(
                    f"{self.name}: the {label} surface doubles back in x "
                    f"(by {back.max():.2e} chord); each surface must run "
                    "monotonically from the LE to the TE"
                )

    def _solve(self, xt: np.ndarray, upper: bool) -> np.ndarray:
        xt = np.clip(np.asarray(xt, dtype=float), self.x_le, self.x_te)
        end = 0.0 if upper else self.s[-1]
        return _bisect(
            lambda s: self.fx(s) - xt, np.full(xt.shape, self.s_le), np.full(xt.shape, end)
        )

    def z_upper(self, xt: np.ndarray) -> np.ndarray:
        return self.fz(self._solve(xt, True))

    def z_lower(self, xt: np.ndarray) -> np.ndarray:
        return self.fz(self._solve(xt, False))
