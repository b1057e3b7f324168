"""rowpilot.Field / plan / smooth / Trajectory: fields and their features as
GeoJSON (local and WGS84), plans equal to the CLI's (the example field, the
vineyard's summary, smoothing), saved and loaded back, as numpy, the plan's
report, progress, bad options."""

import json
import math
import os
import stat

import numpy as np
import pytest

import rowpilot
from conftest import ROOT, run_cli

EXAMPLE = ROOT / "examples/fields/example_local.geojson"
VINEYARD = ROOT / "examples/fields/jojos_vineyard.geojson"
PROFILE = ROOT / "examples/vehicles/paper_prototype.yaml"


@pytest.fixture(scope="module")
def example(prototype):
    return rowpilot.Field.load(EXAMPLE, prototype)


@pytest.fixture(scope="module")
def vineyard(prototype):
    return rowpilot.Field.load(VINEYARD, prototype)


def test_the_field_and_its_geo_interface(example):
    assert example.lane_ids == ["lane-001", "lane-002", "lane-003"]
    geo = example.__geo_interface__
    assert geo["type"] == "FeatureCollection"
    kinds = [f["properties"]["kind"] for f in geo["features"]]
    assert kinds.count("lane") == 3 and kinds.count("boundary") == 1 and kinds.count("headland") == 1 and "row" in kinds
    # The same features one kind at a time, as objects.
    assert [l.id for l in example.lanes] == example.lane_ids
    assert [r.id for r in example.rows] == example.row_ids
    assert example.lanes.__geo_interface__["features"] == [f for f in geo["features"] if f["properties"]["kind"] == "lane"]
    lane = example.lanes.by_id("lane-002")
    xy = lane.coordinates
    assert xy.shape[1] == 2 and len(xy) >= 2
    assert lane["length_m"] == pytest.approx(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
    assert lane["corridor_half_width_m"] > 0 and lane["lane_kind"] in ("between", "straddle", "edge")
    assert example.headland.geometry["type"] == "MultiPolygon" and example.headland["area_m2"] > 0
    assert example.boundary["area_m2"] > example.headland["area_m2"]
    assert example.origin is None
    with pytest.raises(rowpilot.BadInput, match="no WGS84 origin"):
        example.wgs84()
    with pytest.raises(rowpilot.BadInput, match="frame"):
        example.features("utm")


def test_a_wgs84_field_gives_its_features_back_in_longitude_and_latitude(vineyard):
    lat0, lon0, _ = vineyard.origin
    assert len(vineyard.rows) == 92
    local = vineyard.lanes[0].coordinates
    geo = vineyard.wgs84().by_id(vineyard.lane_ids[0]).coordinates
    assert geo.shape == local.shape
    # Back to metres on the WGS84 ellipsoid's tangent plane at the origin: within a centimetre of the local frame.
    a, e2 = 6378137.0, 6.69437999014e-3
    w = 1.0 - e2 * math.sin(math.radians(lat0)) ** 2
    east = np.radians(geo[:, 0] - lon0) * a / math.sqrt(w) * math.cos(math.radians(lat0))
    north = np.radians(geo[:, 1] - lat0) * a * (1.0 - e2) / w**1.5
    np.testing.assert_allclose(np.column_stack([east, north]), local, atol=0.01)


def test_plan_save_load_round_trip_and_numpy(example, tmp_path):
    t = rowpilot.plan(example, seed=1)
    a = t.to_numpy()
    assert a.dtype == rowpilot.TRAJECTORY_DTYPE and len(a) == len(t)
    assert np.all(np.diff(a["t_s"]) >= 0) and a["t_s"][-1] == pytest.approx(t.duration_s)
    assert set(a["kind"]) == {"lane", "transition", "transit"}
    # The transits from the entrance and back to it: faster than the headland's 1 m/s cap.
    assert a["speed_mps"][a["kind"] == "transit"].max() > 1.5
    assert a["speed_mps"][a["kind"] == "transition"].max() <= 1.0 + 1e-9
    capped = rowpilot.plan(example, seed=1, transit_speed_mps=1.0).to_numpy()
    assert capped["speed_mps"][capped["kind"] == "transit"].max() <= 1.0 + 1e-9
    assert capped["t_s"][-1] > a["t_s"][-1]
    # The array is the file's samples, column by column.
    doc = json.loads(t.to_json())
    assert doc["columns"] == list(rowpilot.TRAJECTORY_DTYPE.names)
    for i, name in enumerate(doc["columns"]):
        column = [row[i] for row in doc["samples"]]
        if a.dtype[name].kind == "U":
            assert list(a[name]) == column
        else:
            np.testing.assert_allclose(a[name], column, rtol=1e-9, atol=1e-9)
    # And back: the same trajectory; a broken array names what is wrong.
    assert rowpilot.Trajectory.from_numpy(a, vehicle=t.vehicle, field=t.field, lane_ids=t.lane_ids).to_json() == t.to_json()
    bad = a.copy()
    bad["t_s"][5] = bad["t_s"][4] - 1.0
    with pytest.raises(rowpilot.BadInput, match="sample 5: t = .* is earlier than the sample before"):
        rowpilot.Trajectory.from_numpy(bad)
    with pytest.raises(rowpilot.BadInput, match="no column"):
        rowpilot.Trajectory.from_numpy(np.zeros(3))
    path = tmp_path / "plan.json"
    t.save(path)
    back = rowpilot.Trajectory.load(path)
    assert back.to_json() == t.to_json()
    t.save(tmp_path / "plan.csv")
    assert (tmp_path / "plan.csv").read_text() == t.to_csv()
    t.save(os.fsencode(tmp_path / "PLAN.CSV"))  # a bytes path; the suffix in any case
    assert (tmp_path / "PLAN.CSV").read_text() == t.to_csv()
    assert not list(tmp_path.glob(".rowpilot-*"))  # no temporary left
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask  # as the CLI's outputs, not mkstemp's 0600
    with pytest.raises(rowpilot.BadInput, match="missing/plan.json: cannot write output"):
        t.save(tmp_path / "missing/plan.json")


def test_the_plan_is_the_clis(example, tmp_path):
    out = tmp_path / "cli.json"
    run_cli("plan", "--field", EXAMPLE, "--vehicle", PROFILE, "--out", out, "--quiet")
    assert rowpilot.Trajectory.load(out).to_json() == rowpilot.plan(example).to_json()


def without_timing(summary):
    return [line for line in summary.splitlines() if "planned in" not in line]


def test_the_vineyards_plan_and_summary_are_the_clis(vineyard, tmp_path):
    out = tmp_path / "vineyard.json"
    printed = run_cli("plan", "--field", VINEYARD, "--vehicle", PROFILE, "--max-reverse-m", "3", "--out", out, "--quiet")
    t = rowpilot.plan(vineyard, max_reverse_m=3)
    assert t.to_json() == out.read_text()
    assert without_timing(t.report.summary) == without_timing(printed)
    r = t.report
    assert r.lanes_planned == r.lanes_total == len(r.route) == len(vineyard.lane_ids)
    assert len(r.transitions) == r.lanes_total + 1  # from the start, lane to lane, to the end
    assert r.reversing["lanes_m"] == 0.0 and r.reversing["longest_m"] <= 3.0
    assert r.stops == r.smoothing["after"]["stops"] and r.stops < 10
    assert r.path["peak_steer_accel_radps2"] <= r.path["steer_accel_limit_radps2"] * (1 + 1e-9)
    for tr in r.transitions:
        won = tr["candidates"][tr["chosen"]]
        assert won["feasible"] and tr["family"] == won["family"] and tr["time_s"] == won["time_s"]
        assert tr["modes"] and set(tr["modes"]) <= {"counter-phase", "crab", "pivot"}
        assert all(c["why_not"] for c in tr["candidates"] if not c["feasible"])
    assert "transition 1: start -> " in r.explanation
    # The lane-to-lane transitions as driven, each no faster than its kinematic lower bound.
    timed = [tr for tr in r.transitions if tr["driven_s"] is not None and not tr["transit"]]
    lt = r.lane_transitions
    assert lt["count"] == len(timed) == sum(1 for tr in r.transitions if not tr["transit"])
    assert all(tr["time_s"] >= tr["lower_bound_s"] > 0 and tr["driven_s"] > 0 for tr in timed)
    assert lt["planned_s"] == pytest.approx(sum(tr["time_s"] for tr in timed))
    assert lt["driven_s"] == pytest.approx(sum(tr["driven_s"] for tr in timed))
    assert lt["lower_bound_s"] == pytest.approx(sum(tr["lower_bound_s"] for tr in timed))
    assert 1.0 <= lt["ratio"] <= lt["worst_ratio"]
    assert "x their kinematic lower bound" in r.summary
    # The transits (from the start, back to it, between the vineyard's blocks): their own bounds, at the robot's speed.
    transits = [tr for tr in r.transitions if tr["transit"] and tr["lower_bound_s"] is not None]
    assert r.transits["count"] == len(transits) >= 2 and transits[0]["from"] == "start"
    assert all(tr["time_s"] >= tr["lower_bound_s"] > 0 for tr in transits)
    assert r.transits["planned_s"] == pytest.approx(sum(tr["time_s"] for tr in transits))


def test_smooth_is_the_clis_smooth(example, tmp_path):
    planned = tmp_path / "planned.json"
    smoothed = tmp_path / "smoothed.json"
    run_cli("plan", "--field", EXAMPLE, "--vehicle", PROFILE, "--out", planned, "--quiet", "--no-smooth")
    printed = run_cli("smooth", "--plan", planned, "--field", EXAMPLE, "--vehicle", PROFILE, "--out", smoothed)
    raw = rowpilot.plan(example, smooth=False)
    assert raw.to_json() == planned.read_text()
    assert raw.report.smoothing is None and raw.report.stops > 5
    s = rowpilot.smooth(example, raw)
    assert s.to_json() == smoothed.read_text()
    assert s.report["text"] == printed
    assert s.report["after"]["stops"] < s.report["before"]["stops"]
    with pytest.raises(rowpilot.BadInput, match="unknown option 'seed'"):
        rowpilot.smooth(example, raw, seed=2)
    with pytest.raises(rowpilot.BadInput, match=r"^smooth: lane_speed_mps must be in \(0, 20\] m/s"):
        rowpilot.smooth(example, raw, lane_speed_mps=-1.0)
    with pytest.raises(rowpilot.BadInput, match=r"^smooth: transition_speed_mps must be in"):
        rowpilot.smooth(example, raw, transition_speed_mps=0.0)


def test_the_default_vehicle_is_the_papers_prototype(example, prototype):
    default = rowpilot.Field.load(EXAMPLE)
    assert default.vehicle.name == prototype.name == rowpilot.Vehicle.paper_prototype().name
    assert rowpilot.plan(default).to_json() == rowpilot.plan(example).to_json()


def test_another_vehicle_derives_the_lanes_again(example, prototype):
    wide = rowpilot.Vehicle.from_yaml(PROFILE.read_text().replace("footprint_width_m: 0.6", "footprint_width_m: 0.9"), "wide.yaml")
    assert wide.footprint_width_m == pytest.approx(0.9)
    again = example.for_vehicle(wide)
    assert again.vehicle.footprint_width_m == pytest.approx(0.9) and example.vehicle.footprint_width_m == pytest.approx(0.6)
    narrow_lane = min(l["corridor_half_width_m"] for l in example.lanes)
    wide_lane = min(l["corridor_half_width_m"] for l in again.lanes)
    assert wide_lane < narrow_lane
    assert rowpilot.plan(example, wide).to_json() == rowpilot.plan(again).to_json()
    assert rowpilot.plan(example, prototype).to_json() == rowpilot.plan(example).to_json()


def test_progress_is_reported_and_an_exception_in_it_ends_the_plan(example):
    seen = []
    rowpilot.plan(example, progress=lambda done, total: seen.append((done, total)))
    assert seen == [(1, 3), (2, 3), (3, 3)]

    def stop(done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        rowpilot.plan(example, progress=stop)


def test_choices_are_the_names_the_calls_take(example, prototype):
    assert rowpilot.CHOICES["reverse"] == ["anywhere", "transitions", "never"]
    assert "mpc" in rowpilot.CHOICES["controller"]

    def listed(names):
        return ", ".join(names[:-1]) + " or " + names[-1]

    for keyword, key in [("headland_mode", "headland_mode"), ("reverse", "reverse")]:
        with pytest.raises(rowpilot.BadInput) as refused:
            rowpilot.plan(example, **{keyword: "sideways"})
        assert str(refused.value).endswith("is not " + listed(rowpilot.CHOICES[key]))
    with pytest.raises(rowpilot.BadInput) as refused:
        rowpilot.Field.load(EXAMPLE, prototype, lanes="diagonal")
    assert str(refused.value).endswith("is not " + listed(rowpilot.CHOICES["lanes"]))


def test_bad_options_and_files_raise_the_exit_codes_exceptions(example, prototype, tmp_path):
    with pytest.raises(rowpilot.BadInput, match="unknown option 'speed'"):
        rowpilot.plan(example, speed=3)
    with pytest.raises(rowpilot.BadInput, match="reverse"):
        rowpilot.plan(example, reverse="sideways")
    with pytest.raises(rowpilot.BadInput, match="max_reverse_m goes with reverse='transitions'"):
        rowpilot.plan(example, reverse="never", max_reverse_m=3)
    for key, value in [("lane_speed_mps", 0.0), ("lane_speed_mps", float("nan")), ("ompl_budget", 0), ("spacing_m", 9.0),
                       ("time_limit_s", -1.0), ("start", (0.0, float("inf"), 0.0)), ("pattern", "skip:0"),
                       ("lane_speed_mps", "fast"), ("seed", "one"), ("start", (1.0, 2.0)), ("ompl_budget", 1.5e3),
                       ("smooth", None), ("allow_partial", 2.5), ("seed", -1), ("transit_speed_mps", 0.0),
                       ("transit_speed_mps", 25.0)]:
        with pytest.raises(rowpilot.BadInput, match="plan: " + key):
            rowpilot.plan(example, **{key: value})
    # The library's ranges, named by the keyword (never by the C++ option).
    for key, value, says in [("lateral_accel_mps2", 0.0, r"\(0, 20\] m/s\^2"), ("spacing_m", 0.0, r"\(0, 5\] m"),
                             ("transit_budget", 10**9, r"\[0, 100000000\] collision checks"),
                             ("ompl_retry_budget", 0, r"\[1, 100000000\]")]:
        with pytest.raises(rowpilot.BadInput, match=f"^plan: {key} must be in {says}") as refused:
            rowpilot.plan(example, **{key: value})
        assert "Options::" not in str(refused.value)
    with pytest.raises(rowpilot.BadInput, match=r"^Field.load: grid_resolution_m must be in \(0, 2\] m"):
        rowpilot.Field.load(EXAMPLE, prototype, grid_resolution_m=0.0)
    with pytest.raises(rowpilot.Infeasible):
        rowpilot.plan(example, start=(-1000.0, -1000.0, 0.0))
    bad = tmp_path / "field.geojson"
    bad.write_text("{not json")
    with pytest.raises(rowpilot.BadInput, match="field.geojson"):
        rowpilot.Field.load(bad, prototype)
    with pytest.raises(rowpilot.BadInput, match="lanes"):
        rowpilot.Field.load(EXAMPLE, prototype, lanes="diagonal")
    broken = tmp_path / "broken.json"
    broken.write_text('{"format": "rowpilot-trajectory"}')
    with pytest.raises(rowpilot.BadInput, match="broken.json"):
        rowpilot.Trajectory.load(broken)


def test_resume_plans_only_the_lanes_a_progress_file_has_not_done(tmp_path):
    vehicle = rowpilot.Vehicle.load(ROOT / "examples/vehicles/paper_prototype.yaml")
    field = rowpilot.Field.load(ROOT / "examples/fields/example_local.geojson", vehicle)
    whole = rowpilot.plan(field)
    assert whole.field == "example" and list(whole.lane_ids) == list(field.lane_ids)
    progress = tmp_path / "run.progress"
    progress.write_text(json.dumps({
        "format": "rowpilot-progress", "version": 1, "vehicle": whole.vehicle, "field": whole.field, "lanes": list(whole.lane_ids),
        "done": [1], "current": None, "current_m": 0.0, "pose": [1.0, 1.0, 0.0], "end": [1.0, 1.0, 0.0], "stream_time_s": 50.0,
        "finished": False}))
    rest = rowpilot.plan(field, resume=progress)
    a = rest.to_numpy()
    assert sorted(set(a[a["kind"] == "lane"]["lane"])) == [0, 2]
    assert rest.report.lanes_planned == 2
    bad = json.loads(progress.read_text())
    bad["field"] = "another"
    progress.write_text(json.dumps(bad))
    with pytest.raises(rowpilot.BadInput, match="the progress file is of field 'another', not 'example'"):
        rowpilot.plan(field, resume=progress)
