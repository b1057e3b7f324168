"""The package under test is the one the build put in build/<preset>/python
(ROWPILOT_PYTHON_DIR), or the installed one."""

import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
if os.environ.get("ROWPILOT_PYTHON_DIR"):
    sys.path.insert(0, os.environ["ROWPILOT_PYTHON_DIR"])


@pytest.fixture(scope="session")
def prototype():
    import rowpilot

    return rowpilot.Vehicle.load(ROOT / "examples/vehicles/paper_prototype.yaml")


def cli_path():
    """The rowpilot executable the tests compare with: ROWPILOT_CLI, or the ci build's."""
    path = pathlib.Path(os.environ.get("ROWPILOT_CLI", ROOT / "build/ci/bin/rowpilot"))
    if not path.exists():
        pytest.skip("no rowpilot executable at %s (set ROWPILOT_CLI)" % path)
    return path


def run_cli(*args):
    """Runs rowpilot with `args`; its stdout, or a failure with its stderr."""
    r = subprocess.run([cli_path(), *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 0, "rowpilot %s: exit %d\n%s" % (" ".join(map(str, args)), r.returncode, r.stderr)
    return r.stdout
