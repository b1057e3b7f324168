"""rowpilot.Field / plan / Trajectory: the example field planned as the CLI
plans it, saved and loaded back, as numpy and as GeoJSON; bad options."""

import subprocess

import numpy as np
import pytest

import rowpilot
from conftest import ROOT


@pytest.fixture(scope="module")
def example(prototype):
    return rowpilot.Field.load(ROOT / "examples/fields/example_local.geojson", prototype)


def test_the_field_and_its_geo_interface(example):
    assert example.lane_ids == ["lane-001", "lane-002", "lane-003"]
    geo = example.__geo_interface__
    assert geo["type"] == "FeatureCollection"
    kinds = [f["properties"]["kind"] for f in geo["features"]]
    assert kinds.count("lane") == 3 and kinds.count("boundary") == 1 and "row" in kinds


def test_plan_save_load_round_trip_and_numpy(example, tmp_path):
    t = rowpilot.plan(example, seed=1)
    a = t.to_numpy()
    assert a.dtype == rowpilot.TRAJECTORY_DTYPE and len(a) == len(t)
    assert np.all(np.diff(a["t_s"]) >= 0) and a["t_s"][-1] == pytest.approx(t.duration_s)
    assert set(a["kind"]) == {"lane", "transition"}
    path = tmp_path / "plan.json"
    t.save(path)
    back = rowpilot.Trajectory.load(path)
    assert back.to_json() == t.to_json()
    assert not list(tmp_path.glob(".rowpilot-*"))  # no temporary left


def test_the_plan_is_the_clis(example, prototype, tmp_path):
    cli = ROOT / "build/ci/bin/rowpilot"
    if not cli.exists():
        pytest.skip("the ci build's rowpilot is not there")
    out = tmp_path / "cli.json"
    subprocess.run([cli, "plan", "--field", ROOT / "examples/fields/example_local.geojson", "--vehicle",
                    ROOT / "examples/vehicles/paper_prototype.yaml", "--out", out, "--quiet"], check=True, capture_output=True)
    assert rowpilot.Trajectory.load(out).to_json() == rowpilot.plan(example).to_json()


def test_bad_options_and_files_raise_the_exit_codes_exceptions(example, prototype, tmp_path):
    with pytest.raises(rowpilot.BadInput, match="unknown option 'speed'"):
        rowpilot.plan(example, speed=3)
    with pytest.raises(rowpilot.BadInput, match="reverse"):
        rowpilot.plan(example, reverse="sideways")
    bad = tmp_path / "field.geojson"
    bad.write_text("{not json")
    with pytest.raises(rowpilot.BadInput, match="field.geojson"):
        rowpilot.Field.load(bad, prototype)
