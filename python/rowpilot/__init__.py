"""rowpilot: trajectory planning and tracking for 4WIS/4WID crop-row robots.

The compiled module rowpilot._rowpilot does the work; this layer names it and
adds what reads better in Python (docs/python.md).
"""

import json
import os
import tempfile

import numpy as np

from ._rowpilot import (  # noqa: F401
    BadInput,
    Error,
    Field,
    Infeasible,
    LinkError,
    Trajectory,
    Vehicle,
    fk,
    ik,
    paper_eds,
)
from ._rowpilot import _plan

__all__ = ["BadInput", "Error", "Field", "Infeasible", "LinkError", "Trajectory", "Vehicle", "fk", "ik", "paper_eds", "plan"]

# The trajectory's columns (docs/formats.md, "Trajectory") as a numpy dtype.
TRAJECTORY_DTYPE = np.dtype(
    [
        ("t_s", "f8"),
        ("s_m", "f8"),
        ("x_m", "f8"),
        ("y_m", "f8"),
        ("heading_rad", "f8"),
        ("curvature_1pm", "f8"),
        ("crab_rad", "f8"),
        ("speed_mps", "f8"),
        ("yaw_rate_radps", "f8"),
        ("direction", "U7"),
        ("mode", "U13"),
        ("kind", "U10"),
        ("lane", "i4"),
    ]
)


def plan(field, **options):
    """Plans every lane of `field` (a Field loaded for its vehicle) as
    `rowpilot plan` does, smoothed unless smooth=False. Options, as the CLI's:
    pattern, headland_mode, reverse, max_reverse_m, seed, lane_speed_mps,
    transition_speed_mps, ompl_budget, transit_budget, allow_partial, smooth.
    Raises BadInput for a bad option, Infeasible when a lane cannot be reached."""
    return _plan(field, **options)


def _to_numpy(self):
    """The samples as a structured array with the documented column names."""
    doc = json.loads(self.to_json())
    columns = doc["columns"]
    if columns != list(TRAJECTORY_DTYPE.names):
        raise Error("trajectory columns " + str(columns) + " differ from " + str(TRAJECTORY_DTYPE.names))
    return np.array([tuple(row) for row in doc["samples"]], dtype=TRAJECTORY_DTYPE)


def _save(self, path):
    """Writes the trajectory JSON atomically (a temporary file, then a rename)."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".rowpilot-", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(self.to_json())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


Trajectory.to_numpy = _to_numpy
Trajectory.save = _save
