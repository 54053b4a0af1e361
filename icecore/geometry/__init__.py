"""Geometry: airfoils, wing and body meshes, imported meshes and mesh checks."""

from icecore.geometry.checks import check_watertight, winding_numbers
from icecore.geometry.meshfile import read_mesh

__all__ = ["check_watertight", "read_mesh", "winding_numbers"]
