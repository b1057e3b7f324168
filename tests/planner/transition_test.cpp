// Headland transitions between adjacent lanes: every candidate ends exactly
// where the next lane starts, the fastest free one wins, a blocked headland
// sends the search to OMPL, and an impossible one says why.

#include "rowpilot/planner/transition.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "path_checkers.hpp"
#include "rowpilot/core/angles.hpp"
#include "rowpilot/maps/grid.hpp"
#include "rowpilot/planner/plan.hpp"
#include "rowpilot/planner/smoother.hpp"
#include "support/test_data.hpp"

namespace rowpilot::planner {
namespace {

using testing::HasSubstr;

// A headland: free space east of x = 0 up to x = depth, from y = -5 to y = 5,
// and rows (blocked) west of x = 0 except the lane corridors at y = 0 and y = d.
maps::OccupancyGrid headland(double depth_m, double spacing_m, double corridor_half_m) {
  maps::GridSpec g;
  g.origin_m = {-6.0, -6.0};
  g.resolution_m = 0.05;
  g.width = static_cast<int>((depth_m + 6.0 + 1.0) / g.resolution_m);
  g.height = 240;
  maps::OccupancyGrid grid(g, false);
  for (int iy = 0; iy < g.height; ++iy) {
    for (int ix = 0; ix < g.width; ++ix) {
      const Vec2 c = g.centre(ix, iy);
      const bool in_lane = std::abs(c.y) < corridor_half_m || std::abs(c.y - spacing_m) < corridor_half_m;
      const bool blocked = (c.x < 0.0 && !in_lane) || c.x > depth_m || std::abs(c.y) > 5.0;
      grid.set(ix, iy, blocked);
    }
  }
  return grid;
}

TransitionRequest adjacent(double spacing) {
  // Leave the lane at y = 0 heading east; the next lane at y = spacing is driven west.
  return {{0.0, 0.0, 0.0}, {0.0, spacing}, kPi, true, "a -> b"};
}

// The request with the run-outs the checker finds out of both lanes.
TransitionRequest with_runouts(TransitionRequest r, const FootprintChecker& checker) {
  const RunOuts e = runout_depths(checker, r);
  r.exit_clear_m = e.exit_m;
  r.entry_clear_m = e.entry_m;
  return r;
}

TEST(Transition, EveryCandidateEndsExactlyAtTheNextLane) {
  const MotionModel model(test::paper_prototype(), {});
  for (double spacing : {0.5, 0.75, 1.0, 2.4}) {
    const TransitionPlan plan = plan_transition(adjacent(spacing), model, nullptr, {});
    ASSERT_FALSE(plan.candidates.empty());
    for (const Candidate& c : plan.candidates) {
      const Pose2 end = end_pose({0, 0, 0}, c.maneuver);
      EXPECT_NEAR(end.x_m, 0.0, 1e-6) << to_string(c.family) << " " << c.variant;
      EXPECT_NEAR(end.y_m, spacing, 1e-6) << to_string(c.family) << " " << c.variant;
      const double want = c.enters_reversed ? 0.0 : kPi;
      EXPECT_NEAR(angle_diff(end.yaw_rad, want), 0.0, 1e-6) << to_string(c.family) << " " << c.variant;
    }
  }
}

TEST(Transition, TheFastestFreeCandidateWinsAndEachFamilyIsTried) {
  const MotionModel model(test::paper_prototype(), {});
  const maps::DistanceField df(headland(3.0, 1.0, 0.42));
  const FootprintChecker checker(df, model.profile().geometry, 0.0);
  const TransitionRequest r = with_runouts(adjacent(1.0), checker);
  const TransitionPlan plan = plan_transition(r, model, &checker, {});
  ASSERT_TRUE(plan.chosen.has_value()) << plan.reason;
  const Candidate& best = plan.candidates[*plan.chosen];
  for (const Candidate& c : plan.candidates) {
    if (!c.feasible) continue;
    EXPECT_LE(best.time_s, c.time_s);
    EXPECT_TRUE(sweep(checker, r.from, c.maneuver).free);  // the sweep of a feasible candidate is free
  }
  bool families[4] = {};
  for (const Candidate& c : plan.candidates) families[static_cast<int>(c.family)] = true;
  EXPECT_TRUE(families[0] && families[1] && families[2] && families[3]);
  EXPECT_THAT(plan.reason, HasSubstr("best free candidate"));
}

// The largest |curvature| of a maneuver's curves.
double sharpest_curve(const Candidate& c) {
  double k = 0.0;
  for (const Primitive& p : c.maneuver.primitives) {
    if (p.kind == PrimitiveKind::arc) k = std::max(k, std::abs(p.curvature_1pm));
  }
  return k;
}

// With headroom for the smoother the curves are planned 25 % wider than the
// tightest turn where they fit; in a headland too shallow for that the
// tightest curves are still tried, and one fits.
TEST(Transition, CurveHeadroomWidensTheCurvesWhereTheyFit) {
  const MotionModel model(test::paper_prototype(), {});
  const double k_tight = 1.0 / model.min_turning_radius_m();
  TransitionOptions o;
  o.mode = HeadlandMode::uturn;
  o.use_ompl = false;
  o.curve_headroom = 0.25;
  o.max_reverse_m = 0.0;  // Dubins U-turns alone: a fishtail turns in less depth whatever its radius
  const auto curves_only = [&](double depth_m, double spacing_m) {
    const maps::DistanceField df(headland(depth_m, spacing_m, 0.42));
    const FootprintChecker checker(df, model.profile().geometry, 0.0);
    TransitionRequest r = with_runouts(adjacent(spacing_m), checker);
    return plan_transition(r, model, &checker, o);
  };
  const TransitionPlan open = curves_only(4.0, 2.4);
  ASSERT_TRUE(open.chosen.has_value()) << open.reason;
  const Candidate& wide = open.candidates[*open.chosen];
  EXPECT_LE(sharpest_curve(wide), k_tight / 1.25 + 1e-9) << wide.variant;
  EXPECT_THAT(wide.variant, HasSubstr("1.25x the tightest radius"));
  for (const Candidate& c : open.candidates)
    EXPECT_LE(sharpest_curve(c), k_tight / 1.25 + 1e-9) << "the tightest were tried though a wide one fits";

  // Headlands from shallow to deep: the tightest U-turns are tried exactly
  // where no wide one is free (in shallow ones), and never otherwise.
  int tight_tried_at = 0, wide_free_at = 0;
  for (double depth = 0.8; depth <= 2.0; depth += 0.05) {
    const TransitionPlan p = curves_only(depth, 0.65);
    const bool wide_free = std::any_of(p.candidates.begin(), p.candidates.end(),
                                       [&](const Candidate& c) { return c.feasible && sharpest_curve(c) <= k_tight / 1.25 + 1e-9; });
    const bool tight_tried =
        std::any_of(p.candidates.begin(), p.candidates.end(), [&](const Candidate& c) { return sharpest_curve(c) > k_tight / 1.2; });
    EXPECT_EQ(tight_tried, !wide_free) << "depth " << depth;
    tight_tried_at += tight_tried ? 1 : 0;
    wide_free_at += wide_free ? 1 : 0;
  }
  EXPECT_GT(tight_tried_at, 0);
  EXPECT_GT(wide_free_at, 0);
}

TEST(Transition, CrabAndPivotTurnWithinLittleMoreThanTheBodyLength) {
  // Lanes 1 m apart (0.6 m body, 0.2 m rows): a crab shift or a pivot needs
  // the body out of the rows and a little more, far less than any U-turn of a
  // front-steered vehicle (bench_planner compares with that baseline).
  const MotionModel model(test::paper_prototype(), {});
  const maps::DistanceField df(headland(5.0, 1.0, 0.42));
  const FootprintChecker checker(df, model.profile().geometry, 0.0);
  const TransitionRequest r = with_runouts(adjacent(1.0), checker);
  const TransitionPlan plan = plan_transition(r, model, &checker, {});
  double best_depth = 1e9;
  for (const Candidate& c : plan.candidates) {
    if (c.feasible && (c.family == TransitionFamily::crab || c.family == TransitionFamily::pivot))
      best_depth = std::min(best_depth, c.depth_m);
  }
  EXPECT_LT(best_depth, 1.6);
  EXPECT_GT(best_depth, 0.8);  // at least the whole body out of the rows
}

TEST(Transition, ABlockedHeadlandFallsBackToOmplAndStaysFree) {
  const MotionModel model(test::paper_prototype(), {});
  maps::OccupancyGrid grid = headland(4.0, 2.4, 0.9);
  // A post right where every analytic turn would go.
  for (int iy = 0; iy < grid.spec().height; ++iy) {
    for (int ix = 0; ix < grid.spec().width; ++ix) {
      const Vec2 c = grid.spec().centre(ix, iy);
      if (std::hypot(c.x - 1.1, c.y - 1.2) < 0.35) grid.set(ix, iy, true);
    }
  }
  const maps::DistanceField df(grid);
  const FootprintChecker checker(df, model.profile().geometry, 0.0);
  const TransitionRequest r = with_runouts(adjacent(2.4), checker);
  TransitionOptions o;
  o.ompl_collision_checks = 200000;
  const TransitionPlan plan = plan_transition(r, model, &checker, o);
  ASSERT_TRUE(plan.chosen.has_value()) << plan.reason;
  const Candidate& best = plan.candidates[*plan.chosen];
  EXPECT_TRUE(sweep(checker, r.from, best.maneuver).free);
  const Pose2 end = end_pose(r.from, best.maneuver);
  EXPECT_NEAR(end.x_m, 0.0, 1e-6);
  EXPECT_NEAR(end.y_m, 2.4, 1e-6);
}

// A post between two pieces of one lane: the robot dodges it in crab,
// rolling out of the first piece into the crab and back onto the line
// without a stop, the crab angle ramped within the steering's limits, and
// ends exactly where the second piece starts.
TEST(Transition, ADodgeRollsRoundAPostWithoutStopping) {
  MotionLimits rolling;
  rolling.rolling_joins = true;
  const MotionModel model(test::paper_prototype(), rolling);
  maps::GridSpec g;
  g.origin_m = {-3.0, -4.0};
  g.resolution_m = 0.05;
  g.width = 320;
  g.height = 160;
  maps::OccupancyGrid grid(g, false);
  for (int iy = 0; iy < g.height; ++iy) {
    for (int ix = 0; ix < g.width; ++ix) {
      const Vec2 c = g.centre(ix, iy);
      if (std::abs(c.x - 6.0) < 0.2 && std::abs(c.y) < 0.2) grid.set(ix, iy, true);
    }
  }
  const maps::DistanceField df(grid);
  const FootprintChecker checker(df, model.profile().geometry, 0.05);
  const TransitionRequest r{{0.0, 0.0, 0.0}, {12.0, 0.0}, 0.0, false, "a -> b"};
  TransitionOptions o;
  o.mode = HeadlandMode::crab;
  const TransitionPlan plan = plan_transition(r, model, &checker, o);
  ASSERT_TRUE(plan.chosen.has_value()) << plan.reason;
  const Candidate& best = plan.candidates[*plan.chosen];
  EXPECT_THAT(best.variant, HasSubstr("dodge"));
  EXPECT_EQ(best.stops, 0);
  const Pose2 end = end_pose(r.from, best.maneuver);
  EXPECT_NEAR(end.x_m, 12.0, 1e-6);
  EXPECT_NEAR(end.y_m, 0.0, 1e-6);
  EXPECT_NEAR(end.yaw_rad, 0.0, 1e-12);
  // Every joint keeps the wheels' crab angle, from straight wheels to straight wheels.
  double crab = 0.0;
  for (const Primitive& p : best.maneuver.primitives) {
    EXPECT_NEAR(p.kind == PrimitiveKind::straight ? 0.0 : p.crab_at(0.0), crab, 1e-12);
    crab = p.kind == PrimitiveKind::straight ? 0.0 : end_setting(p).crab_rad;
    EXPECT_LE(std::abs(crab), model.max_crab_rad());
  }
  EXPECT_NEAR(crab, 0.0, 1e-12);
  // Driven from rest to rest as one drive: no stop inside, the steering within its limits.
  Trajectory t;
  append_maneuver(t, r.from, best.maneuver, false, model, 0.1, 0);
  const Trajectory timed = time_parametrize(t, model, 1.0);
  for (std::size_t i = 1; i + 1 < timed.samples.size(); ++i) EXPECT_GT(timed.samples[i].speed_mps, 0.0) << test::at(timed, i);
  EXPECT_TRUE(test::SteeringRateWithinLimit(timed, model.profile()));
  EXPECT_TRUE(test::SteeringAccelWithinLimit(timed, model.profile()));
  EXPECT_TRUE(test::CrabMovesAlongItsAngle(timed, 0.01));
  EXPECT_TRUE(test::ModeChangesOnlyAtRestOrOnStraightWheels(timed));
  EXPECT_TRUE(test::EverySampleCollisionFree(timed, checker));
  EXPECT_LT(timed.duration_s(), 1.2 * (best.maneuver.length_m() / model.top_speed(best.maneuver.primitives.front()) + 1.0));
}

TEST(Transition, AHeadlandTooShallowForEveryFamilyGivesTheReasons) {
  const MotionModel model(test::paper_prototype(), {});
  const maps::DistanceField df(headland(0.3, 2.4, 0.9));  // 0.3 m: the body's half length does not even fit
  const FootprintChecker checker(df, model.profile().geometry, 0.0);
  TransitionRequest r = adjacent(2.4);
  TransitionOptions o;
  o.ompl_collision_checks = 20000;
  const TransitionPlan plan = plan_transition(r, model, &checker, o);
  EXPECT_FALSE(plan.chosen.has_value());
  EXPECT_TRUE(plan.used_ompl);
  for (const Candidate& c : plan.candidates) {
    EXPECT_FALSE(c.feasible);
    EXPECT_FALSE(c.why_not.empty());
  }
}

TEST(Transition, HeadlandModesRestrictTheFamilies) {
  const MotionModel model(test::paper_prototype(), {});
  for (const auto& [mode, family] :
       {std::pair{HeadlandMode::crab, TransitionFamily::crab}, std::pair{HeadlandMode::pivot, TransitionFamily::pivot}}) {
    TransitionOptions o;
    o.mode = mode;
    const TransitionPlan plan = plan_transition(adjacent(1.0), model, nullptr, o);
    ASSERT_FALSE(plan.candidates.empty());
    for (const Candidate& c : plan.candidates) EXPECT_EQ(c.family, family);
  }
  EXPECT_EQ(parse_headland_mode("auto"), HeadlandMode::automatic);
  EXPECT_FALSE(parse_headland_mode("fly").has_value());
}

}  // namespace
}  // namespace rowpilot::planner

