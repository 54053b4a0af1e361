"""Ice pieces (flat plates, chunks, rods, discs) flown as 6-DOF rigid bodies through the panel
flow (docs/physics.md sections 3-4)."""

from icecore.particle.plate import (
    THICKNESS_RATIO_LIMIT,
    centre_of_pressure,
    check_plate_for_flow,
    normal_force_coefficient,
    parse_cn_table,
    plate_params,
)
from icecore.particle.shapes import piece_dims, piece_params, piece_tables
from icecore.particle.trajectory import (
    DEFAULT_DT,
    OUTCOME_CODES,
    OUTCOME_NAMES,
    BatchResult,
    Crossing,
    Trajectory,
    euler_to_quaternion,
    quaternion_to_euler,
    simulate_batch,
    simulate_trajectory,
)
from icecore.warmup import warmup

__all__ = [
    "DEFAULT_DT",
    "OUTCOME_CODES",
    "OUTCOME_NAMES",
    "THICKNESS_RATIO_LIMIT",
    "BatchResult",
    "Crossing",
    "Trajectory",
    "centre_of_pressure",
    "check_plate_for_flow",
    "euler_to_quaternion",
    "normal_force_coefficient",
    "parse_cn_table",
    "piece_dims",
    "piece_params",
    "piece_tables",
    "plate_params",
    "quaternion_to_euler",
    "simulate_batch",
    "simulate_trajectory",
    "warmup",
]
