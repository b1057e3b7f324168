// Dodging an obstacle in a lane (planner/replan.hpp): over a sweep of
// obstacles across a lane, every dodge keeps the obstacle margin and clear
// of the rows, leaves and rejoins the plan with its pose and speed, keeps
// the samples before it and the rest of the plan (shifted in time), drives
// without a stop within the steering's rate and acceleration; an obstacle
// that leaves no room, one too close and one outside a lane are refused
// with the reason. In closed loop on the simulator's actuators and tyres
// the robot rolls round an obstacle near a row without stopping or
// touching it and finishes every lane once; one in the lane's middle still
// stops it. An obstacle on a headland turn gets a new way from a stop after
// the lane to the next lane (every turn of the plan), and one walking
// across the headland while the robot turns is never touched. Streamed to the emulated firmware, the dodge goes in under the
// moving robot: a SETPOINT every period, no stop, every lane done once.

#include "rowpilot/planner/replan.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "emulated_stream.hpp"
#include "rowpilot/firmware/emulator.hpp"
#include "rowpilot/maps/generator.hpp"
#include "rowpilot/pipeline/field_plan.hpp"
#include "rowpilot/planner/smoother.hpp"
#include "rowpilot/tracker/obstacle_guard.hpp"
#include "rowpilot/tracker/run.hpp"
#include "support/test_data.hpp"
#include "tracker/actuator_checks.hpp"