namespace rowpilot::planner {
namespace {

// The kinematic lower bound is a bound: no candidate of any family, at any
// spacing or headland depth, planned from rest or with rolling joins, is
// faster; and its parts are what they say: the distance out, across and
// in, and no turn for a crab into a lane entered reversed.
TEST(TransitionBound, NoCandidateBeatsIt) {
  for (const bool rolling : {false, true}) {
    MotionLimits limits;
    limits.rolling_joins = rolling;
    const MotionModel model(test::paper_prototype(), limits);
    for (const double spacing : {0.5, 0.75, 1.0, 1.8, 3.0}) {
      for (const double depth : {2.0, 4.0}) {
        const maps::DistanceField df(headland(depth, spacing, 0.42));
        const FootprintChecker checker(df, model.profile().geometry, 0.0);
        TransitionRequest r = with_runouts(adjacent(spacing), checker);
        const TransitionBound b = transition_lower_bound(r, model, 1.0);
        EXPECT_NEAR(b.distance_m, *r.exit_clear_m + spacing + *r.entry_clear_m, 1e-9);
        EXPECT_DOUBLE_EQ(b.turn_rad, 0.0);  // it may enter reversed: a crab shift keeps the heading
        r.allow_reverse_entry = false;
        const TransitionBound forwards = transition_lower_bound(r, model, 1.0);
        EXPECT_NEAR(forwards.turn_rad, kPi, 1e-9);
        EXPECT_GT(forwards.turn_s, 0.0);
        EXPECT_GE(forwards.time_s, b.time_s);
        for (const bool reverse_entry : {true, false}) {
          r.allow_reverse_entry = reverse_entry;
          const TransitionPlan plan = plan_transition(r, model, &checker, {});
          const double bound = transition_lower_bound(r, model, 1.0).time_s;
          for (const Candidate& c : plan.candidates) {
            if (!c.feasible) continue;
            EXPECT_GE(c.time_s, bound) << to_string(c.family) << " " << c.variant << " at " << spacing << " m, depth " << depth;
          }
        }
      }
    }
  }
}

// Lanes in one line (a gap in a row): no turn, and the time is the
// distance from and back to the lane speed at the fastest speed allowed.
TEST(TransitionBound, StraightOnIsTheDistanceAtTopSpeed) {
  TransitionRequest r{{0.0, 0.0, 0.0}, {10.0, 0.0}, 0.0, false, "a -> b"};
  const TransitionBound capped = transition_lower_bound(r, MotionModel(test::paper_prototype(), {}), 1.0);
  EXPECT_DOUBLE_EQ(capped.turn_rad, 0.0);
  EXPECT_NEAR(capped.distance_m, 10.0, 1e-12);
  EXPECT_NEAR(capped.time_s, 10.0, 1e-9);  // the default 1 m/s transition speed, already the lane speed
  MotionLimits uncapped;
  uncapped.transition_speed_mps = 20.0;
  const TransitionBound b = transition_lower_bound(r, MotionModel(test::paper_prototype(), uncapped), 1.0);
  // 3.5 m/s (crab) from and to 1 m/s at 2 m/s^2: 1.25 s and 2.8125 m each way, 4.375 m at the top.
  EXPECT_NEAR(b.time_s, 2 * 1.25 + 4.375 / 3.5, 1e-9);
}

}  // namespace
}  // namespace rowpilot::planner
