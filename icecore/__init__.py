"""icecore: where ice shed from a wing goes.

A 3D panel method for the flow, Numba-jitted 6-DOF flat-plate trajectories, Monte-Carlo
footprint statistics.  The public API is re-exported here (``__all__``).
"""

from __future__ import annotations

from importlib import import_module

from icecore import geometry
from icecore._version import __version__
from icecore.flow.basis import FlowBasis, flow_basis
from icecore.flow.solution import FlowSolution
from icecore.flow.solver import solve_flow
from icecore.geometry import bodies
from icecore.geometry.mesh import MeshError, PanelMesh
from icecore.specs import (
    AircraftSpec,
    ChunkSpec,
    DiscSpec,
    FlowSpec,
    FuselageSpec,
    InletSpec,
    NacelleSpec,
    PlateSpec,
    ReferenceSpec,
    RodSpec,
    SamplingSpec,
    ShedLineSpec,
    ShedSpec,
    SizeSpec,
    SpecError,
    StudySpec,
    SurfaceSpec,
    WingSpec,
    load_toml,
    save_toml,
)

# Registers the notebook reprs and StudyResult.plot of the lower layers' objects in
# icecore._hooks (those layers never import icecore.ui.display); it imports nothing heavy.
from icecore.ui import display as _display  # noqa: F401

# Bound eagerly: the function shares its module's name, and a lazy binding would lose to the
# submodule attribute Python sets on the package when anything imports icecore.warmup
# (``ic.warmup`` would then be the module).  The module imports nothing heavy.
from icecore.warmup import warmup  # noqa: E402

# Names whose modules import the particle and Monte-Carlo layers, loaded on first use so
# `import icecore` stays quick and compiles no kernels.
_LAZY = {
    "simulate_trajectory": "icecore.particle.trajectory",
    "simulate_batch": "icecore.particle.trajectory",
    "Trajectory": "icecore.particle.trajectory",
    "run_study": "icecore.montecarlo.runner",
    "StudyResult": "icecore.montecarlo.runner",
    "load_study": "icecore.montecarlo.runner",
    "stats": "icecore.stats",
}


def __getattr__(name: str):
    if name in _LAZY:
        module = import_module(_LAZY[name])
        value = getattr(module, name) if hasattr(module, name) and name != "stats" else module
        globals()[name] = value
        return value
    raise AttributeError(f"module 'icecore' has no attribute {name!r}")


__all__ = [
    "__version__",
    "FlowSolution",
    "solve_flow",
    "FlowBasis",
    "flow_basis",
    "bodies",
    "geometry",
    "MeshError",
    "PanelMesh",
    "FlowSpec",
    "InletSpec",
    "PlateSpec",
    "ChunkSpec",
    "RodSpec",
    "DiscSpec",
    "SizeSpec",
    "SamplingSpec",
    "ShedSpec",
    "ShedLineSpec",
    "SpecError",
    "StudySpec",
    "WingSpec",
    "AircraftSpec",
    "SurfaceSpec",
    "FuselageSpec",
    "NacelleSpec",
    "ReferenceSpec",
    "load_toml",
    "save_toml",
    "warmup",
    *_LAZY,
]
