"""rowpilot.track / bench: a run's metrics and log are the CLI's, the log's
columns and limits, gains change the run, the suite and the paper's bench
are `rowpilot bench`'s, bad options."""

import csv
import json
import math
import re

import numpy as np
import pytest

import rowpilot
from conftest import ROOT, run_cli

EXAMPLE = ROOT / "examples/fields/example_local.geojson"
PROFILE = ROOT / "examples/vehicles/paper_prototype.yaml"


@pytest.fixture(scope="module")
def planned(prototype, tmp_path_factory):
    path = tmp_path_factory.mktemp("track") / "plan.json"
    run_cli("plan", "--field", EXAMPLE, "--vehicle", PROFILE, "--out", path, "--quiet")
    return path


@pytest.fixture(scope="module")
def planned_for_4ws(prototype, tmp_path_factory):
    """The plan with its transits at 1 m/s, as docs/cli.md says to plan for the 4ws law."""
    path = tmp_path_factory.mktemp("track") / "plan_4ws.json"
    run_cli("plan", "--field", EXAMPLE, "--vehicle", PROFILE, "--transit-speed", "1", "--out", path, "--quiet")
    return path


def test_a_run_and_its_log_are_the_clis(planned, prototype, tmp_path):
    log = tmp_path / "run.csv"
    printed = run_cli("track", "--plan", planned, "--vehicle", PROFILE, "--noise", "0.02", "--latency", "50", "--mu", "0.6",
                      "--side-slope", "5", "--seed", "7", "--log", log)
    r = rowpilot.track(rowpilot.Trajectory.load(planned), prototype, noise=0.02, latency=0.05, mu=0.6, side_slope=math.radians(5), seed=7)
    assert r.finished and r.metrics["lanes_completed"] == r.metrics["lanes_total"] == 3
    assert "cross-track  rms %.2f cm" % (100 * r.metrics["cross_track_rms_m"]) in printed
    assert "time %.1f s" % r.metrics["time_s"] in printed
    with open(log) as f:
        rows = list(csv.reader(f))
    assert list(r.log.dtype.names) == rows[0]
    assert len(r.log) == len(rows) - 1
    for i in (0, len(r.log) // 2, len(r.log) - 1):
        for name, text in zip(rows[0], rows[i + 1]):
            if name == "phase":
                assert r.log[name][i] == text
            else:
                decimals = len(text.split(".")[1]) if "." in text else 0
                assert r.log[name][i] == pytest.approx(float(text), abs=0.51 * 10.0**-decimals), name


def test_the_log_keeps_the_steering_limits_and_follows_the_plan(planned, prototype):
    r = rowpilot.track(rowpilot.Trajectory.load(planned), prototype, perfect_actuators=True, body="kinematic")
    a = r.log
    dt = np.diff(a["t_s"])
    assert np.all(dt > 0)
    for w in ("fl", "fr", "rl", "rr"):
        angle = np.radians(a["sp_angle_deg_" + w])
        assert np.all(np.abs(angle) <= math.radians(60.0) + 1e-6)
        rate = np.diff(angle) / dt
        # The log prints 3 decimals of a degree: rates to within that over a 20 ms step.
        assert np.max(np.abs(rate)) <= prototype.steer_rate_max_radps + math.radians(0.001) / 0.02 * 2
        assert np.all(np.abs(a["sp_speed_mps_" + w]) <= 5.0)
    assert set(np.unique(a["phase"])) <= {"resteer", "drive", "pivot", "done"}
    assert np.max(np.abs(a["cross_track_m"])) == pytest.approx(r.metrics["cross_track_max_m"], abs=1e-4)
    # The decoupled law lags in the S-bend of the transit from the start,
    # where the plan's steering runs near its rate limit (9.7 cm there); the
    # MPC previews it. (Until the samples agreed with their curvature, that
    # run started straight while its samples carried the bend: 12 cm.)
    assert r.metrics["cross_track_max_m"] < 0.11
    m = rowpilot.track(rowpilot.Trajectory.load(planned), prototype, controller="mpc", perfect_actuators=True, body="kinematic")
    assert m.finished and m.metrics["cross_track_max_m"] < 0.02
    assert r.metrics["peak_steer_rate_deg_s"] <= 90.0 + 1e-9 and r.metrics["peak_steer_accel_deg_s2"] <= 360.0 + 1e-6


def test_gains_change_the_run_and_bad_ones_are_refused(planned_for_4ws, prototype):
    t = rowpilot.Trajectory.load(planned_for_4ws)
    base = rowpilot.track(t, prototype, controller="4ws", noise=0.02, latency=0.05)
    soft = rowpilot.track(t, prototype, controller="4ws", noise=0.02, latency=0.05, gains={"k_lateral_1pm": 0.2, "k_heading_1pm": 0.2})
    assert soft.metrics["cross_track_rms_m"] != base.metrics["cross_track_rms_m"]
    again = rowpilot.track(t, prototype, controller="4ws", noise=0.02, latency=0.05)
    assert again.metrics == base.metrics  # deterministic per seed
    with pytest.raises(rowpilot.BadInput, match="unknown gain 'kp'"):
        rowpilot.track(t, prototype, gains={"kp": 1.0})
    with pytest.raises(rowpilot.BadInput, match="k_lateral_1pm of 4ws must be in"):
        rowpilot.track(t, prototype, controller="4ws", gains={"k_lateral_1pm": -1.0})
    with pytest.raises(rowpilot.BadInput, match="unknown gain 'k_stanley'"):
        rowpilot.track(t, prototype, controller="4ws", gains={"k_stanley": 1.0})  # stanley's, not 4ws's
    with pytest.raises(rowpilot.BadInput, match="unknown gain 'k_lateral_1pm'"):
        rowpilot.track(t, prototype, gains={"k_lateral_1pm": 0.2})  # 4ws's, not mpc's (the default)
    with pytest.raises(rowpilot.BadInput, match="controller: 'fly' is not 4ws"):
        rowpilot.track(t, prototype, controller="fly")
    with pytest.raises(rowpilot.BadInput, match="latency"):
        rowpilot.track(t, prototype, latency=50)  # seconds, not the CLI's milliseconds
    with pytest.raises(rowpilot.BadInput, match="noise"):
        rowpilot.track(t, prototype, noise=float("nan"))
    with pytest.raises(rowpilot.BadInput, match="fix_losses_per_hour applies to pose_error='rtk'"):
        rowpilot.track(t, prototype, fix_losses_per_hour=3.0)
    # Wrong types are BadInput too, naming the argument.
    for key, value in [("seed", -1), ("controller", 3), ("perfect_actuators", "yes"), ("gains", {"k_stanley": "x"}), ("gains", [1]),
                       ("rate_hz", "fast"), ("time_limit_factor", 0.5), ("mu", "dry"), ("pose_error", "foggy"), ("body", "rubber"),
                       ("side_slope", 1.0)]:
        with pytest.raises(rowpilot.BadInput, match=key if key != "gains" else "gains"):
            rowpilot.track(t, prototype, **{key: value})


def test_every_controller_of_the_table_drives_the_plan(planned, planned_for_4ws, prototype):
    table = rowpilot.controllers()
    names = [c["name"] for c in table]
    assert names[0] == "4ws" and "mpc" in names and len(set(names)) == len(names)
    assert {g["name"] for g in rowpilot.tracker_gains()} >= {"min_speed_mps", "end_tolerance_m"}
    for c in table:
        # 4ws on the plan made for it (its transits at 1 m/s: it oscillates on fast straights).
        t = rowpilot.Trajectory.load(planned_for_4ws if c["name"] == "4ws" else planned)
        for g in c["gains"]:
            assert g["min"] <= g["default"] <= g["max"] and g["help"]
        try:
            r = rowpilot.track(t, prototype, controller=c["name"], noise=0.02, latency=0.05)
        except rowpilot.BadInput as e:
            # Only a front-steered baseline may refuse, and it says why.
            assert not c["steers_rear"] and c["name"] + " steers the front wheels only" in str(e)
            continue
        # rowpilot's own controllers finish; the baselines keep within the
        # actuators (pure-pursuit-4ws does not finish this plan's forward
        # U-turns: the benchmark measures how well each follows).
        if c["name"] in ("4ws", "mpc"):
            assert r.finished, c["name"]
        assert r.metrics["peak_steer_rate_deg_s"] <= 90.0 + 1e-9, c["name"]
        assert r.metrics["peak_steer_accel_deg_s2"] <= 360.0 + 1e-6, c["name"]


def test_the_suite_is_the_clis(prototype, tmp_path):
    out = tmp_path / "bench.json"
    run_cli("bench", "--vehicle", PROFILE, "--seeds", "2", "--out", out)
    cli = json.loads(out.read_text())
    progress = []
    b = rowpilot.bench(prototype, seeds=2, jobs=2, progress=lambda done, total: progress.append((done, total)))
    key = [(c["condition"], c["scenario"], c["controller"]) for c in b.cells]
    assert key == [(c["condition"], c["scenario"], c["controller"]) for c in cli["cells"]]
    for mine, theirs in zip(b.cells, cli["cells"]):
        assert (mine["not_driveable"] is None) == ("not_driveable" not in theirs)
        if mine["not_driveable"] is None:
            for m, t in zip(mine["runs"], theirs["runs"]):
                assert m == pytest.approx(t, rel=1e-12)
            assert mine["cross_track_p95_m"]["median"] == pytest.approx(theirs["cross_track_p95_m"]["median"], rel=1e-12)
    assert progress[-1][0] == progress[-1][1]
    a = b.to_numpy()
    assert a.dtype == rowpilot.BENCH_DTYPE and len(a) == sum(len(c["runs"]) for c in b.cells if c["not_driveable"] is None)
    assert a["wheel_speed_error_pct"].shape == (len(a), 4)
    assert b.conditions[0]["pose_noise_m"] == 0.02 and b.conditions[0]["latency_s"] == 0.05 and b.seeds == 2
    assert b.cell("crab shift", "pure-pursuit")["not_driveable"].startswith("pure-pursuit steers the front wheels only")


def test_the_control_rate_is_the_clis_rate(prototype, tmp_path):
    out = tmp_path / "bench25.json"
    run_cli("bench", "--vehicle", PROFILE, "--rate", "25", "--seeds", "1", "--controllers", "4ws", "--out", out)
    cli = [c for c in json.loads(out.read_text())["cells"]]
    slow = rowpilot.bench(prototype, rate_hz=25.0, seeds=1, controllers=["4ws"])
    for mine, theirs in zip(slow.cells, cli):
        assert mine["runs"][0] == pytest.approx(theirs["runs"][0], rel=1e-12)
    fast = rowpilot.bench(prototype, rate_hz=50.0, seeds=1, controllers=["4ws"])
    assert [c["runs"] for c in slow.cells] != [c["runs"] for c in fast.cells]


def test_one_controller_with_its_logs_and_given_conditions(prototype):
    b = rowpilot.bench(prototype, controllers=["4ws"], logs=True, seeds=1, noise=0.0)
    assert {c["controller"] for c in b.cells} == {"4ws"}
    assert b.conditions[0]["name"] == "given" and b.conditions[0]["pose_noise_m"] == 0.0 and b.conditions[0]["latency_s"] == 0.0
    for c in b.cells:
        assert len(c["log"]) > 10
        assert np.max(np.abs(c["log"]["cross_track_m"])) == pytest.approx(c["runs"][0]["cross_track_max_m"], abs=1e-4)
    fast = rowpilot.bench(prototype, controllers=["4ws"], seeds=1, speed=2.0)
    assert fast.conditions[0]["speed_mps"] == 2.0
    assert fast.cell("straight lane", "4ws", "given")["runs"][0]["time_s"] < b.cell("straight lane", "4ws", "given")["runs"][0]["time_s"]
    with pytest.raises(rowpilot.BadInput, match="suite"):
        rowpilot.bench(prototype, suite="nightly")
    with pytest.raises(rowpilot.BadInput, match="unknown option"):
        rowpilot.bench(prototype, wind=3.0)
    with pytest.raises(rowpilot.BadInput, match="conditions"):
        rowpilot.bench(prototype, conditions="sweep", mu=0.4)
    with pytest.raises(rowpilot.BadInput, match="speed"):
        rowpilot.bench(prototype, speed=9.0)  # beyond the drive's 5 m/s
    for key, value in [("seed", -1), ("controllers", "4ws"), ("controllers", []), ("controllers", ["fly"]), ("progress", 3), ("logs", "all"),
                       ("seeds", 0), ("jobs", 0), ("conditions", "nightly")]:
        with pytest.raises(rowpilot.BadInput, match=key.rstrip("s") if key in ("controllers", "seeds", "jobs") else key):
            rowpilot.bench(prototype, seeds=1, **{key: value}) if key != "seeds" else rowpilot.bench(prototype, **{key: value})

    class Names:  # a sequence that makes each name as it is asked for
        def __len__(self):
            return 1

        def __getitem__(self, i):
            if i:
                raise IndexError
            return "".join(["sta", "nley"])

    assert {c["controller"] for c in rowpilot.bench(prototype, controllers=Names(), seeds=1).cells} == {"stanley"}
    with pytest.raises(rowpilot.BadInput, match="suite='paper' takes only the vehicle and seed, not controllers"):
        rowpilot.bench(prototype, suite="paper", controllers=["4ws"])


def test_a_plan_joins_the_scenarios(planned, planned_for_4ws, prototype):
    for controllers, path in ((["mpc"], planned), (["4ws"], planned_for_4ws)):
        b = rowpilot.bench(prototype, controllers=controllers, seeds=1, plans=[("example field", rowpilot.Trajectory.load(path))])
        assert b.cells[-1]["scenario"] == "example field" and b.cells[-1]["finished"] == 1, controllers


def test_the_papers_bench_is_the_clis(prototype, tmp_path):
    out = tmp_path / "paper.json"
    run_cli("bench", "--vehicle", PROFILE, "--suite", "paper", "--out", out)
    cli = json.loads(out.read_text())["rows"]
    rows = rowpilot.bench(prototype, suite="paper").rows
    assert len(rows) == len(cli)
    for mine, theirs in zip(rows, cli):
        for key in ("case", "t_s", "delta_deg", "mapping"):
            assert mine[key] == theirs[key]
        np.testing.assert_allclose(mine["simulated_mps"], theirs["simulated_mps"], rtol=1e-12)
        assert mine["max_error_pct"] == pytest.approx(theirs["max_error_pct"], rel=1e-12)
    # Counter-phase at 15 degrees: the exact mapping's setpoints are the kinematics' (fl = rl, fr = rr).
    exact = [r for r in rows if r["mapping"] == "exact" and abs(r["delta_deg"]) > 1]
    assert exact and all(math.isclose(r["reference_mps"][0], r["reference_mps"][2]) for r in exact)


def test_an_obstacle_on_the_first_lane_stops_the_robot_the_margin_before_it(planned, prototype):
    plan = rowpilot.Trajectory.load(planned)
    a = plan.to_numpy()
    lane = a[a["kind"] == "lane"]
    first = lane[lane["lane"] == lane["lane"][0]]
    mid = first[len(first) // 2]
    # On the lane's middle from the start, for 60 s (the robot gets there, stands, drives on).
    report = "disc dog %.3f %.3f 0.3 life=60" % (mid["x_m"], mid["y_m"])
    r = rowpilot.track(plan, prototype, obstacles=[(0.0, report), (0.0, "disc far 1e6 0 0.3")])
    o = r.obstacles
    assert o["reported"] == 1 and o["refused"] == 1  # the second lies outside the field
    assert o["holds"] == 1 and o["too_close"] == 0 and o["resumed"] == 1
    assert o["collision_steps"] == 0 and o["held_steps"] > 100
    assert o["min_clearance_m"] >= 0.3 - 0.02
    assert r.finished and r.metrics["lanes_completed"] == r.metrics["lanes_total"]
    texts = [text for _, text in o["events"]]
    assert any("its lifetime ended" in t for t in texts) and any("refused: obstacle 'far'" in t for t in texts)
    # Without obstacles nothing is held.
    assert rowpilot.track(plan, prototype).obstacles["min_clearance_m"] is None


def test_bad_obstacle_reports_are_refused_by_index(planned, prototype):
    plan = rowpilot.Trajectory.load(planned)
    for bad, why in [("disc dog 1 2", "track: obstacles[0]: line 1: 'disc' needs"), (5, "track: obstacles must be a list"),
                     ([(1.0,)], "track: obstacles[0]: a (t_s, datagram text) pair"), ([(-1.0, "clear *")], "track: obstacles[0]: t_s")]:
        obstacles = [(0.0, bad)] if isinstance(bad, str) else bad
        with pytest.raises(rowpilot.BadInput, match=re.escape(why)):
            rowpilot.track(plan, prototype, obstacles=obstacles)


def test_with_its_field_an_obstacle_near_a_row_is_dodged_and_one_in_the_middle_is_stopped_for(planned, prototype):
    plan = rowpilot.Trajectory.load(planned)
    field = rowpilot.Field.load(EXAMPLE, prototype)
    a = plan.to_numpy()
    lane = a[a["kind"] == "lane"]
    first = lane[lane["lane"] == lane["lane"][1]]  # the second lane driven, between the rows
    mid = first[len(first) // 2]
    left = (-math.sin(mid["heading_rad"]), math.cos(mid["heading_rad"]))
    near_row = "disc stone %.3f %.3f 0.08 life=120" % (mid["x_m"] + 0.5 * left[0], mid["y_m"] + 0.5 * left[1])
    r = rowpilot.track(plan, prototype, obstacles=[(0.0, near_row)], field=field)
    o = r.obstacles
    assert o["dodges"] == 1 and o["not_passed"] == 0 and o["holds"] == 0 and o["held_steps"] == 0
    assert o["collision_steps"] == 0 and o["min_clearance_m"] >= 0.3 - 0.05
    assert r.finished and r.metrics["lanes_completed"] == r.metrics["lanes_total"]
    assert any(text.startswith("dodging 'stone'") for _, text in o["events"])
    # Without the field nothing is dodged: the robot stands before it until its lifetime ends.
    assert rowpilot.track(plan, prototype, obstacles=[(0.0, near_row)]).obstacles["holds"] == 1
    # In the lane's middle there is no room beside it: stopped for, and said why.
    middle = "disc dog %.3f %.3f 0.3 life=40" % (mid["x_m"], mid["y_m"])
    m = rowpilot.track(plan, prototype, obstacles=[(0.0, middle)], field=field).obstacles
    assert m["dodges"] == 0 and m["not_passed"] == 1 and m["holds"] == 1 and m["collision_steps"] == 0
    assert any(re.search(r"cannot be passed: lane 'lane-00[0-9]' leaves no room beside 'dog'", text) for _, text in m["events"]), m["events"]
    # A field the trajectory was not planned on is refused.
    vineyard = rowpilot.Field.load(ROOT / "examples/fields/jojos_vineyard.geojson", prototype)
    with pytest.raises(rowpilot.BadInput, match="not the field the plan was planned on"):
        rowpilot.track(plan, prototype, field=vineyard)
