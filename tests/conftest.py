"""Fixtures shared by the test folders.

``small_wing_body``: the small aircraft of the tests (:meth:`AircraftSpec.small_wing_body`,
584 panels united: a 24 x 5 wing on a slim fuselage with one through-flow nacelle), one
object for the session (specs are immutable).
"""

import pytest

from icecore.specs import AircraftSpec


@pytest.fixture(scope="session")
def small_wing_body() -> AircraftSpec:
    return AircraftSpec.small_wing_body()
