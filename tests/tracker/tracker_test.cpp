// Trackers on the simulator: with perfect actuators and no noise the plan is
// driven exactly; every controller converges from an offset; the 4WS law
// removes a lateral offset by crabbing, without turning; setpoints never
// leave the actuators' limits, for every controller over the scenarios at
// every suite speed; the controller table and its checks; the paper's
// bench rows come out of the simulated wheel loops.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <set>

#include "actuator_checks.hpp"
#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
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

TrackerConfig config(const std::string& controller, const SimOptions& so = {}) { return {controller, {}, so.latency_s, so.seed}; }

TEST(Tracker, PerfectActuatorsWithoutNoiseDriveEveryScenarioOnThePath) {
  const VehicleProfile p = test::paper_prototype();
  SimOptions so;
  so.perfect_actuators = true;
  so.body = BodyModel::kinematic;
  for (const char* name : {"straight lane", "curved row", "headland U-turn", "crab shift", "S-curve weave"}) {
    const RunResult r = run_closed_loop(scenario(name).plan, p, config("4ws"), so);
    EXPECT_TRUE(r.metrics.finished) << name;
    EXPECT_LT(r.metrics.cross_track_max_m, 0.01) << name;
    EXPECT_LT(r.metrics.heading_rms_rad, deg_to_rad(1.0)) << name;
    EXPECT_TRUE(checks::SetpointsWithinActuators(r, p, 0.02)) << name;
    EXPECT_EQ(r.metrics.non_rigid_steps, 0) << name;
    // It ends where the plan ends.
    const planner::TrajectorySample& end = scenario(name).plan.samples.back();
    EXPECT_NEAR(r.log.back().pose.x_m, end.x_m, 0.02) << name;
    EXPECT_NEAR(r.log.back().pose.y_m, end.y_m, 0.02) << name;
  }
}

TEST(Tracker, EveryControllerConvergesFromAnOffsetOnStraightAndCurvedPaths) {
  const VehicleProfile p = test::paper_prototype();
  for (const char* name : {"straight lane", "curved row"}) {
    const planner::Trajectory& plan = scenario(name).plan;
    for (const ControllerInfo* c : controllers()) {
      // Start 0.2 m to the left of the path, on the real actuators and tyres.
      RunOptions ro;
      Pose2 start = plan.samples.front().pose();
      start.y_m += 0.2;
      ro.start = start;
      const RunResult r = run_closed_loop(plan, p, config(std::string(c->name)), SimOptions{}, ro);
      ASSERT_TRUE(r.metrics.finished) << name << " " << c->name;
      // Last quarter of the run: within 3 cm (MPPI's sampling wanders by a few more).
      double worst = 0.0;
      for (std::size_t i = r.log.size() * 3 / 4; i < r.log.size(); ++i) {
        if (r.log[i].phase == TrackerPhase::drive) worst = std::max(worst, std::abs(r.log[i].cross_track_m));
      }
      EXPECT_LT(worst, c->name == std::string_view("mppi-omni") ? 0.06 : 0.03) << name << " " << c->name;
      EXPECT_TRUE(checks::SetpointsWithinActuators(r, p, 0.02)) << name << " " << c->name;
    }
  }
}

TEST(Tracker, FourWsRemovesALateralOffsetByCrabbingWithoutTurning) {
  const VehicleProfile p = test::paper_prototype();
  const auto path = std::make_shared<const PathReference>(scenario("straight lane").plan);
  PathTracker t = make_tracker(path, p, config("4ws"), 0.02);
  SimOptions so;
  so.perfect_actuators = true;
  so.body = BodyModel::kinematic;
  Simulator sim(p, so, {0.0, 0.15, 0.0});  // 15 cm left of the lane, heading along it
  double max_heading = 0.0, last_offset = 0.15;
  for (int step = 0; step < 600 && !t.finished(); ++step) {
    const StepResult r = t.step(sim.measured_pose(), sim.wheels());
    sim.command(r.setpoints);
    sim.advance(sim.time_s() + 0.02);
    max_heading = std::max(max_heading, std::abs(sim.true_pose().yaw_rad));
    last_offset = sim.true_pose().y_m;
  }
  EXPECT_LT(std::abs(last_offset), 0.005);
  EXPECT_LT(max_heading, deg_to_rad(0.5));  // the body never turned: the correction was a crab
}

