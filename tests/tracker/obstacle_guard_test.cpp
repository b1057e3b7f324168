// Obstacles reported while the robot drives: the hazard ahead is the first
// sample whose footprint comes within the margin, and nothing before it is;
// in closed loop on the simulator's actuators and tyres the robot stops at
// least the margin before an obstacle that appears beyond the braking
// distance, says so and stops as soon as it can for one inside it, never
// touches either, ignores one beside its path, and drives on to the end
// once the obstacle is cleared or its lifetime ends.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "actuator_checks.hpp"
#include "rowpilot/core/angles.hpp"
#include "rowpilot/tracker/obstacle_guard.hpp"
#include "rowpilot/tracker/run.hpp"
#include "rowpilot/tracker/scenarios.hpp"
#include "support/test_data.hpp"

namespace rowpilot::tracker {
namespace {

using testing::HasSubstr;

const Scenario& scenario(const std::string& name) {
  static const std::vector<Scenario> all = default_scenarios(test::paper_prototype());
  for (const Scenario& s : all) {
    if (s.name == name) return s;
  }
  throw std::runtime_error("no scenario " + name);
}

bool logged(const ObstacleRunReport& r, const std::string& text) {
  return std::any_of(r.events.begin(), r.events.end(), [&](const ObstacleEvent& e) { return e.text.find(text) != std::string::npos; });
}

TEST(ObstacleGuard, TheHazardIsTheFirstSampleWithinTheMarginAndNothingBeforeIt) {
  const VehicleProfile p = test::paper_prototype();
  const double margin = p.safety.obstacle_margin_m;
  const PathReference path(scenario("headland U-turn").plan);
  const auto& samples = path.trajectory().samples;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> pick(0.0, 1.0);
  int found = 0;
  for (int n = 0; n < 200; ++n) {
    const planner::TrajectorySample& at = samples[static_cast<std::size_t>(pick(rng) * static_cast<double>(samples.size() - 1))];
    maps::ObstacleSet set;
    ASSERT_FALSE(set.apply(
        maps::disc_obstacle("o", {at.x_m + 3.0 * (pick(rng) - 0.5), at.y_m + 3.0 * (pick(rng) - 0.5)}, 0.05 + 0.5 * pick(rng)), 0));
    const maps::LiveObstacle& o = set.obstacles()[0];
    const auto h = first_hazard(path, 0, 0, set.obstacles(), p.geometry, margin);
    const std::size_t end = h ? h->sample : samples.size();
    for (std::size_t i = 0; i < end; ++i) {
      ASSERT_GE(maps::obstacle_clearance(o, p.geometry, samples[i].pose()), margin) << "sample " << i << " of obstacle " << n;
    }
    if (!h) continue;
    ++found;
    EXPECT_LT(h->clearance_m, margin + 0.2);
    EXPECT_LE(h->hold.sample, h->sample);
    // Where to stand: clear of it, unless the robot is within the margin already (it stands at once).
    if (h->sample > 0) {
      EXPECT_GE(maps::obstacle_clearance(o, p.geometry, samples[h->hold.sample].pose()), margin) << n;
    } else {
      EXPECT_EQ(h->hold.sample, 0u) << n;
    }
    const Segment& g = path.segments()[h->hold.segment];
    EXPECT_TRUE(h->hold.sample >= g.first && h->hold.sample < g.last) << n;
  }
  EXPECT_GT(found, 40);  // the draws hit the path often enough to test it
}

// The straight 20 m lane at 1 m/s, on the real actuators and tyres with 1 cm pose noise.
struct Appearance {
  double gap_m;     // from the footprint's front to the obstacle when it appears
  double offset_m;  // left of the path
  double radius_m;
  double lifetime_s;
};

RunResult drive_into(const Appearance& a, std::uint64_t seed) {
  const VehicleProfile p = test::paper_prototype();
  SimOptions so;
  so.pose_noise_m = 0.01;
  so.seed = seed;
  RunOptions ro;
  bool placed = false;
  ro.obstacles = [&, a](double, const Pose2& pose) {
    std::vector<maps::ObstacleReport> out;
    if (!placed && pose.x_m >= 4.0) {  // cruising
      placed = true;
      const double ahead = 0.5 * p.geometry.footprint_length_m + a.gap_m + a.radius_m;
      out.push_back(maps::disc_obstacle("o", {pose.x_m + ahead, a.offset_m}, a.radius_m, a.lifetime_s));
    }
    return out;
  };
  return run_closed_loop(scenario("straight lane").plan, p, {"mpc", {}, 0.0, seed}, so, ro);
}

TEST(ObstacleGuard, ItStopsTheMarginBeforeAnObstacleBeyondTheBrakingDistanceAndDrivesOnAfterIt) {
  const VehicleProfile p = test::paper_prototype();
  const double margin = p.safety.obstacle_margin_m;
  const ObstacleGuard guard(p);
  // At the lane's 1 m/s, with the motors' lag.
  const double braking = guard.braking_distance_m(1.0, p.drive.motor_time_constant_s);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> pick(0.0, 1.0);
  double least = 1e9, most = 0.0;
  const int runs = test::kSanitized ? 4 : 16;
  for (int n = 0; n < runs; ++n) {
    const double gap = margin + braking + 0.1 + 8.0 * pick(rng);
    // It stands until the robot, at 1 m/s, has stood for about 3 s before it.
    const Appearance a{gap, 0.6 * (pick(rng) - 0.5), 0.05 + 0.4 * pick(rng), gap + 4.0};
    const RunResult r = drive_into(a, static_cast<std::uint64_t>(n + 1));
    const ObstacleRunReport& o = r.obstacles;
    ASSERT_TRUE(o.min_clearance_m) << n;
    EXPECT_EQ(o.collision_steps, 0u) << n;
    EXPECT_GE(*o.min_clearance_m, margin - 0.02) << "run " << n << ", gap " << a.gap_m;
    EXPECT_LE(*o.min_clearance_m, margin + 0.25) << "run " << n << ": it stopped far too early";
    EXPECT_EQ(o.counts.holds, 1u) << n;
    EXPECT_EQ(o.counts.too_close, 0u) << n;
    EXPECT_GT(o.held_steps, 100u) << n;  // it stood, for seconds
    EXPECT_TRUE(logged(o, "its lifetime ended")) << n;
    EXPECT_TRUE(logged(o, "driving on")) << n;
    EXPECT_TRUE(r.metrics.finished) << n;
    EXPECT_EQ(r.metrics.lanes_completed, r.metrics.lanes_total) << n;
    EXPECT_TRUE(checks::SetpointsWithinActuators(r, p, 0.02)) << n;
    least = std::min(least, *o.min_clearance_m);
    most = std::max(most, *o.min_clearance_m);
  }
  RecordProperty("clearance_at_stop_m", std::to_string(least) + " to " + std::to_string(most));
}

TEST(ObstacleGuard, InsideTheBrakingDistanceItSaysSoAndStopsAsSoonAsItCan) {
  const VehicleProfile p = test::paper_prototype();
  const double margin = p.safety.obstacle_margin_m;
  const double braking = ObstacleGuard(p).braking_distance_m(1.0, p.drive.motor_time_constant_s);
  // The hold point lies 0.1 m ahead: well inside the braking distance.
  const RunResult r = drive_into({margin + 0.1 + braking * 0.5, 0.0, 0.2, 2.0}, 1);
  const ObstacleRunReport& o = r.obstacles;
  EXPECT_EQ(o.counts.too_close, 1u);
  EXPECT_TRUE(logged(o, "inside the braking distance"));
  EXPECT_EQ(o.collision_steps, 0u);
  ASSERT_TRUE(o.min_clearance_m);
  EXPECT_LT(*o.min_clearance_m, margin);                      // it could not keep the margin ...
  EXPECT_GT(*o.min_clearance_m, 0.05);                        // ... but stopped within its braking distance
  EXPECT_TRUE(checks::SetpointsWithinActuators(r, p, 0.02));  // braking no harder than the wheels can
  EXPECT_TRUE(r.metrics.finished);
}

TEST(ObstacleGuard, AnObstacleBesideThePathDoesNotStopTheRobot) {
  const VehicleProfile p = test::paper_prototype();
  const double beside = 0.5 * p.geometry.footprint_width_m + p.safety.obstacle_margin_m + 0.3 + 0.1;
  const RunResult r = drive_into({3.0, beside, 0.3, 0.0}, 1);
  const RunResult none = run_closed_loop(scenario("straight lane").plan, p, {"mpc", {}, 0.0, 1}, [] {
    SimOptions so;
    so.pose_noise_m = 0.01;
    return so;
  }());
  EXPECT_EQ(r.obstacles.counts.reported, 1u);
  EXPECT_EQ(r.obstacles.counts.holds, 0u);
  EXPECT_EQ(r.obstacles.held_steps, 0u);
  EXPECT_TRUE(r.metrics.finished);
  EXPECT_NEAR(r.metrics.time_s, none.metrics.time_s, 1e-9);
}

TEST(ObstacleGuard, AClearReportLiftsTheHoldAndAnInTurnObstacleIsKeptClearOf) {
  const VehicleProfile p = test::paper_prototype();
  const planner::Trajectory& turn = scenario("headland U-turn").plan;
  // An obstacle on the turn's apex, reported at the start and cleared once the robot has stood 2 s.
  const planner::TrajectorySample& apex = turn.samples[turn.samples.size() / 2];
  RunOptions ro;
  bool sent = false, cleared = false;
  Pose2 last{};
  double moved_m = 0.0, still_since = 0.0;
  ro.obstacles = [&](double t, const Pose2& pose) {
    std::vector<maps::ObstacleReport> out;
    if (!sent) sent = true, out.push_back(maps::disc_obstacle("apex", {apex.x_m, apex.y_m}, 0.2)), last = pose;
    const double step = std::hypot(pose.x_m - last.x_m, pose.y_m - last.y_m);
    if (step > 1e-4) moved_m += step, still_since = t, last = pose;
    if (!cleared && moved_m > 1.0 && t > still_since + 2.0) cleared = true, out.push_back(maps::clear_obstacle("apex"));
    return out;
  };
  SimOptions so;
  so.pose_noise_m = 0.01;
  const RunResult r = run_closed_loop(turn, p, {"mpc", {}, 0.0, 1}, so, ro);
  EXPECT_EQ(r.obstacles.collision_steps, 0u);
  EXPECT_TRUE(cleared);
  EXPECT_EQ(r.obstacles.counts.holds, 1u);
  EXPECT_EQ(r.obstacles.counts.resumed, 1u);
  EXPECT_TRUE(logged(r.obstacles, "reported: clear 'apex'"));
  EXPECT_TRUE(r.metrics.finished);
  EXPECT_TRUE(checks::SetpointsWithinActuators(r, p, 0.02));
}

// A hold in a later segment, past its first sample: the robot drives the
// segments before it, re-steers, and drives up to the hold.
TEST(ObstacleGuard, AHoldInALaterSegmentIsDrivenUpTo) {
  const VehicleProfile p = test::paper_prototype();
  const double margin = p.safety.obstacle_margin_m;
  int tried = 0;
  for (const Scenario& sc : default_scenarios(p)) {
    const PathReference path(sc.plan);
    if (path.segments().size() < 2) continue;
    const Segment& last = path.segments().back();
    if (last.pivot || last.length_m < 3.0) continue;
    ++tried;
    const planner::TrajectorySample& mid = sc.plan.samples[(last.first + last.last) / 2];
    RunOptions ro;
    bool sent = false;
    ro.obstacles = [&](double, const Pose2&) {
      std::vector<maps::ObstacleReport> out;
      if (!sent) sent = true, out.push_back(maps::disc_obstacle("o", {mid.x_m, mid.y_m}, 0.2));
      return out;
    };
    ro.time_limit_factor = 1.0;  // it stands before the obstacle to the end
    const RunResult r = run_closed_loop(sc.plan, p, {"mpc", {}, 0.0, 1}, SimOptions{}, ro);
    ASSERT_TRUE(r.obstacles.min_clearance_m) << sc.name;
    EXPECT_EQ(r.obstacles.collision_steps, 0u) << sc.name;
    EXPECT_GE(*r.obstacles.min_clearance_m, margin - 0.02) << sc.name;
    EXPECT_LE(*r.obstacles.min_clearance_m, margin + 0.25) << sc.name << ": it did not drive up to the hold";
    EXPECT_EQ(r.log.back().segment, path.segments().size() - 1) << sc.name;
  }
  EXPECT_GE(tried, 1);
}

}  // namespace
}  // namespace rowpilot::tracker
