"""rowpilot.ik / fk / paper_eds: shapes and dtypes, the rigid-body identity
against forward kinematics, the EDS table the CLI prints, bad input."""

import math

import numpy as np
import pytest

import json
import os

import rowpilot
from conftest import ROOT, run_cli


def test_a_profile_loads_and_a_bad_one_names_the_file(prototype, tmp_path):
    assert prototype.name == "paper_prototype"
    assert prototype.wheelbase_m == pytest.approx(0.5)
    assert prototype.track_m == pytest.approx(0.44)
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\ngeometry: [1, 2\n")
    with pytest.raises(rowpilot.BadInput, match="bad.yaml"):
        rowpilot.Vehicle.load(bad)
    with pytest.raises(rowpilot.Error):
        rowpilot.Vehicle.load(tmp_path / "missing.yaml")
    # A name that is not UTF-8 text (it goes into every trajectory file); a file name that is not either.
    latin = tmp_path / "latin.yaml"
    latin.write_bytes((ROOT / "examples/vehicles/paper_prototype.yaml").read_bytes().replace(b"name: paper_prototype", b"name: prototype_\xe9"))
    with pytest.raises(rowpilot.BadInput, match="name: not UTF-8 text"):
        rowpilot.Vehicle.load(latin)
    with pytest.raises(rowpilot.BadInput, match="\ufffd.yaml"):
        rowpilot.Vehicle.load(os.fsencode(tmp_path) + b"/\xff.yaml")


def test_ik_then_fk_gives_the_twist_back_without_scrub(prototype):
    rng = np.random.default_rng(20261218)
    n = 2000
    twists = np.column_stack([rng.uniform(-1.0, 1.0, n), rng.uniform(-0.3, 0.3, n), rng.uniform(-1.0, 1.0, n)])
    angles, speeds, ok = rowpilot.ik(prototype, twists)
    assert angles.shape == (n, 4) and speeds.shape == (n, 4) and ok.shape == (n,)
    assert angles.dtype == np.float64 and ok.dtype == np.bool_
    assert ok.sum() > n // 2
    back, residual = rowpilot.fk(prototype, angles[ok], speeds[ok])
    assert back.shape == (ok.sum(), 3)
    # The wheel speed limit may scale a twist down, keeping its direction (ICR).
    scale = np.linalg.norm(back, axis=1) / np.linalg.norm(twists[ok], axis=1)
    np.testing.assert_allclose(back, twists[ok] * scale[:, None], atol=1e-9)
    assert np.all(residual < 1e-9)
    # Infeasible rows (beyond the steering range) stop the wheels.
    assert np.all(speeds[~ok] == 0.0)


def test_the_eds_table_of_the_readme(prototype):
    # rowpilot eds --mode counter-phase --speed 2.778 --steer 15: the exact kinematics' twist.
    delta = math.radians(15.0)
    omega = 2.778 * 2.0 * math.tan(delta) / prototype.wheelbase_m
    angles, speeds, ok = rowpilot.ik(prototype, [[2.778, 0.0, omega]])
    assert ok[0]
    np.testing.assert_allclose(np.degrees(angles[0]), [19.322, 12.234, -19.322, -12.234], atol=5e-4)
    np.testing.assert_allclose(speeds[0], [2.2497, 3.5128, 2.2497, 3.5128], atol=5e-5)
    paper = rowpilot.paper_eds(prototype, 2.778, delta, delta)
    np.testing.assert_allclose(paper["speeds_mps"], [2.7991, 2.7674, 2.7991, 2.7674], atol=5e-5)
    assert rowpilot.paper_eds(prototype, 2.778, delta, 0.0) is None  # eq. (1) is undefined
    with pytest.raises(rowpilot.BadInput, match="finite"):
        rowpilot.paper_eds(prototype, math.nan, delta, delta)
    with pytest.raises(rowpilot.BadInput, match="speed_mps"):
        rowpilot.paper_eds(prototype, "fast", delta, delta)


def test_the_eds_table_is_the_clis(prototype):
    # rowpilot eds --mode counter-phase --speed 2.778 --steer 15 --model both --format json: both mappings, unrounded.
    printed = run_cli("eds", "--vehicle", ROOT / "examples/vehicles/paper_prototype.yaml", "--mode", "counter-phase", "--speed", "2.778",
                      "--steer", "15", "--model", "both", "--format", "json")
    exact, paper = (json.loads(line) for line in printed.splitlines())
    wheels = ("fl", "fr", "rl", "rr")
    t = exact["twist"]
    angles, speeds, ok = rowpilot.ik(prototype, [[t["vx_mps"], t["vy_mps"], t["omega_radps"]]])
    assert ok[0] and exact["feasible"]
    np.testing.assert_allclose(np.degrees(angles[0]), [exact["wheels"][w]["angle_deg"] for w in wheels], rtol=1e-12)
    np.testing.assert_allclose(speeds[0], [exact["wheels"][w]["speed_mps"] for w in wheels], rtol=1e-12)
    delta = math.radians(15.0)
    mine = rowpilot.paper_eds(prototype, 2.778, delta, delta)
    np.testing.assert_allclose(mine["speeds_mps"], [paper["wheels"][w]["speed_mps"] for w in wheels], rtol=1e-12)
    np.testing.assert_allclose(np.degrees(mine["angles_rad"]), [paper["wheels"][w]["angle_deg"] for w in wheels], rtol=1e-12)


def test_arrays_of_the_wrong_shape_are_bad_input(prototype):
    with pytest.raises(rowpilot.BadInput, match="n x 3"):
        rowpilot.ik(prototype, np.zeros((5, 2)))
    with pytest.raises(rowpilot.BadInput, match="n x 3"):
        rowpilot.ik(prototype, [["a", "b", "c"]])
    # Lists and other dtypes are arrays.
    np.testing.assert_array_equal(rowpilot.ik(prototype, np.ones((2, 3), dtype=np.float32))[0], rowpilot.ik(prototype, [[1, 1, 1]] * 2)[0])
    with pytest.raises(rowpilot.BadInput, match="as many rows"):
        rowpilot.fk(prototype, np.zeros((5, 4)), np.zeros((4, 4)))
    angles, speeds, ok = rowpilot.ik(prototype, [[math.nan, 0.0, 0.0]])
    assert not ok[0]
    # A finite twist whose squares overflow is scaled to the drive's limit, not NaN.
    angles, speeds, ok = rowpilot.ik(prototype, [[1e308, 0.0, 0.0]])
    assert ok[0] and np.all(np.isfinite(speeds))