TEST(Tracker, ANonFinitePoseBrakesWithAReasonWithinTheActuatorsLimits) {
  const VehicleProfile p = test::paper_prototype();
  const auto path = std::make_shared<const PathReference>(scenario("straight lane").plan);
  PathTracker t = make_tracker(path, p, config("4ws"), 0.02);
  // Drive until at speed, then lose the pose.
  StepResult r;
  Pose2 pose = scenario("straight lane").plan.samples.front().pose();
  for (int k = 0; k < 200; ++k) {
    r = t.step(pose, r.setpoints);
    pose.x_m += r.twist.vx_mps * 0.02;
  }
  ASSERT_GT(r.setpoints[0].speed_mps, 0.5);
  const double before = r.setpoints[0].speed_mps;
  r = t.step({std::nan(""), 0.0, 0.0}, r.setpoints);
  ASSERT_TRUE(r.stop_reason);
  // It brakes at the drive's limit, not at once.
  EXPECT_NEAR(r.setpoints[0].speed_mps, before - std::max(p.drive.max_accel_mps2, p.drive.brake_decel_mps2) * 0.02, 1e-9);
  for (int k = 0; k < 100; ++k) r = t.step({std::nan(""), 0.0, 0.0}, r.setpoints);
  for (const WheelState& w : r.setpoints) EXPECT_EQ(w.speed_mps, 0.0);
}

// A controller that drives straight on and keeps the speeds it was handed.
class SpeedRecorder final : public Controller {
 public:
  SpeedRecorder(const ControllerSetup& s, std::vector<double>& speeds) : Controller(s), speeds_(speeds) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "speed recorder"; }
  [[nodiscard]] ControlOutput drive(const ControlContext& c) noexcept override {
    speeds_.push_back(c.speed_mps);
    return realise(c, {c.direction * c.speed_mps, 0.0, 0.0});
  }

 private:
  std::vector<double>& speeds_;
};

// At a segment's first sample the plan is at rest, and a noisy pose is
// often behind it: the speed a controller is handed is then the plan's a
// little on, never the braking bound to the segment's end (metres per
// second on a long lane: the MPC predicted with it and turned off the
// vineyard's lanes).
TEST(Tracker, AControllerIsNeverHandedMoreThanThePlansSpeedAtASegmentsStart) {
  const VehicleProfile p = test::paper_prototype();
  const planner::Trajectory& plan = scenario("straight lane").plan;
  double fastest = 0.0;
  for (const planner::TrajectorySample& s : plan.samples) fastest = std::max(fastest, s.speed_mps);
  std::vector<double> speeds;
  ControllerSetup setup;
  setup.profile = p;
  PathTracker t(std::make_shared<const PathReference>(plan), p, std::make_unique<SpeedRecorder>(setup, speeds), TrackerOptions{});
  const Pose2 start = plan.samples.front().pose();
  for (const double behind_m : {0.0, 0.02, 0.05}) {
    const Pose2 seen{start.x_m - behind_m * std::cos(start.yaw_rad), start.y_m - behind_m * std::sin(start.yaw_rad), start.yaw_rad};
    StepResult r;
    for (int k = 0; k < 100; ++k) r = t.step(seen, r.setpoints);
  }
  ASSERT_FALSE(speeds.empty());
  for (const double v : speeds) {
    EXPECT_GT(v, 0.0);
    EXPECT_LE(v, fastest);
  }
}

