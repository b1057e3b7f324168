"""rowpilot.track / bench: a run's metrics and log are the CLI's, the log's
columns and limits, gains change the run, the suite and the paper's bench
are `rowpilot bench`'s, bad options."""

import csv
import json
import math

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


def test_a_run_and_its_log_are_the_clis(planned, prototype, tmp_path):
    log = tmp_path / "run.csv"
    printed = run_cli("track", "--plan", planned, "--vehicle", PROFILE, "--noise", "0.02", "--latency", "50", "--slip", "0.05",
                      "--seed", "7", "--log", log)
    r = rowpilot.track(rowpilot.Trajectory.load(planned), prototype, noise=0.02, latency=0.05, slip=0.05, seed=7)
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
    r = rowpilot.track(rowpilot.Trajectory.load(planned), prototype, perfect_actuators=True)
    a = r.log
    for w in ("fl", "fr", "rl", "rr"):
        assert np.all(np.abs(a["sp_angle_deg_" + w]) <= 60.0 + 1e-6)
        assert np.all(np.abs(a["sp_speed_mps_" + w]) <= 2.0 * 2.778)
    assert set(np.unique(a["phase"])) <= {"resteer", "drive", "pivot", "done"}
    assert np.all(np.diff(a["t_s"]) > 0)
    assert np.max(np.abs(a["cross_track_m"])) == pytest.approx(r.metrics["cross_track_max_m"], abs=1e-4)
    assert r.metrics["cross_track_max_m"] < 0.05


def test_gains_change_the_run_and_bad_ones_are_refused(planned, prototype):
    t = rowpilot.Trajectory.load(planned)
    base = rowpilot.track(t, prototype, noise=0.02, latency=0.05)
    soft = rowpilot.track(t, prototype, noise=0.02, latency=0.05, gains={"k_lateral_1pm": 0.3, "k_heading_1pm": 0.3})
    assert soft.metrics["cross_track_rms_m"] != base.metrics["cross_track_rms_m"]
    again = rowpilot.track(t, prototype, noise=0.02, latency=0.05)
    assert again.metrics == base.metrics  # deterministic per seed
    with pytest.raises(rowpilot.BadInput, match="unknown gain 'kp'"):
        rowpilot.track(t, prototype, gains={"kp": 1.0})
    with pytest.raises(rowpilot.BadInput, match="k_stanley"):
        rowpilot.track(t, prototype, gains={"k_stanley": -1.0})
    with pytest.raises(rowpilot.BadInput, match="controller"):
        rowpilot.track(t, prototype, controller="mpc")
    with pytest.raises(rowpilot.BadInput, match="latency"):
        rowpilot.track(t, prototype, latency=50)  # seconds, not the CLI's milliseconds
    with pytest.raises(rowpilot.BadInput, match="noise"):
        rowpilot.track(t, prototype, noise=float("nan"))
    # Wrong types are BadInput too, naming the argument.
    for key, value in [("seed", -1), ("controller", 3), ("perfect_actuators", "yes"), ("gains", {"k_stanley": "x"}), ("gains", [1]),
                       ("rate_hz", "fast"), ("time_limit_factor", 0.5), ("slip", "none")]:
        with pytest.raises(rowpilot.BadInput, match=key if key != "gains" else "gains"):
            rowpilot.track(t, prototype, **{key: value})


def test_the_suite_is_the_clis(prototype, tmp_path):
    out = tmp_path / "bench.json"
    run_cli("bench", "--vehicle", PROFILE, "--out", out)
    cli = json.loads(out.read_text())
    progress = []
    b = rowpilot.bench(prototype, progress=lambda done, total: progress.append((done, total)))
    assert [(r["scenario"], r["controller"]) for r in b.runs] == [(r["scenario"], r["controller"]) for r in cli["runs"]]
    for mine, theirs in zip(b.runs, cli["runs"]):
        assert mine["metrics"] == pytest.approx(theirs["metrics"], rel=1e-12)
    assert progress[-1] == (len(b.runs), len(b.runs))
    a = b.to_numpy()
    assert a.dtype == rowpilot.BENCH_DTYPE and len(a) == len(b.runs)
    assert a["wheel_speed_error_pct"].shape == (len(b.runs), 4)
    assert b.conditions["pose_noise_m"] == 0.02 and b.conditions["latency_s"] == 0.05


def test_the_control_rate_is_the_clis_rate(prototype, tmp_path):
    out = tmp_path / "bench25.json"
    run_cli("bench", "--vehicle", PROFILE, "--rate", "25", "--out", out)
    cli = json.loads(out.read_text())["runs"]
    slow = rowpilot.bench(prototype, rate_hz=25.0)
    for mine, theirs in zip(slow.runs, cli):
        assert mine["metrics"] == pytest.approx(theirs["metrics"], rel=1e-12)
    fast = rowpilot.bench(prototype, rate_hz=50.0)
    assert [r["metrics"] for r in slow.runs] != [r["metrics"] for r in fast.runs]


def test_one_controller_with_its_logs(prototype):
    b = rowpilot.bench(prototype, controllers=["4ws"], logs=True, noise=0.0)
    assert {r["controller"] for r in b.runs} == {"4ws"}
    assert b.conditions["pose_noise_m"] == 0.0 and b.conditions["latency_s"] == 0.0
    for r in b.runs:
        assert len(r["log"]) > 10 and np.max(np.abs(r["log"]["cross_track_m"])) == pytest.approx(r["metrics"]["cross_track_max_m"], abs=1e-4)
    with pytest.raises(rowpilot.BadInput, match="suite"):
        rowpilot.bench(prototype, suite="nightly")
    with pytest.raises(rowpilot.BadInput, match="unknown option"):
        rowpilot.bench(prototype, wind=3.0)
    for key, value in [("seed", -1), ("controllers", "4ws"), ("controllers", []), ("controllers", ["mpc"]), ("progress", 3), ("logs", "all")]:
        with pytest.raises(rowpilot.BadInput, match=key.rstrip("s") if key == "controllers" else key):
            rowpilot.bench(prototype, **{key: value})
    assert len(rowpilot.bench(prototype, controllers=("stanley",)).runs) == len(b.runs)

    class Names:  # a sequence that makes each name as it is asked for
        def __len__(self):
            return 1

        def __getitem__(self, i):
            if i:
                raise IndexError
            return "".join(["sta", "nley"])

    assert {r["controller"] for r in rowpilot.bench(prototype, controllers=Names()).runs} == {"stanley"}
    # Any condition given, False included, replaces the suite's.
    assert rowpilot.bench(prototype, controllers=["4ws"], perfect_actuators=False).conditions["latency_s"] == 0.0
    with pytest.raises(rowpilot.BadInput, match="suite='paper' takes only the vehicle and seed, not controllers"):
        rowpilot.bench(prototype, suite="paper", controllers=["4ws"])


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
