"""Validated input models (pydantic v2), their units and bounds, and TOML load/save.

Every spec validates on construction.  A bad value raises :class:`SpecError` (a
``ValueError``) whose message names the model, the field, the value given and the allowed
range, e.g. ``WingSpec.span = -1.0: must be > 0 m``.  Kernels never see invalid input.

Units are SI; angles are degrees at this surface (names end in ``_deg``).

One module per family, all re-exported here (import from ``icecore.specs``):
:mod:`~icecore.specs.base` (the ``_Spec`` base, :class:`SpecError`, the limits),
:mod:`~icecore.specs.wing`, :mod:`~icecore.specs.flow`, :mod:`~icecore.specs.piece` (the
plate), :mod:`~icecore.specs.shed`, :mod:`~icecore.specs.study` (the study, its sampling
and inlet), :mod:`~icecore.specs.components` (an aircraft's surfaces, fuselages, nacelles
and reference values), :mod:`~icecore.specs.aircraft`, :mod:`~icecore.specs.presets` (the
aircraft presets' fields) and :mod:`~icecore.specs.io` (TOML).
"""

# ruff: noqa: F401 - re-exports: every name of the modules that other modules and tests import

from __future__ import annotations

from icecore.specs.aircraft import AircraftSpec, Component
from icecore.specs.base import (
    _NAME,
    MACH_LINEAR_LIMIT,
    MAX_PANELS,
    MAX_TRAJECTORIES,
    SpecError,
    Vec3,
    _describe,
    _fail,
    _Spec,
)
from icecore.specs.components import (
    FuselageSpec,
    NacelleSpec,
    ReferenceSpec,
    SurfaceSpec,
    _check_position,
    surface_point,
)
from icecore.specs.flow import FlowSpec
from icecore.specs.io import (
    MAX_TOML_BYTES,
    _drop_none,
    dumps_toml,
    load_toml,
    loads_toml,
    save_toml,
)
from icecore.specs.piece import (
    ICE_DENSITY,
    ICE_DENSITY_RANGE,
    PIECE_SPECS,
    ChunkSpec,
    DiscSpec,
    PieceSpec,
    PlateSpec,
    RodSpec,
)
from icecore.specs.shed import SPAN_DISTRIBUTIONS, ShedLineSpec, ShedSpec
from icecore.specs.study import InletSpec, SamplingSpec, SizeSpec, StudySpec
from icecore.specs.wing import THESIS_MESH, WingSpec

__all__ = [
    "SpecError",
    "WingSpec",
    "FlowSpec",
    "PlateSpec",
    "ChunkSpec",
    "RodSpec",
    "DiscSpec",
    "PieceSpec",
    "PIECE_SPECS",
    "ICE_DENSITY",
    "ICE_DENSITY_RANGE",
    "SizeSpec",
    "ShedSpec",
    "ShedLineSpec",
    "SamplingSpec",
    "InletSpec",
    "StudySpec",
    "SurfaceSpec",
    "FuselageSpec",
    "NacelleSpec",
    "ReferenceSpec",
    "AircraftSpec",
    "load_toml",
    "loads_toml",
    "dumps_toml",
    "save_toml",
]