TEST(Tracker, TheRealActuatorsStillFinishWithinCentimetresAndRepeatPerSeed) {
  const VehicleProfile p = test::paper_prototype();
  SimOptions so;
  so.pose_noise_m = 0.02;
  so.latency_s = 0.05;
  const RunResult r = run_closed_loop(scenario("straight lane").plan, p, config("4ws", so), so);
  EXPECT_TRUE(r.metrics.finished);
  EXPECT_LT(r.metrics.cross_track_rms_m, 0.02);
  EXPECT_TRUE(checks::SetpointsWithinActuators(r, p, 0.02));
  const RunResult again = run_closed_loop(scenario("straight lane").plan, p, config("4ws", so), so);
  EXPECT_EQ(again.metrics.cross_track_rms_m, r.metrics.cross_track_rms_m);
  so.seed = 2;
  EXPECT_NE(run_closed_loop(scenario("straight lane").plan, p, config("4ws", so), so).metrics.cross_track_rms_m,
            r.metrics.cross_track_rms_m);
}

// Latency is predicted through, not needed: without it the MPC starts its
// horizon from the twist the wheels hold, as with it, and tracks the turns
// as well (a controller that forgot that twist without latency turned from
// the plan's curvature every step: 4 cm p95 on the U-turn against 0.8).
TEST(Tracker, TheMpcTracksTheTurnsAsWellWithoutLatencyAsWithIt) {
  const VehicleProfile p = test::paper_prototype();
  for (const char* name : {"headland U-turn", "S-curve weave"}) {
    for (const std::uint64_t seed : {std::uint64_t{1}, std::uint64_t{2}}) {
      SimOptions so;
      so.pose_noise_m = 0.02;
      so.seed = seed;
      const double without = run_closed_loop(scenario(name).plan, p, config("mpc", so), so).metrics.cross_track_p95_m;
      so.latency_s = 0.05;
      const double with = run_closed_loop(scenario(name).plan, p, config("mpc", so), so).metrics.cross_track_p95_m;
      EXPECT_LE(without, 1.5 * with + 0.002) << name << ", seed " << seed;
    }
  }
}

// The property behind "what the robot is sent, it can do": every controller,
// every scenario it can drive, at every speed of the benchmark, with white
// and RTK pose error and latency: no setpoint beyond the steering's rate,
// acceleration or range, or the drive's speed or acceleration.
TEST(Tracker, EverySetpointOfEveryControllerIsWithinTheActuatorsOverTheSuite) {
  const VehicleProfile p = test::paper_prototype();
  // Under the sanitizers the slowest and the fastest speed.
  const std::vector<double> speeds = test::kSanitized ? std::vector<double>{0.5, 2.778} : std::vector<double>{0.5, 1.0, 2.0, 2.778};
  for (const double speed : speeds) {
    const std::vector<Scenario> suite = default_scenarios(p, speed);
    for (const Scenario& sc : suite) {
      for (const ControllerInfo* c : controllers()) {
        if (why_not_driveable(*c, sc.plan, p)) continue;
        // The predictive ones cost 0.2 and 3 ms a step: at the fastest speed with RTK error, MPPI with a small batch.
        const bool costly = c->name == std::string_view("mpc") || c->name == std::string_view("mppi-omni");
        if (costly && speed != 2.778) continue;
        for (const PoseErrorKind e : {PoseErrorKind::white, PoseErrorKind::rtk}) {
          if (costly && e == PoseErrorKind::white) continue;
          SimOptions so;
          so.pose_error = e;
          so.pose_noise_m = e == PoseErrorKind::white ? 0.02 : 0.0;
          so.latency_s = 0.05;
          so.seed = 3;
          TrackerConfig tc = config(std::string(c->name), so);
          if (c->name == std::string_view("mppi-omni")) tc.gains["batch"] = 20, tc.gains["time_steps"] = 20;
          const RunResult r = run_closed_loop(sc.plan, p, tc, so);
          EXPECT_TRUE(checks::SetpointsWithinActuators(r, p, 0.02)) << c->name << " on " << sc.name << " at " << speed << " m/s";
          EXPECT_EQ(r.metrics.stopped_steps, 0) << c->name << " on " << sc.name << " at " << speed << " m/s";
          EXPECT_LE(r.metrics.peak_steer_rate_radps, p.steering.rate_max_radps * (1 + 1e-9));
          EXPECT_LE(r.metrics.peak_steer_accel_radps2, p.steering.accel_max_radps2 * (1 + 1e-6));
        }
      }
    }
  }
}

