"""The package under test is the one the build put in build/<preset>/python
(ROWPILOT_PYTHON_DIR), or the installed one."""

import os
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
if os.environ.get("ROWPILOT_PYTHON_DIR"):
    sys.path.insert(0, os.environ["ROWPILOT_PYTHON_DIR"])


@pytest.fixture(scope="session")
def prototype():
    import rowpilot

    return rowpilot.Vehicle.load(ROOT / "examples/vehicles/paper_prototype.yaml")