namespace rowpilot::planner {
namespace {

using testing::AnyOf;
using testing::HasSubstr;

struct Planned {
  pipeline::PreparedField field;
  Trajectory plan;
  Trajectory one_lane;  // the second lane alone, from the start and back: the closed-loop runs
};

// Four rows 2.4 m apart (the vineyard's spacing), 40 m long: three lanes between them and two outside.
const Planned& setup() {
  static const Planned s = [] {
    maps::SyntheticFieldSpec spec;
    spec.rows = 4;
    spec.spacing_m = 2.4;
    spec.length_m = 40.0;
    Planned out{pipeline::prepare_field(maps::generate_field(spec), test::paper_prototype()), {}, {}};
    out.plan = pipeline::plan_field(out.field).plan.trajectory;
    pipeline::PlanJob job;
    job.plan.lanes = std::vector<std::size_t>{1};
    out.one_lane = pipeline::plan_field(out.field, job).plan.trajectory;
    return out;
  }();
  return s;
}

maps::LiveObstacle disc(const std::string& id, Vec2 centre, double radius) {
  maps::ObstacleSet set;
  EXPECT_FALSE(set.apply(maps::disc_obstacle(id, centre, radius), 0.0));
  return set.obstacles().front();
}

// The first sample within the margin (and half a sample's sweep) of the obstacle, as the guard finds it.
std::optional<std::size_t> blocked_at(const Trajectory& t, const maps::LiveObstacle& o, const VehicleProfile& p, std::size_t from) {
  for (std::size_t i = from; i < t.samples.size(); ++i) {
    if (maps::obstacle_clearance(o, p.geometry, t.samples[i].pose()) < p.safety.obstacle_margin_m + 0.05) return i;
  }
  return std::nullopt;
}

// The middle of the longest stretch of lane samples driven without a stop: where it runs, and its heading.
std::pair<std::size_t, std::size_t> a_lane(const Trajectory& t) {
  std::size_t best_first = 0, best_last = 0;
  for (std::size_t i = 0; i < t.samples.size();) {
    std::size_t j = i;
    const bool lane = t.samples[i].kind == SegmentKind::lane;
    while (lane && j + 1 < t.samples.size() && t.samples[j + 1].kind == SegmentKind::lane &&
           t.samples[j + 1].lane_id == t.samples[i].lane_id)
      ++j;
    if (lane && j - i > best_last - best_first) best_first = i, best_last = j;
    i = j + 1;
  }
  return {best_first, best_last};
}

// The middle of that stretch, and the direction to its left.
struct LaneMiddle {
  std::size_t first, last;
  const TrajectorySample& mid;
  Vec2 left;
};
LaneMiddle lane_middle(const Trajectory& t) {
  const auto [first, last] = a_lane(t);
  const TrajectorySample& mid = t.samples[(first + last) / 2];
  return {first, last, mid, {-std::sin(mid.heading_rad), std::cos(mid.heading_rad)}};
}

void check_splice(const Trajectory& old, const Splice& sp, const maps::LiveObstacle& o, const VehicleProfile& p, const std::string& what) {
  const Trajectory& t = sp.trajectory;
  ASSERT_NO_THROW(validate(t)) << what;
  ASSERT_GE(sp.first, 1u);
  // Before it, the old samples exactly; after it, the old ones shifted by the delay.
  for (std::size_t i = 0; i < sp.first; ++i) {
    ASSERT_EQ(t.samples[i].t_s, old.samples[i].t_s) << what << " sample " << i;
    ASSERT_EQ(t.samples[i].x_m, old.samples[i].x_m) << what << " sample " << i;
    ASSERT_EQ(t.samples[i].speed_mps, old.samples[i].speed_mps) << what << " sample " << i;
  }
  ASSERT_EQ(t.samples.size() - sp.rejoin, old.samples.size() - sp.rejoin_old) << what;
  for (std::size_t i = sp.rejoin, j = sp.rejoin_old; i < t.samples.size(); ++i, ++j) {
    ASSERT_NEAR(t.samples[i].t_s, old.samples[j].t_s + sp.delay_s, 1e-9) << what;
    ASSERT_EQ(t.samples[i].x_m, old.samples[j].x_m) << what;
    ASSERT_EQ(t.samples[i].speed_mps, old.samples[j].speed_mps) << what;
    ASSERT_EQ(t.samples[i].mode, old.samples[j].mode) << what;
  }
  // The new stretch: rolled through (no stop), clear of the obstacle by the margin and of the rows, in its lane.
  const maps::FootprintChecker checker = setup().field.layout.checker(p.geometry);
  for (std::size_t i = sp.first; i < sp.rejoin; ++i) {
    const TrajectorySample& s = t.samples[i];
    EXPECT_GT(s.speed_mps, 0.05) << what << ": it stops at sample " << i;
    EXPECT_GE(maps::obstacle_clearance(o, p.geometry, s.pose()), p.safety.obstacle_margin_m) << what << " sample " << i;
    EXPECT_GE(checker.clearance(s.pose()), 0.0) << what << " sample " << i;
    EXPECT_EQ(s.kind, SegmentKind::lane);
    EXPECT_EQ(s.lane_id, old.samples[sp.first - 1].lane_id);
    EXPECT_LE(std::abs(s.crab_rad), std::abs(sp.crab_rad) + 1e-9);
    EXPECT_NEAR(s.heading_rad, old.samples[sp.first - 1].heading_rad, 2e-3) << what;
  }
  EXPECT_GT(sp.delay_s, -1e-9) << what << ": a dodge is never faster than the lane";
  // The steering follows it at its rate and acceleration, as planned paths do.
  const MotionModel model(p, MotionLimits{});
  const PathStats st = path_stats(t, model, checker);
  for (const double rate : st.peak_steer_rate_radps) EXPECT_LE(rate, 1.02 * st.steer_rate_limit_radps) << what;
  EXPECT_LE(st.peak_steer_accel_radps2, 1.05 * st.steer_accel_limit_radps2) << what;
}

TEST(Replan, EveryDodgeKeepsTheMarginLeavesAndRejoinsThePlanAndTheSteeringFollowsIt) {
  const VehicleProfile p = test::paper_prototype();
  const Planned& s = setup();
  const Replanner replanner(s.field.layout, p);
  const LaneMiddle m = lane_middle(s.plan);
  const std::size_t first = m.first;
  const TrajectorySample& mid = m.mid;
  const Vec2 left = m.left;
  int dodged = 0, refused = 0;
  for (const double lateral : {-0.55, -0.45, -0.3, -0.15, 0.0, 0.15, 0.3, 0.45, 0.55}) {
    for (const double radius : {0.05, 0.1, 0.2, 0.3}) {
      const std::string what = "obstacle r " + std::to_string(radius) + " at " + std::to_string(lateral);
      const Vec2 c = Vec2{mid.x_m, mid.y_m} + left * lateral;
      const maps::LiveObstacle o = disc("o", c, radius);
      const auto blocked = blocked_at(s.plan, o, p, first);
      if (!blocked) continue;  // beside the path: nothing to dodge
      const ReplanResult r = replanner.dodge(s.plan, first + 1, *blocked, {o});
      if (!r.splice) {
        ++refused;
        EXPECT_THAT(r.why_not, HasSubstr("leaves no room beside 'o'")) << what;
        continue;
      }
      ++dodged;
      // Away from the obstacle, by no more than the lane's corridor.
      EXPECT_TRUE(lateral == 0.0 || (lateral > 0) != (r.splice->offset_m > 0)) << what << ": " << r.splice->text;
      EXPECT_LE(std::abs(r.splice->offset_m), 0.66) << what;
      EXPECT_THAT(r.splice->text, HasSubstr("dodging 'o'"));
      check_splice(s.plan, *r.splice, o, p, what);
    }
  }
  // Near the rows, small obstacles leave room; in the middle, large ones do not.
  EXPECT_GE(dodged, 6);
  EXPECT_GE(refused, 6);
  RecordProperty("dodged", dodged);
  RecordProperty("refused", refused);
}

TEST(Replan, TooCloseAndOutsideALaneAreRefusedWithTheReason) {
  const VehicleProfile p = test::paper_prototype();
  const Planned& s = setup();
  const Replanner replanner(s.field.layout, p);
  const LaneMiddle m = lane_middle(s.plan);
  const std::size_t first = m.first, last = m.last;
  const TrajectorySample& mid = m.mid;
  const Vec2 left = m.left;
  const maps::LiveObstacle o = disc("stone", Vec2{mid.x_m, mid.y_m} + left * 0.5, 0.05);
  const std::size_t blocked = *blocked_at(s.plan, o, p, first);
  EXPECT_TRUE(replanner.dodge(s.plan, first + 1, blocked, {o}).splice);
  const ReplanResult close = replanner.dodge(s.plan, blocked - 3, blocked, {o});
  EXPECT_FALSE(close.splice);
  EXPECT_THAT(close.why_not, HasSubstr("'stone' is too close: the dodge needs"));
  // In a headland turn: the first transition sample after the lane.
  std::size_t turn = last;
  while (turn < s.plan.samples.size() && s.plan.samples[turn].kind == SegmentKind::lane) ++turn;
  ASSERT_LT(turn, s.plan.samples.size());
  const maps::LiveObstacle h = disc("dog", {s.plan.samples[turn + 5].x_m, s.plan.samples[turn + 5].y_m}, 0.2);
  const ReplanResult headland = replanner.dodge(s.plan, last, *blocked_at(s.plan, h, p, turn), {h});
  EXPECT_FALSE(headland.splice);
  EXPECT_THAT(headland.why_not, AnyOf(HasSubstr("not a lane"), HasSubstr("not driven forwards on straight wheels")));
}

tracker::SimOptions so_of(std::uint64_t seed) {
  tracker::SimOptions so;
  so.pose_noise_m = 0.01;
  so.seed = seed;
  return so;
}

// Obstacles on the headland turns after each lane: a new way from a stop
// after the lane to the next lane's entry, clear of the obstacle by the
// margin and of everything else; the plan before the stop and after the
// next lane's first stretch unchanged; the lane entered from rest.
TEST(Replan, AnObstacleOnAHeadlandTurnGetsANewWayToTheNextLane) {
  const VehicleProfile p = test::paper_prototype();
  const Planned& s = setup();
  const Replanner replanner(s.field.layout, p);
  const auto& S = s.plan.samples;
  const maps::FootprintChecker checker = s.field.layout.checker(p.geometry);
  int replanned = 0, turns = 0;
  for (std::size_t i = 1; i < S.size(); ++i) {
    if (!(S[i - 1].kind == SegmentKind::lane && S[i].kind == SegmentKind::transition)) continue;
    ++turns;
    std::size_t lane_after = i;
    while (S[lane_after].kind != SegmentKind::lane) ++lane_after;
    // At the turn's middle.
    const TrajectorySample& apex = S[(i + lane_after) / 2];
    const maps::LiveObstacle o = disc("dog", {apex.x_m, apex.y_m}, 0.3);
    const auto blocked = blocked_at(s.plan, o, p, i - 100);
    ASSERT_TRUE(blocked);
    const std::string what = "the turn at sample " + std::to_string(i);
    // Not as a dodge (not a lane), but as a new way, from 10 m before the lane's end on.
    EXPECT_FALSE(replanner.dodge(s.plan, i - 100, *blocked, {o}).splice) << what;
    const ReplanResult r = replanner.reconnect(s.plan, i - 100, *blocked, {o});
    if (!r.splice) {
      ADD_FAILURE() << what << ": " << r.why_not;
      continue;
    }
    ++replanned;
    const Splice& sp = *r.splice;
    const Trajectory& t = sp.trajectory;
    ASSERT_NO_THROW(validate(t)) << what;
    EXPECT_FALSE(sp.dodge);
    EXPECT_THAT(sp.text, HasSubstr("replanned round 'dog' to lane '"));
    for (std::size_t k = 0; k < sp.first; ++k) ASSERT_EQ(t.samples[k].t_s, S[k].t_s) << what;
    EXPECT_GE(sp.first, i - 1) << what << ": it stops after the lane, not in it";
    EXPECT_EQ(t.samples[sp.first].speed_mps, 0.0) << what << ": the new way starts from rest";
    for (std::size_t k = sp.first; k <= sp.rejoin; ++k) {
      ASSERT_GE(maps::obstacle_clearance(o, p.geometry, t.samples[k].pose()), p.safety.obstacle_margin_m) << what << " sample " << k;
      ASSERT_GE(checker.clearance(t.samples[k].pose()), 0.0) << what << " sample " << k;
    }
    for (std::size_t k = sp.rejoin, j = sp.rejoin_old; k < t.samples.size(); ++k, ++j) {
      ASSERT_EQ(t.samples[k].x_m, S[j].x_m) << what;
      ASSERT_NEAR(t.samples[k].t_s, S[j].t_s + sp.delay_s, 1e-9) << what;
    }
    // Every lane still driven, in the same order.
    std::vector<int> before, after;
    for (const TrajectorySample& q : S)
      if (q.kind == SegmentKind::lane && (before.empty() || before.back() != q.lane_id)) before.push_back(q.lane_id);
    for (const TrajectorySample& q : t.samples)
      if (q.kind == SegmentKind::lane && (after.empty() || after.back() != q.lane_id)) after.push_back(q.lane_id);
    EXPECT_EQ(after, before) << what;
  }
  EXPECT_GE(turns, 3);
  EXPECT_EQ(replanned, turns);
}

// An obstacle that walks across the headland while the robot turns there,
// reported every second where it now is: the robot never touches it, and
// every lane is driven exactly once.
TEST(Replan, AnObstacleCrossingTheHeadlandIsNeverTouchedAndEveryLaneIsDrivenOnce) {
  const VehicleProfile p = test::paper_prototype();
  const Planned& s = setup();
  const auto& S = s.plan.samples;
  std::size_t turn = 1;  // the first headland turn
  while (!(S[turn - 1].kind == SegmentKind::lane && S[turn].kind == SegmentKind::transition)) ++turn;
  const TrajectorySample& exit = S[turn];
  const Vec2 out{std::cos(exit.heading_rad), std::sin(exit.heading_rad)}, across{-out.y, out.x};
  // From 6 m beside the turn, 1.5 m out into the headland, across it at 0.5 m/s.
  const Vec2 from = Vec2{exit.x_m, exit.y_m} + out * 1.5 - across * 6.0;
  tracker::RunOptions ro;
  ro.replanner = std::make_shared<const Replanner>(s.field.layout, p);
  ro.boundary = s.field.field.boundary;
  double next_s = S[turn].t_s - 12.0;
  int reports = 0;
  ro.obstacles = [&](double t_s, const Pose2&) {
    std::vector<maps::ObstacleReport> now;
    if (t_s >= next_s && reports < 25) {
      now.push_back(maps::disc_obstacle("walker", from + across * (0.5 * reports), 0.3, 2.0));
      ++reports;
      next_s += 1.0;
    }
    return now;
  };
  const tracker::RunResult r = tracker::run_closed_loop(s.plan, p, {"mpc", {}, 0.0, 1}, so_of(1), ro);
  const tracker::ObstacleRunReport& o = r.obstacles;
  EXPECT_EQ(reports, 25);
  EXPECT_GE(o.counts.reconnects, 1u);  // it met the turn: a new way round it at least once
  EXPECT_EQ(o.collision_steps, 0u);
  ASSERT_TRUE(o.min_clearance_m);
  EXPECT_GE(*o.min_clearance_m, p.safety.obstacle_margin_m - 0.1);
  EXPECT_TRUE(r.metrics.finished);
  EXPECT_EQ(r.metrics.lanes_completed, r.metrics.lanes_total);
  EXPECT_TRUE(tracker::checks::SetpointsWithinActuators(r, p, 0.02));
  RecordProperty("reconnects", static_cast<int>(o.counts.reconnects));
  RecordProperty("holds", static_cast<int>(o.counts.holds));
}

// The robot at 1 m/s meets an obstacle that appears 8 m ahead in its lane.
tracker::RunResult drive_past(double lateral, double radius, std::uint64_t seed) {
  const VehicleProfile p = test::paper_prototype();
  const Planned& s = setup();
  const tracker::SimOptions so = so_of(seed);
  tracker::RunOptions ro;
  ro.replanner = std::make_shared<const Replanner>(s.field.layout, p);
  const std::pair<std::size_t, std::size_t> lane_run = a_lane(s.one_lane);
  const std::size_t first = lane_run.first, last = lane_run.second;
  const TrajectorySample& entry = s.one_lane.samples[first];
  const TrajectorySample& exit = s.one_lane.samples[last];
  const double lane_heading = std::atan2(exit.y_m - entry.y_m, exit.x_m - entry.x_m);  // the entry's own turns in from the headland
  const Vec2 along{std::cos(lane_heading), std::sin(lane_heading)}, left{-along.y, along.x};
  bool placed = false;
  ro.obstacles = [&, lateral, radius, along, left](double, const Pose2& pose) {
    std::vector<maps::ObstacleReport> out;
    const double in = (Vec2{pose.x_m, pose.y_m} - Vec2{entry.x_m, entry.y_m}).dot(along);
    if (!placed && in > 5.0 && std::abs((Vec2{pose.x_m, pose.y_m} - Vec2{entry.x_m, entry.y_m}).dot(left)) < 0.2) {
      placed = true;
      out.push_back(maps::disc_obstacle("o", Vec2{pose.x_m, pose.y_m} + along * 8.0 + left * lateral, radius, 30.0));
    }
    return out;
  };
  return tracker::run_closed_loop(s.one_lane, p, {"mpc", {}, 0.0, seed}, so, ro);
}

TEST(Replan, InClosedLoopTheRobotRollsRoundAnObstacleNearARowAndStopsForOneInTheMiddle) {
  const VehicleProfile p = test::paper_prototype();
  const double margin = p.safety.obstacle_margin_m;
  const std::uint64_t seeds = test::kSanitized ? 1 : 4;
  for (std::uint64_t seed = 1; seed <= seeds; ++seed) {
    const tracker::RunResult r = drive_past(seed % 2 ? 0.5 : -0.5, 0.08, seed);
    const tracker::ObstacleRunReport& o = r.obstacles;
    EXPECT_EQ(o.counts.dodges, 1u) << seed;
    EXPECT_EQ(o.counts.holds, 0u) << seed;
    EXPECT_EQ(o.held_steps, 0u) << seed;
    EXPECT_EQ(o.collision_steps, 0u) << seed;
    ASSERT_TRUE(o.min_clearance_m);
    EXPECT_GE(*o.min_clearance_m, margin - 0.05) << seed;  // the margin, less the tracking error
    EXPECT_TRUE(r.metrics.finished) << seed;
    EXPECT_EQ(r.metrics.lanes_completed, r.metrics.lanes_total) << seed;
    EXPECT_TRUE(tracker::checks::SetpointsWithinActuators(r, p, 0.02)) << seed;  // through the splice too
    // The tracker follows the spliced path as closely as the plan's own lanes: while it dodges, and over the run.
    const tracker::RunResult plain = tracker::run_closed_loop(setup().one_lane, p, {"mpc", {}, 0.0, seed}, so_of(seed), {});
    EXPECT_LE(r.metrics.cross_track_rms_m, plain.metrics.cross_track_rms_m + 0.005) << seed;
    EXPECT_LE(r.metrics.cross_track_max_m, plain.metrics.cross_track_max_m + 0.02) << seed;
    const double reported_s = o.events.front().t_s;
    double dodging_max = 0.0;
    for (const tracker::RunLogRow& row : r.log) {
      if (row.t_s > reported_s && row.t_s < reported_s + 15.0) dodging_max = std::max(dodging_max, std::abs(row.cross_track_m));
    }
    EXPECT_LT(dodging_max, 0.06) << seed;
  }
  const tracker::RunResult middle = drive_past(0.0, 0.3, 4);
  EXPECT_EQ(middle.obstacles.counts.dodges, 0u);
  EXPECT_EQ(middle.obstacles.counts.not_passed, 1u);
  EXPECT_EQ(middle.obstacles.counts.holds, 1u);
  EXPECT_EQ(middle.obstacles.collision_steps, 0u);
  EXPECT_TRUE(std::any_of(middle.obstacles.events.begin(), middle.obstacles.events.end(),
                          [](const tracker::ObstacleEvent& e) { return e.text.find("cannot be passed: lane") != std::string::npos; }));
  EXPECT_TRUE(middle.metrics.finished);
}

TEST(Replan, StreamedToTheFirmwareTheDodgeGoesInWithoutAGapInSetpoints) {
  const VehicleProfile p = test::paper_prototype();
  const Planned& s = setup();
  const std::pair<std::size_t, std::size_t> lane_run = a_lane(s.one_lane);
  const std::size_t first = lane_run.first, last = lane_run.second;
  const TrajectorySample& entry = s.one_lane.samples[first];
  const TrajectorySample& exit = s.one_lane.samples[last];
  const Vec2 along =
      (Vec2{exit.x_m, exit.y_m} - Vec2{entry.x_m, entry.y_m}) * (1.0 / std::hypot(exit.x_m - entry.x_m, exit.y_m - entry.y_m));
  const Vec2 left{-along.y, along.x};
  firmware::FirmwareEmulator fw(p, {}, 0);
  // The robot's true pose at 10 Hz, as an RTK receiver gives it: the obstacle's place and the robot's agree.
  pipeline::test_stream::TruthPoses truth(p, s.one_lane.samples.front().pose());
  pipeline::TrackingSource source(s.one_lane, p, tracker::TrackerConfig{}, 50.0, truth);
  source.dodge_with(pipeline::replanner_for(s.field, s.one_lane, "test field"));
  std::size_t waiting_before = 0;
  std::optional<maps::LiveObstacle> standing;
  double least = 1e9, slowest_after = 1e9;
  std::uint32_t reported_ms = 0;
  const pipeline::LiveTrackingSummary sum =
      pipeline::test_stream::drive(source, fw, p, 3.0 * s.one_lane.duration_s() + 20.0, [&](std::uint32_t t_ms) {
        truth.update(fw, t_ms);
        const Pose2 now = truth.truth.pose();
        const Vec2 from = Vec2{now.x_m, now.y_m} - Vec2{entry.x_m, entry.y_m};
        if (!standing && from.dot(along) > 5.0 && std::abs(from.dot(left)) < 0.3) {
          // 8 m on along the plan, 0.5 m left of its line (where a row's foliage or a stone would lie).
          const TrajectorySample& ahead = s.one_lane.samples[first + static_cast<std::size_t>(std::lround(10.0 * (from.dot(along) + 8.0)))];
          const Vec2 side{-std::sin(ahead.heading_rad), std::cos(ahead.heading_rad)};
          const maps::ObstacleReport stone = maps::disc_obstacle("stone", Vec2{ahead.x_m, ahead.y_m} + side * 0.5, 0.08);
          source.report_obstacle(stone);
          standing = disc("stone", *stone.centre, stone.radius_m);
          reported_ms = t_ms;
          waiting_before = source.summary().steps_waiting;
        }
        if (standing) least = std::min(least, maps::obstacle_clearance(*standing, p.geometry, now));
        if (standing && t_ms > reported_ms + 100 && t_ms < reported_ms + 8000) {  // rolling round it
          double speed = 0.0;
          for (std::size_t i = 0; i < 4; ++i)
            speed += 0.25 * std::abs(truth.units.counts_per_tick_to_speed_mps(fw.wheel_speed_counts_x16()[i] / 16.0));
          slowest_after = std::min(slowest_after, speed);
        }
      });
  ASSERT_TRUE(standing) << "the robot never reached the lane";
  EXPECT_EQ(sum.obstacles.dodges, 1u);
  EXPECT_EQ(sum.obstacles.holds, 0u);
  EXPECT_EQ(sum.held_steps, 0u);
  EXPECT_EQ(sum.steps_waiting, waiting_before);  // a tracked SETPOINT every period from the report on
  EXPECT_GT(slowest_after, 0.5);                 // it never slowed to a stop
  EXPECT_GE(least, p.safety.obstacle_margin_m - 0.05);
  EXPECT_TRUE(sum.finished);
  EXPECT_EQ(sum.lanes_done, sum.lanes_total);
  EXPECT_LT(sum.end_error_m, 0.1);
}

}  // namespace
}  // namespace rowpilot::planner