TEST(Controllers, TheTableHasUniqueNamesAndGainsWithinTheirRanges) {
  std::set<std::string_view> names;
  for (const ControllerInfo* c : controllers()) {
    EXPECT_TRUE(names.insert(c->name).second) << c->name;
    EXPECT_EQ(find_controller(c->name), c);
    for (const GainSpec& g : c->gains) {
      EXPECT_LE(g.min, g.default_value) << c->name << " " << g.name;
      EXPECT_LE(g.default_value, g.max) << c->name << " " << g.name;
      EXPECT_FALSE(g.help.empty());
    }
    EXPECT_NE(controller_names().find(std::string(c->name)), std::string::npos);
  }
  EXPECT_EQ(find_controller("fly"), nullptr);
  EXPECT_THAT([] { (void)controller_named("fly", "--controller"); },
              testing::ThrowsMessage<Error>(testing::HasSubstr("--controller: 'fly' is not 4ws")));
}

TEST(Controllers, UnknownGainsAndGainsOutOfRangeAreRefusedNamingThem) {
  const VehicleProfile p = test::paper_prototype();
  const auto path = std::make_shared<const PathReference>(scenario("straight lane").plan);
  TrackerConfig c = config("4ws");
  c.gains = {{"kp", 1.0}};
  EXPECT_THAT([&] { (void)make_tracker(path, p, c, 0.02); }, testing::ThrowsMessage<Error>(testing::HasSubstr("unknown gain 'kp'")));
  c.gains = {{"k_lateral_1pm", -1.0}};
  EXPECT_THAT([&] { (void)make_tracker(path, p, c, 0.02); },
              testing::ThrowsMessage<Error>(testing::HasSubstr("k_lateral_1pm of 4ws must be in")));
  c.gains = {{"k_stanley", 1.0}};  // another controller's
  EXPECT_THAT([&] { (void)make_tracker(path, p, c, 0.02); }, testing::ThrowsMessage<Error>(testing::HasSubstr("unknown gain 'k_stanley'")));
  c.gains = {{"min_speed_mps", 0.1}};  // the tracker's own: every controller takes it
  EXPECT_NO_THROW((void)make_tracker(path, p, c, 0.02));
}

TEST(Controllers, FrontSteeredBaselinesRefuseWhatTheyCannotDrive) {
  const VehicleProfile p = test::paper_prototype();
  for (const char* name : {"pure-pursuit", "stanley"}) {
    const ControllerInfo& c = controller_named(name, "controller");
    EXPECT_FALSE(c.can.steers_rear);
    EXPECT_THAT(why_not_driveable(c, scenario("crab shift").plan, p).value_or(""), testing::HasSubstr("cannot crab"));
    EXPECT_THAT(why_not_driveable(c, scenario("headland U-turn").plan, p).value_or(""), testing::HasSubstr("tighter than"));
    EXPECT_FALSE(why_not_driveable(c, scenario("straight lane").plan, p));
    EXPECT_FALSE(why_not_driveable(c, scenario("S-curve weave").plan, p));
    EXPECT_THROW((void)run_closed_loop(scenario("crab shift").plan, p, config(name), SimOptions{}), Error);
  }
  for (const ControllerInfo* c : controllers()) {
    if (c->can.steers_rear) {
      EXPECT_FALSE(why_not_driveable(*c, scenario("crab shift").plan, p)) << c->name;
    }
  }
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
