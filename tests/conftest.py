"""Fixtures shared by the test folders, and the session's background start of the wheel's
checks (``tests/test_wheel.py``).

``small_wing_body``: the small aircraft of the tests (:meth:`AircraftSpec.small_wing_body`,
584 panels united: a 24 x 5 wing on a slim fuselage with one through-flow nacelle), one
object for the session (specs are immutable).
"""

import functools
import importlib.util
import shutil
import tempfile
from pathlib import Path

import pytest

from icecore.specs import AircraftSpec


@pytest.fixture(scope="session")
def small_wing_body() -> AircraftSpec:
    return AircraftSpec.small_wing_body()


def pytest_collection_finish(session) -> None:
    """Start the wheel's build, install and runs outside the clone (:mod:`test_wheel`) in
    the background once the session knows it will check them: they are subprocesses whose
    kernel compilation (one core, minutes) then overlaps the session's own first one."""
    for item in session.items:
        if item.path.name == "test_wheel.py":
            module = item.module
            if module.WANTED and importlib.util.find_spec("build") is not None:
                base = Path(tempfile.mkdtemp(prefix="icecore-wheel-"))
                session.config.add_cleanup(
                    functools.partial(shutil.rmtree, base, ignore_errors=True)
                )
                module.start_outside(base)
            return
