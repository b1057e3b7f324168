"""examples/python: each script runs as the README says and draws its figure."""

import os
import re
import subprocess
import sys

from conftest import ROOT


def run_example(name, *args, tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    r = subprocess.run([sys.executable, ROOT / "examples/python" / name, *map(str, args)], capture_output=True, text=True, env=env,
                       cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    return r.stdout


def is_png(path):
    return path.exists() and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 10000


def test_plan_vineyard_draws_the_plan_and_prints_the_summary(tmp_path):
    out = tmp_path / "vineyard.png"
    printed = run_example("plan_vineyard.py", "--out", out, tmp_path=tmp_path)
    assert is_png(out)
    assert "plan: 94 of 94 lanes" in printed


def test_gain_sweep_plots_cross_track_error_per_scenario(tmp_path):
    out = tmp_path / "gains.png"
    printed = run_example("gain_sweep.py", "--lateral", "0.5", "1", "--heading", "0.5", "--seeds", "2", "--out", out, tmp_path=tmp_path)
    assert is_png(out)
    assert "best: k_heading 0.50, k_lateral 0.50" in printed


def test_obstacle_trials_stop_before_every_obstacle_and_complete_the_field(tmp_path):
    out = tmp_path / "obstacles.png"
    printed = run_example("obstacle_trials.py", "--field", ROOT / "examples/fields/example_local.geojson", "--appearances", "6",
                          "--out", out, tmp_path=tmp_path)
    assert is_png(out)
    assert "appearances: 6 (12 reported, 0 refused)" in printed
    assert "collisions: 0 steps touching an obstacle" in printed
    assert "lanes completed: 3 of 3; finished: True" in printed
    # Dodging where the lanes leave room: still no collision, every lane, and the stops and dodges add up.
    printed = run_example("obstacle_trials.py", "--field", ROOT / "examples/fields/example_local.geojson", "--appearances", "6",
                          "--dodge", "--offset", "0.6", "--out", out, tmp_path=tmp_path)
    assert "collisions: 0 steps touching an obstacle" in printed
    assert "lanes completed: 3 of 3; finished: True" in printed
    counts = re.search(r"stopped before (\d+), went round (\d+) on the path, passed (\d+) beside it", printed)
    assert counts and sum(int(c) for c in counts.groups()) == 6


def test_a_bad_file_exits_with_the_clis_code(tmp_path):
    bad = tmp_path / "bad.geojson"
    bad.write_text("{")
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    r = subprocess.run([sys.executable, ROOT / "examples/python/plan_vineyard.py", "--field", bad], capture_output=True, text=True, env=env)
    assert r.returncode == 2 and "bad.geojson" in r.stderr
