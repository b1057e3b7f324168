// "What the robot is sent, it can do" on the plans users drive, not only on
// the benchmark's scenarios: the real vineyard planned as `rowpilot plan
// --max-reverse-m 3` plans it (smoothed), and plans of fields across the
// generator's range, smoothed and as planned (stop, re-steer, go; crabs and
// pivots). Every controller that can drive the plan follows it under the
// benchmark's base condition, and every setpoint is checked from the log
// against the profile's steering and drive limits.

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <string_view>

#include "rowpilot/core/error.hpp"
#include "rowpilot/maps/generator.hpp"
#include "rowpilot/pipeline/field_plan.hpp"
#include "rowpilot/tracker/controller.hpp"
#include "rowpilot/tracker/run.hpp"
#include "support/field_sweep.hpp"
#include "support/test_data.hpp"
#include "tracker/actuator_checks.hpp"

namespace rowpilot::pipeline {
namespace {

#if defined(__SANITIZE_ADDRESS__)
// Under the sanitizers: memory errors on the same code paths, over fewer
// and shorter plans; the ci preset checks the property over all of them.
constexpr bool kSanitized = true;
constexpr int kGeneratedFields = 2;
#else
constexpr bool kSanitized = false;
constexpr int kGeneratedFields = 10;
#endif

using tracker::ControllerInfo;

// The first `lanes` lanes of a plan and the transitions between them.
planner::Trajectory first_lanes(const planner::Trajectory& t, int lanes) {
  planner::Trajectory out = t;
  int seen = 0;
  for (std::size_t i = 0; i + 1 < t.samples.size(); ++i) {
    const bool lane_ends = t.samples[i].kind == planner::SegmentKind::lane && t.samples[i + 1].kind != planner::SegmentKind::lane;
    if (lane_ends && ++seen == lanes) {
      out.samples.resize(i + 1);
      break;
    }
  }
  return out;
}

// The benchmark's base condition: 2 cm white pose noise, 50 ms latency,
// tyres on dry ground.
tracker::SimOptions base_condition(std::uint64_t seed) {
  tracker::SimOptions so;
  so.pose_noise_m = 0.02;
  so.latency_s = 0.05;
  so.seed = seed;
  return so;
}

// rowpilot's own controllers, which must also finish: mpc (the default)
// every plan, 4ws every plan made with its transits at 1 m/s
// (`--transit-speed 1`, as docs/cli.md says to plan for it: it oscillates
// on the transits' fast straights). The baselines must keep within the
// actuators, and how well they follow is the benchmark's measure
// (pure-pursuit-4ws and mppi-omni do not finish some of the generated
// plans' forward U-turns at 3 m spacing).
bool must_finish(const ControllerInfo& c, bool transits_capped) { return c.name == "mpc" || (transits_capped && c.name == "4ws"); }

// Follows `plan` with `c` and checks every setpoint; false when `c` cannot
// drive it (a front-steered law on a crab or a tight turn).
bool follow_within_limits(const planner::Trajectory& plan, const VehicleProfile& v, const ControllerInfo& c, const std::string& what,
                          bool transits_capped = false) {
  if (const auto why = tracker::why_not_driveable(c, plan, v)) {
    EXPECT_FALSE(c.can.steers_rear) << c.name << " refuses " << what << ": " << *why;
    return false;
  }
  const tracker::SimOptions so = base_condition(7);
  const tracker::TrackerConfig tc{std::string(c.name), {}, so.latency_s, so.seed};
  const tracker::RunResult r = tracker::run_closed_loop(plan, v, tc, so);
  EXPECT_TRUE(tracker::checks::SetpointsWithinActuators(r, v, 0.02)) << c.name << " on " << what;
  EXPECT_LE(r.metrics.peak_steer_rate_radps, v.steering.rate_max_radps * (1 + 1e-9)) << c.name << " on " << what;
  EXPECT_LE(r.metrics.peak_steer_accel_radps2, v.steering.accel_max_radps2 * (1 + 1e-6)) << c.name << " on " << what;
  EXPECT_EQ(r.metrics.stopped_steps, 0) << c.name << " on " << what;
  if (must_finish(c, transits_capped)) {
    EXPECT_TRUE(r.metrics.finished) << c.name << " on " << what;
    EXPECT_EQ(r.metrics.lanes_completed, r.metrics.lanes_total) << c.name << " on " << what;
  }
  return true;
}

bool named(const ControllerInfo& c, std::string_view name) { return c.name == name; }

// How many lanes of the vineyard each controller follows: all of them with
// 4ws (on the plan with its transits at 1 m/s); the first ones, with their
// turns, with the others (the predictive ones cost 0.2 to 3 ms a step: a
// whole 10,000 s plan is the benchmark's job, not a test's).
int vineyard_lanes(const ControllerInfo& c) {
  if (named(c, "4ws")) return 0;  // all
  if (named(c, "mpc")) return 3;
  if (named(c, "mppi-omni")) return 1;
  return 8;
}

TEST(TrackingSweep, EveryControllerStaysWithinTheActuatorsOnTheVineyardsPlan) {
  if (kSanitized) GTEST_SKIP() << "the whole vineyard is checked in the ci preset";
  const VehicleProfile v = test::paper_prototype();
  const PreparedField field = prepare_field(test::source_path("examples/fields/jojos_vineyard.geojson"), v);
  PlanJob job;
  const FieldPlan planned = plan_field(field, job);  // the default policy: lanes forwards, at most 3 m backwards at a time
  ASSERT_EQ(planned.plan.driving.reverse, ReverseUse::transitions);
  ASSERT_TRUE(planned.plan.skipped.empty());
  job.plan.limits.transit_speed_mps = 1.0;
  const FieldPlan capped = plan_field(field, job);
  int followed = 0;
  for (const ControllerInfo* c : tracker::controllers()) {
    // The predictive controllers cost 0.2 to 3 ms a step: the first lanes and turns, not all 10,000 s.
    const int lanes = vineyard_lanes(*c);
    const bool slow = named(*c, "4ws");
    const planner::Trajectory& whole = (slow ? capped : planned).plan.trajectory;
    const planner::Trajectory plan = lanes > 0 ? first_lanes(whole, lanes) : whole;
    followed += follow_within_limits(plan, v, *c, slow ? "the vineyard, --transit-speed 1" : "the vineyard", slow) ? 1 : 0;
  }
  EXPECT_GE(followed, 4);  // every controller that steers the rear
}

TEST(TrackingSweep, EveryControllerStaysWithinTheActuatorsOnGeneratedPlans) {
  const VehicleProfile v = test::paper_prototype();
  test::FieldSweep sweep(v.geometry, 20261221, test::SweepRanges{6, 30.0});
  int plans = 0, followed = 0;
  for (int i = 0; i < kGeneratedFields; ++i) {
    const maps::SyntheticFieldSpec spec = sweep.next(i);
    const bool smoothed = i % 2 == 0;
    const std::string what =
        "generated field " + std::to_string(i) + (smoothed ? " (smoothed)" : " (as planned)") + ": " + test::describe(spec);
    PlanJob job;
    job.plan.allow_partial = true;
    if (!smoothed) job.smooth.reset();
    FieldPlan planned, capped;
    try {
      const PreparedField field = prepare_field(maps::generate_field(spec), v);
      planned = plan_field(field, job);
      job.plan.limits.transit_speed_mps = 1.0;
      capped = plan_field(field, job);
    } catch (const Error& e) {
      ASSERT_EQ(e.kind(), ErrorKind::infeasible) << what << ": " << e.what();
      continue;  // no lane, or none reachable: tests/planner/plan_sweep_test.cpp checks why
    }
    ++plans;
    const auto cut = [](const FieldPlan& f) { return kSanitized ? first_lanes(f.plan.trajectory, 2) : f.plan.trajectory; };
    const planner::Trajectory plan = cut(planned);
    for (const ControllerInfo* c : tracker::controllers()) {
      // mpc on every plan; MPPI (2.3 ms a step) on the first fields' first
      // lane, at its defaults (a smaller batch does not finish the turns).
      const bool mppi = named(*c, "mppi-omni");
      if (mppi && (kSanitized || i >= 2)) continue;
      followed += follow_within_limits(mppi ? first_lanes(plan, 1) : plan, v, *c, what) ? 1 : 0;
    }
    EXPECT_TRUE(follow_within_limits(cut(capped), v, tracker::controller_named("4ws", "test"), what + ", --transit-speed 1", true));
  }
  EXPECT_GE(plans, kGeneratedFields / 2);
  EXPECT_GE(followed, 2 * plans);
}

}  // namespace
}  // namespace rowpilot::pipeline
