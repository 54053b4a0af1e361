"""Nested uniform grid levels as the kernels read them (:class:`Grids`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Grids:
    """Nested uniform grid levels (see :func:`icecore.flow.kernels.tables.grid_lookup`)."""

    origin: np.ndarray
    h: np.ndarray
    shape: np.ndarray
    node_off: np.ndarray
    cell_off: np.ndarray
    values: np.ndarray
    flags: np.ndarray

    def args(self) -> tuple:
        return (
            self.origin,
            self.h,
            self.shape,
            self.node_off,
            self.cell_off,
            self.values,
            self.flags,
        )

    @classmethod
    def empty(cls) -> Grids:
        return cls(
            np.zeros((0, 3)),
            np.zeros(0),
            np.zeros((0, 3), dtype=np.int64),
            np.zeros(0, dtype=np.int64),
            np.zeros(0, dtype=np.int64),
            np.zeros((0, 3)),
            np.zeros(0, dtype=np.uint8),
        )

    @property
    def nbytes(self) -> int:
        return int(self.values.nbytes + self.flags.nbytes)
