"""Random initial conditions of the released pieces (PHYSICS.md section 5, thesis 2.3).

Piece ``i`` of a study always draws from its own stream,
``SeedSequence(seed, spawn_key=(i,))`` (the i-th child of ``SeedSequence(seed).spawn``),
and always draws the same fourteen numbers in the same order, whatever the options: the
footprint of piece i is then bitwise the same for any thread count, chunk size or number of
Dask workers, and switching an optional random input on does not reshuffle the others.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from icecore.geometry.components import fuselage_surface_point, surface_leading_edge
from icecore.geometry.wing import leading_edge
from icecore.specs import FuselageSpec, StudySpec

__all__ = ["InitialConditions", "shed_point", "release_points", "sample"]

N_DRAWS = 14  # 3 angles, 3 velocity components, span jitter, size jitter, 3 spin rates, 3 for randi


@dataclass(frozen=True)
class InitialConditions:
    """Per-piece initial state, arrays of length n (or (n, 3)).

    Attributes
    ----------
    piece : (n,) int64
        Piece indices in the study.
    position, velocity : (n, 3) float64
        Release point (m) and inertial velocity (m/s).
    euler_deg : (n, 3) float64
        Roll, pitch, yaw (aerospace Z-Y-X), degrees.
    omega : (n, 3) float64
        Body rates, rad/s.
    sizes : (n, 3) float64
        Plate length, width, thickness, m.
    masses : (n,) float64
        Plate mass, kg (scaled with the volume when the size is jittered).
    """

    piece: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    euler_deg: np.ndarray
    omega: np.ndarray
    sizes: np.ndarray
    masses: np.ndarray


def _leading_edge(spec: StudySpec, y: float) -> np.ndarray:
    """The leading edge at span station ``y`` of the wing, or on an aircraft of the
    surface ``shed.surface`` (in the aircraft frame)."""
    if spec.aircraft is None:
        return leading_edge(spec.wing, y).copy()
    surface, image = spec.shed_surface
    return surface_leading_edge(surface, y, image)


def shed_point(spec: StudySpec) -> np.ndarray:
    """Release point: the leading edge at ``shed.span_y`` (of the wing, or of the aircraft's
    surface ``shed.surface``), moved ``shed.offset`` upstream (-x); on an aircraft's
    fuselage its surface at ``shed.station_x``, ``shed.angle_deg``, moved ``shed.offset``
    out along the normal; or ``shed.point``."""
    shed = spec.shed
    if spec.aircraft is not None:
        if shed.point is not None:
            return np.array(shed.point, dtype=float)
        body = spec.shed_component
        if isinstance(body, FuselageSpec):
            p, n = fuselage_surface_point(body, shed.station_x, shed.angle_deg or 0.0)
            return p + shed.offset * n
    p = _leading_edge(spec, shed.span_y)
    p[0] -= shed.offset
    return p


def release_points(spec: StudySpec) -> np.ndarray:
    """(k, 3) m: the shed point and, with a span jitter, the release points at both ends of
    the jittered span range (what :func:`icecore.montecarlo.runner.check_release` tests)."""
    pts = [shed_point(spec)]
    for y in spec.release_y_range if spec.sampling.span_jitter > 0 else ():
        p = _leading_edge(spec, y)
        p[0] -= spec.shed.offset
        pts.append(p)
    return np.array(pts)


def field_region(spec: StudySpec) -> dict:
    """Where the study's pieces start, as :meth:`FlowSolution.fast_field` plans its grids
    around it: the release span stations of a wing (``y_range``), the release points on an
    aircraft (``release``).  A function of the spec alone, so every chunk, worker and
    resumed run builds the same field."""
    if spec.aircraft is None:
        return {"y_range": spec.release_y_range}
    return {"release": release_points(spec)}


def _draws(seed: int, pieces: np.ndarray) -> np.ndarray:
    out = np.empty((len(pieces), N_DRAWS))
    for k, i in enumerate(pieces):
        rng = np.random.Generator(
            np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(int(i),)))
        )
        out[k] = rng.random(N_DRAWS)
    return out


def sample(spec: StudySpec, start: int, stop: int) -> InitialConditions:
    """Initial conditions of pieces ``start .. stop - 1`` of the study."""
    pieces = np.arange(start, stop, dtype=np.int64)
    u = _draws(spec.seed, pieces)
    s = spec.sampling
    if s.recipe == "uniform":
        angles = (2.0 * u[:, 0:3] - 1.0) * s.angle_range_deg
    else:
        # the thesis's MATLAB (R - 0.5) * randi(180), randi(180) an integer in 1..180:
        # not uniform (it piles up near 0)
        k = np.floor(u[:, 11:14] * 180.0) + 1.0
        angles = (u[:, 0:3] - 0.5) * k
    velocity = s.speed_max * u[:, 3:6]
    n = len(pieces)
    base = shed_point(spec)
    position = np.repeat(base[None, :], n, axis=0)
    if s.span_jitter > 0:
        dy = (2.0 * u[:, 6] - 1.0) * s.span_jitter
        ys = spec.shed.span_y + dy  # StudySpec keeps span_y +- span_jitter on the wing
        for k in range(n):
            p = _leading_edge(spec, ys[k])
            position[k] = (p[0] - spec.shed.offset, p[1], p[2])
    plate = spec.plate
    scale = 1.0 + (2.0 * u[:, 7] - 1.0) * s.size_jitter
    sizes = np.column_stack([plate.length * scale, plate.width * scale, plate.thickness * scale])
    omega = (2.0 * u[:, 8:11] - 1.0) * s.spin_max
    masses = plate.mass_kg * scale**3
    return InitialConditions(pieces, position, velocity, angles, omega, sizes, masses)
