// Trackers on the simulator: perfect actuators reproduce the plan; the
// controllers converge from an offset; the 4WS tracker removes a lateral
// offset by crabbing, without turning; setpoints never exceed the limits;
// the paper's bench rows come out of the simulated wheel loops.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/tracker/run.hpp"
#include "rowpilot/tracker/scenarios.hpp"
#include "support/test_data.hpp"

namespace rowpilot::tracker {
namespace {

const Scenario& scenario(const std::string& name) {
  static const std::vector<Scenario> all = default_scenarios(test::paper_prototype());
  for (const Scenario& s : all) {
    if (s.name == name) return s;
  }
  throw std::runtime_error("no scenario " + name);
}

// Every setpoint of the run within the profile's wheel limits.
testing::AssertionResult WithinLimits(const RunResult& r, const VehicleProfile& p) {
  for (std::size_t i = 0; i < r.log.size(); ++i) {
    for (const WheelState& w : r.log[i].setpoints) {
      if (w.angle_rad < p.steering.angle_min_rad - 1e-9 || w.angle_rad > p.steering.angle_max_rad + 1e-9 ||
          std::abs(w.speed_mps) > p.drive.max_speed_mps + 1e-9) {
        return testing::AssertionFailure() << "step " << i << ": angle " << w.angle_rad << ", speed " << w.speed_mps;
      }
    }
  }
  return testing::AssertionSuccess();
}

TEST(Tracker, PerfectActuatorsWithoutNoiseDriveEveryScenarioOnThePath) {
  const VehicleProfile p = test::paper_prototype();
  SimOptions so;
  so.perfect_actuators = true;
  for (const char* name : {"straight lane", "curved row", "headland U-turn", "crab shift", "S-curve weave"}) {
    const RunResult r = run_closed_loop(scenario(name).plan, p, ControllerKind::four_ws, so);
    EXPECT_TRUE(r.metrics.finished) << name;
    EXPECT_LT(r.metrics.cross_track_max_m, 0.01) << name;
    EXPECT_LT(r.metrics.heading_rms_rad, deg_to_rad(1.0)) << name;
    EXPECT_TRUE(WithinLimits(r, p)) << name;
    // It ends where the plan ends.
    const planner::TrajectorySample& end = scenario(name).plan.samples.back();
    EXPECT_NEAR(r.log.back().pose.x_m, end.x_m, 0.02) << name;
    EXPECT_NEAR(r.log.back().pose.y_m, end.y_m, 0.02) << name;
  }
}

TEST(Tracker, AllControllersConvergeFromAnOffsetOnStraightAndCurvedPaths) {
  const VehicleProfile p = test::paper_prototype();
  for (const char* name : {"straight lane", "curved row"}) {
    planner::Trajectory plan = scenario(name).plan;
    for (ControllerKind k : {ControllerKind::four_ws, ControllerKind::pure_pursuit, ControllerKind::stanley}) {
      // Start 0.2 m to the left of the path.
      RunOptions ro;
      Pose2 start = plan.samples.front().pose();
      start.y_m += 0.2;
      ro.start = start;
      const RunResult r = run_closed_loop(plan, p, k, SimOptions{}, ro);
      ASSERT_TRUE(r.metrics.finished) << name << " " << to_string(k);
      // Last quarter of the run: within 3 cm.
      double worst = 0.0;
      for (std::size_t i = r.log.size() * 3 / 4; i < r.log.size(); ++i) {
        if (r.log[i].phase == TrackerPhase::drive) worst = std::max(worst, std::abs(r.log[i].cross_track_m));
      }
      EXPECT_LT(worst, 0.03) << name << " " << to_string(k);
      EXPECT_TRUE(WithinLimits(r, p));
    }
  }
}

TEST(Tracker, FourWsRemovesALateralOffsetByCrabbingWithoutTurning) {
  const VehicleProfile p = test::paper_prototype();
  const PathReference path(scenario("straight lane").plan);
  PathTracker t(path, p, ControllerKind::four_ws);
  SimOptions so;
  so.perfect_actuators = true;
  Simulator sim(p, so, {0.0, 0.15, 0.0});  // 15 cm left of the lane, heading along it
  double max_heading = 0.0, last_offset = 0.15;
  for (int step = 0; step < 400 && !t.finished(); ++step) {
    const StepResult r = t.step(sim.measured_pose(), sim.wheel_angles());
    sim.command(r.setpoints);
    sim.advance(sim.time_s() + 0.02);
    max_heading = std::max(max_heading, std::abs(sim.true_pose().yaw_rad));
    last_offset = sim.true_pose().y_m;
  }
  EXPECT_LT(std::abs(last_offset), 0.005);
  EXPECT_LT(max_heading, deg_to_rad(0.5));  // the body never turned: the correction was a crab
}

TEST(Tracker, ANonFinitePoseIsASafeStopWithAReason) {
  const VehicleProfile p = test::paper_prototype();
  const PathReference path(scenario("straight lane").plan);
  PathTracker t(path, p, ControllerKind::four_ws);
  const StepResult r = t.step({std::nan(""), 0.0, 0.0}, WheelAngles{});
  ASSERT_TRUE(r.stop_reason);
  for (const WheelState& w : r.setpoints) EXPECT_EQ(w.speed_mps, 0.0);
}

TEST(Tracker, TheRealActuatorsStillFinishWithinCentimetres) {
  const VehicleProfile p = test::paper_prototype();
  SimOptions so;
  so.pose_noise_m = 0.02;
  so.latency_s = 0.05;
  so.slip_longitudinal = 0.05;
  const RunResult r = run_closed_loop(scenario("straight lane").plan, p, ControllerKind::four_ws, so);
  EXPECT_TRUE(r.metrics.finished);
  EXPECT_LT(r.metrics.cross_track_rms_m, 0.05);
  EXPECT_TRUE(WithinLimits(r, p));
  // Deterministic per seed.
  const RunResult again = run_closed_loop(scenario("straight lane").plan, p, ControllerKind::four_ws, so);
  EXPECT_EQ(again.metrics.cross_track_rms_m, r.metrics.cross_track_rms_m);
}

TEST(PaperBench, RowsComeOutOfTheSimulatedWheelLoops) {
  const PaperBench bench = paper_bench(test::paper_prototype());
  const std::vector<PaperBenchRow>& rows = bench.rows;
  EXPECT_EQ(rows.size(), 2u * (1 + 3 + 6));  // both mappings, every Table 2 row
  for (const PaperBenchRow& r : rows) {
    // The loops track their references within the paper's 5 % (its no-load bench).
    EXPECT_LT(r.max_error_pct, 5.0) << to_string(r.c) << " t " << r.t_s;
    for (std::size_t i = 0; i < 4; ++i) EXPECT_GT(r.simulated_mps[i], 1.0);
  }
  // The paper's mapping at Case 2, t = 4 s reproduces its printed equations (fl 2.7991 m/s), not the exact 2.2497.
  for (const PaperBenchRow& r : rows) {
    if (r.c != PaperCase::periodic || r.t_s != 4) continue;
    EXPECT_NEAR(r.reference_mps[0], r.mapping == EdsMapping::paper ? 2.7991 : 2.2497, 1e-3);
  }
}

// The runs over time (the paper's Fig. 8-10): every case and mapping over its
// whole duration, the loops on their references once started (mean error
// under 3 %: 1.7 % where Case 3 weaves fastest, as in Fig. 10 the curves lag
// a little), and the exact straight case flat at 2.778 m/s on every wheel.
TEST(PaperBench, TracesCoverEveryCaseAndTheLoopsFollowTheirReferences) {
  const PaperBench bench = paper_bench(test::paper_prototype());
  ASSERT_EQ(bench.traces.size(), 6u);
  for (const PaperBenchTrace& tr : bench.traces) {
    ASSERT_EQ(tr.t_s.size(), tr.reference_mps.size());
    ASSERT_EQ(tr.t_s.size(), tr.measured_mps.size());
    EXPECT_NEAR(tr.t_s.back(), paper_bench_duration_s(tr.c), 0.03) << to_string(tr.c);
    double err = 0.0;
    int n = 0;
    for (std::size_t k = 0; k < tr.t_s.size(); ++k) {
      if (tr.t_s[k] < 1.0) continue;
      for (std::size_t i = 0; i < 4; ++i) {
        err += std::abs(tr.measured_mps[k][i] - tr.reference_mps[k][i]) / tr.reference_mps[k][i];
        ++n;
        if (tr.c == PaperCase::straight && tr.mapping == EdsMapping::exact) {
          EXPECT_NEAR(tr.reference_mps[k][i], kPaperBenchSpeedMps, 1e-9);
        }
      }
    }
    EXPECT_LT(err / n, 0.03) << to_string(tr.c);
  }
}

TEST(CrossTrackStats, RmsPercentileAndMaxOfTheMagnitudes) {
  CrossTrackStats none;
  EXPECT_EQ(none.count(), 0u);
  EXPECT_EQ(none.rms_m(), 0.0);
  EXPECT_EQ(none.p95_m(), 0.0);
  EXPECT_EQ(none.max_m(), 0.0);
  CrossTrackStats s;
  for (int k = 100; k >= 1; --k) s.add((k % 2 == 0 ? -0.01 : 0.01) * k);  // 1..100 cm, both sides, out of order
  EXPECT_EQ(s.count(), 100u);
  EXPECT_DOUBLE_EQ(s.max_m(), 1.0);
  EXPECT_DOUBLE_EQ(s.p95_m(), 0.95);  // index floor(0.95 * 99) = 94 of the sorted magnitudes
  double sq = 0.0;
  for (int k = 1; k <= 100; ++k) sq += 1e-4 * k * k;
  EXPECT_NEAR(s.rms_m(), std::sqrt(sq / 100.0), 1e-12);
}

}  // namespace
}  // namespace rowpilot::tracker
