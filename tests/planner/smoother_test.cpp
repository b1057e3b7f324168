// The smoother: smoothed plans still pass every path checker and now also
// drive through former stops within the steering rate; ends are kept
// exactly; a smooth path barely moves; degenerate input is handled.

#include "rowpilot/planner/smoother.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "path_checkers.hpp"
#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/maps/field_io.hpp"
#include "rowpilot/maps/generator.hpp"
#include "rowpilot/pipeline/field_plan.hpp"
#include "rowpilot/planner/plan.hpp"
#include "support/test_data.hpp"

namespace rowpilot::planner {
namespace {

struct Planned {
  maps::Field field;
  maps::FieldLayout layout;
  std::unique_ptr<FootprintChecker> checker;
  std::unique_ptr<MotionModel> model;
  Trajectory planned;
};

Planned plan(maps::Field field, const PlanOptions& o = {}) {
  Planned s;
  const VehicleProfile v = test::paper_prototype();
  pipeline::PreparedField prepared = pipeline::prepare_field(std::move(field), v);
  s.field = std::move(prepared.field);
  s.layout = std::move(prepared.layout);
  s.checker = std::make_unique<FootprintChecker>(s.layout.checker(v.geometry));
  s.model = std::make_unique<MotionModel>(v, o.limits);
  s.planned = plan_field(s.field, s.layout, v, o).trajectory;
  return s;
}

SmoothResult smoothed(const Planned& s) {
  SmootherOptions so;
  so.corridor_half_width_m = corridor_half_widths(s.layout.lanes);
  return smooth(s.planned, *s.model, *s.checker, so);
}

void check_smoothed(const Planned& s, const SmoothResult& r) {
  const Trajectory& t = r.trajectory;
  const VehicleProfile v = test::paper_prototype();
  const FootprintChecker loose(*s.layout.distance, v.geometry, s.layout.clearance_margin_m - 0.01);
  EXPECT_TRUE(test::EveryLaneCoveredOnce(t, s.layout, 0.05));
  EXPECT_TRUE(test::EverySampleCollisionFree(t, loose));
  EXPECT_TRUE(test::WithinModeLimits(t, *s.model));
  EXPECT_TRUE(test::CrabKeepsHeading(t));
  EXPECT_TRUE(test::PoseContinuous(t, 0.1, 0.1 / 0.5 + 1e-9));
  EXPECT_TRUE(test::DirectionChangesOnlyAtStops(t));
  EXPECT_TRUE(test::TimingConsistent(t, 0.02));
  EXPECT_TRUE(test::SteeringRateWithinLimit(t, v));
  EXPECT_TRUE(test::SteeringAccelWithinLimit(t, v));
  // The ends are kept exactly.
  for (const auto& [a, b] :
       {std::pair{t.samples.front(), s.planned.samples.front()}, std::pair{t.samples.back(), s.planned.samples.back()}}) {
    EXPECT_DOUBLE_EQ(a.x_m, b.x_m);
    EXPECT_DOUBLE_EQ(a.y_m, b.y_m);
    EXPECT_DOUBLE_EQ(a.heading_rad, b.heading_rad);
  }
  EXPECT_LE(r.after.duration_s, r.before.duration_s + 1e-6);
  EXPECT_LE(r.after.stops, r.before.stops);
  for (double rate : r.after.peak_steer_rate_radps) EXPECT_LE(rate, v.steering.rate_max_radps * 1.02);
  EXPECT_LE(r.after.peak_steer_accel_radps2, v.steering.accel_max_radps2 * 1.02);
  // Every refused run is counted under its reason and named once.
  int refused = 0;
  for (const auto& [why, n] : r.refused_because) {
    EXPECT_FALSE(why.empty());
    EXPECT_GT(n, 0);
    refused += n;
  }
  EXPECT_EQ(refused, r.runs_refused);
  EXPECT_EQ(r.notes.size(), static_cast<std::size_t>(r.runs_refused));
  EXPECT_FALSE(r.solver.empty());
  EXPECT_GT(r.runs_smoothed + r.runs_needing_none + r.runs_refused, 0);
}

TEST(Smoother, ThePlannedExampleGetsFasterAndStaysFeasible) {
  const Planned s = plan(maps::load_field(test::source_path("examples/fields/example_local.geojson")));
  const SmoothResult r = smoothed(s);
  EXPECT_GT(r.runs_smoothed, 0);
  check_smoothed(s, r);
  EXPECT_LT(r.after.stops, r.before.stops);
  EXPECT_LT(r.after.duration_s, r.before.duration_s - 1.0);
}

TEST(Smoother, CurvedRowsWithUturnsOnlyPassEveryChecker) {
  maps::SyntheticFieldSpec spec;
  spec.rows = 6;
  spec.spacing_m = 2.0;
  spec.length_m = 20.0;
  spec.curvature_per_m = 0.02;
  spec.headland_m = 5.0;
  PlanOptions o;
  o.transition.mode = HeadlandMode::uturn;
  o.start = Pose2{-2.0, -2.0, 0.0};
  const Planned s = plan(maps::generate_field(spec), o);
  const SmoothResult r = smoothed(s);
  EXPECT_GT(r.runs_smoothed, 0);
  check_smoothed(s, r);
}

// The independent steering checks catch what the timing must avoid: a
// curvature stepping from straight to the tightest turn between two samples
// in motion turns the wheels too fast, and ramped in over a few samples at
// full speed it accelerates them too fast; re-timed, the same path passes.
TEST(Smoother, TheSteeringChecksCatchAWheelTurnedTooFast) {
  const VehicleProfile v = test::paper_prototype();
  const MotionModel model(v, {});
  const double k = 0.9 / model.capabilities().min_radius_counter_phase_m;
  Trajectory t;
  Pose2 p{};
  for (int i = 0; i <= 60; ++i) {
    TrajectorySample q;
    const double ki = i < 30 ? 0.0 : std::min(1.0, (i - 29) / 4.0) * k;  // ramped in over 0.4 m
    q.x_m = p.x_m, q.y_m = p.y_m, q.heading_rad = p.yaw_rad;
    q.s_m = 0.1 * i, q.t_s = 0.1 * i, q.curvature_1pm = ki;
    q.speed_mps = (i == 0 || i == 60) ? 0.0 : 1.0;
    q.yaw_rate_radps = q.speed_mps * ki;
    q.kind = SegmentKind::transition;
    t.samples.push_back(q);
    p = advance(p, Primitive{.kind = PrimitiveKind::arc, .length_m = 0.1, .curvature_1pm = ki}, 0.1);
  }
  EXPECT_FALSE(test::SteeringAccelWithinLimit(t, v));
  Trajectory stepped = t;
  for (std::size_t i = 30; i < stepped.samples.size(); ++i) stepped.samples[i].curvature_1pm = k;
  EXPECT_FALSE(test::SteeringRateWithinLimit(stepped, v));
  const Trajectory retimed = time_parametrize(t, model, 1.0);
  EXPECT_TRUE(test::SteeringRateWithinLimit(retimed, v));
  EXPECT_TRUE(test::SteeringAccelWithinLimit(retimed, v));
  EXPECT_TRUE(test::TimingConsistent(retimed, 0.02));
  // Driven through without a stop: at rest only at its ends (then the wheels turn back straight).
  ASSERT_GE(retimed.samples.size(), t.samples.size());
  for (std::size_t i = 1; i + 1 < t.samples.size(); ++i) EXPECT_GT(retimed.samples[i].speed_mps, 0.0) << i;
}

// The stops inside each transition of a plan and at the joins with its
// lanes (samples at rest from the last lane sample before it to the first
// lane sample after it), and whether it reverses, in order.
struct TransitionStops {
  int stops = 0;
  bool reverses = false;
  bool crab = false;     // drives some of it in crab
  bool transit = false;  // from the start, to the end, or longer than 20 m
};
std::vector<TransitionStops> transition_stops(const Trajectory& t) {
  std::vector<TransitionStops> out;
  const auto& q = t.samples;
  for (std::size_t i = 1; i < q.size(); ++i) {
    if (q[i].kind != SegmentKind::transition || q[i - 1].kind == SegmentKind::transition) continue;
    std::size_t j = i;
    while (j < q.size() && q[j].kind == SegmentKind::transition) ++j;
    TransitionStops ts;
    ts.transit = j == q.size() || q[j].lane_id != q[j - 1].lane_id || q[j - 1].s_m - q[i - 1].s_m > 20.0;
    for (std::size_t k = i; k < j; ++k) {
      if (q[k].direction == DrivingDirection::reverse) ts.reverses = true;
      if (q[k].mode == SteeringMode::crab) ts.crab = true;
      const bool rest = q[k].speed_mps == 0.0 && q[k].yaw_rate_radps == 0.0,
                 was_moving = q[k - 1].speed_mps > 0.0 || q[k - 1].yaw_rate_radps != 0.0;
      if (rest && was_moving) ++ts.stops;
    }
    if (j < q.size() && q[i - 1].speed_mps == 0.0 && i >= 2 && q[i - 2].speed_mps > 0.0) ++ts.stops;  // stopped at the lane's end
    out.push_back(ts);
  }
  return out;
}

// The vineyard planned as `rowpilot plan --max-reverse-m 3` plans it
// (smoothed): the wheels turn as the robot rolls out of one row and into the
// next, so a transition that does not reverse never stops and one that
// reverses stops once per reversal; the steering's rate and acceleration
// stay within the limits at every sample (an independent IK check), and
// every lane is still driven once, clear of every row.
// An example field planned as `rowpilot plan` plans it (smoothed) under a reverse policy.
struct AsPlanned {
  VehicleProfile vehicle = test::paper_prototype();
  pipeline::PlanJob job;
  pipeline::PreparedField field;
  pipeline::FieldPlan plan;
};
AsPlanned plan_as_the_cli(const std::string& example, const DrivingPolicy& policy, HeadlandMode mode = HeadlandMode::automatic) {
  AsPlanned p;
  p.job.plan.driving = policy;
  p.job.plan.transition.mode = mode;
  p.field = pipeline::prepare_field(test::source_path("examples/fields/" + example), p.vehicle);
  p.plan = pipeline::plan_field(p.field, p.job);
  return p;
}

TEST(Smoother, TheVineyardRollsThroughEveryLaneToLaneTransition) {
  const AsPlanned p = plan_as_the_cli("jojos_vineyard.geojson", DrivingPolicy{ReverseUse::transitions, 3.0});
  const VehicleProfile& v = p.vehicle;
  const pipeline::PreparedField& field = p.field;
  const pipeline::PlanJob& job = p.job;
  const pipeline::FieldPlan& fp = p.plan;
  const Trajectory& t = fp.plan.trajectory;
  const MotionModel model(v, job.plan.limits);
  const FootprintChecker checker = field.layout.checker(v.geometry);
  const FootprintChecker loose(*field.layout.distance, v.geometry, field.layout.clearance_margin_m - 0.01);
  EXPECT_TRUE(test::EveryLaneCoveredOnce(t, field.layout, 0.05));
  EXPECT_TRUE(test::EverySampleCollisionFree(t, loose));
  EXPECT_TRUE(test::WithinModeLimits(t, model));
  EXPECT_TRUE(test::TimingConsistent(t, 0.02));
  EXPECT_TRUE(test::SteeringRateWithinLimit(t, v));
  EXPECT_TRUE(test::SteeringAccelWithinLimit(t, v));
  EXPECT_TRUE(test::KeepsTheReversePolicy(t, *job.plan.driving));
  int lane_to_lane = 0;
  for (const TransitionStops& ts : transition_stops(t)) {
    if (ts.transit) continue;
    ++lane_to_lane;
    EXPECT_LE(ts.stops, ts.reverses ? 1 : 0) << "lane-to-lane transition " << lane_to_lane;
  }
  EXPECT_GT(lane_to_lane, 80);
  ASSERT_TRUE(fp.smoothing.has_value());
  EXPECT_LT(fp.smoothing->after.stops, 20);
}

// Crab shifts only (V-shifts between lanes driven in opposite directions):
// where the rolled V is chosen, the robot rolls out of the lane into the
// crab and out of the crab into the next lane, stopping once, where it
// reverses at the apex, the crab angle ramped within the steering's rate
// and acceleration. A V from straight wheels re-steered at rest is
// shallower and shorter, so it also reverses less; where that wins on the
// reversing cost it stops at the lane ends too.
TEST(Smoother, TheVineyardsCrabShiftsStopOnlyToReverse) {
  const AsPlanned p = plan_as_the_cli("jojos_vineyard.geojson", DrivingPolicy{ReverseUse::anywhere, 3.0}, HeadlandMode::crab);
  const VehicleProfile& v = p.vehicle;
  const Trajectory& t = p.plan.plan.trajectory;
  const MotionModel model(v, p.job.plan.limits);
  const FootprintChecker loose(*p.field.layout.distance, v.geometry, p.field.layout.clearance_margin_m - 0.01);
  EXPECT_TRUE(test::EveryLaneCoveredOnce(t, p.field.layout, 0.05));
  EXPECT_TRUE(test::EverySampleCollisionFree(t, loose));
  EXPECT_TRUE(test::WithinModeLimits(t, model));
  EXPECT_TRUE(test::CrabKeepsHeading(t));
  EXPECT_TRUE(test::CrabMovesAlongItsAngle(t, 0.01));
  EXPECT_TRUE(test::ModeChangesOnlyAtRestOrOnStraightWheels(t));
  EXPECT_TRUE(test::TimingConsistent(t, 0.02));
  EXPECT_TRUE(test::SteeringRateWithinLimit(t, v));
  EXPECT_TRUE(test::SteeringAccelWithinLimit(t, v));
  int shifts = 0, rolled = 0;
  for (const TransitionStops& ts : transition_stops(t)) {
    if (ts.transit || !ts.crab) continue;
    ++shifts;
    EXPECT_TRUE(ts.reverses);
    EXPECT_GE(ts.stops, 1) << "crab shift " << shifts;
    EXPECT_LE(ts.stops, 3) << "crab shift " << shifts;
    rolled += ts.stops == 1 ? 1 : 0;
  }
  EXPECT_GT(shifts, 80);
  EXPECT_GT(rolled, 75);
}

// The example field's transits (from its entrance, and back to it), under a
// policy that allows reversing anywhere: forwards, RRT* finding a way round
// the row ends instead of the first way RRTConnect finds (reversing back
// along the last lane).
TEST(Smoother, TheExampleFieldsTransitsAreDrivenForwards) {
  const AsPlanned p = plan_as_the_cli("example_local.geojson", DrivingPolicy{ReverseUse::anywhere, 3.0});
  const pipeline::FieldPlan& fp = p.plan;
  const auto& q = fp.plan.trajectory.samples;
  std::size_t transits = 0;
  for (const PlannedTransition& pt : fp.plan.transitions) transits += pt.from_lane && pt.to_lane ? 0u : 1u;
  EXPECT_EQ(transits, 2u);
  // From the entrance to the first lane sample, and from the last lane sample back: no reverse sample.
  const auto lane = [](const TrajectorySample& s) { return s.kind == SegmentKind::lane; };
  const auto first_lane = std::find_if(q.begin(), q.end(), lane);
  const auto last_lane = std::find_if(q.rbegin(), q.rend(), lane).base();
  ASSERT_NE(first_lane, q.end());
  for (auto it = q.begin(); it != first_lane; ++it) EXPECT_EQ(it->direction, DrivingDirection::forward) << "at t = " << it->t_s;
  for (auto it = last_lane; it != q.end(); ++it) EXPECT_EQ(it->direction, DrivingDirection::forward) << "at t = " << it->t_s;
  EXPECT_GT(q.end() - last_lane, 100);  // the return is a real drive
}

TEST(Smoother, AStraightPathDoesNotMove) {
  Trajectory t;
  for (int i = 0; i <= 50; ++i) {
    TrajectorySample q;
    q.x_m = 0.1 * i;
    q.s_m = 0.1 * i;
    q.t_s = 0.1 * i;
    q.speed_mps = (i == 0 || i == 50) ? 0.0 : 1.0;
    q.kind = SegmentKind::lane;
    q.lane_id = 0;
    t.samples.push_back(q);
  }
  const Planned s = plan(maps::load_field(test::source_path("examples/fields/example_local.geojson")));
  t.samples.front().x_m += 0.0;
  for (auto& q : t.samples) q.x_m += 15.0, q.y_m = 13.25;  // inside lane-002's corridor
  const SmoothResult r = smooth(t, *s.model, *s.checker, {});
  ASSERT_EQ(r.trajectory.samples.size(), t.samples.size());
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    EXPECT_NEAR(r.trajectory.samples[i].x_m, t.samples[i].x_m, 1e-12);
    EXPECT_NEAR(r.trajectory.samples[i].y_m, t.samples[i].y_m, 1e-12);
  }
  EXPECT_EQ(r.runs_smoothed, 0);
  EXPECT_TRUE(test::TimingConsistent(r.trajectory, 0.02));
}

TEST(Smoother, DegenerateInputIsHandled) {
  const Planned s = plan(maps::load_field(test::source_path("examples/fields/example_local.geojson")));
  EXPECT_THROW((void)smooth(Trajectory{}, *s.model, *s.checker, {}), Error);
  Trajectory two;
  TrajectorySample a;
  a.x_m = 20.0, a.y_m = 13.25;
  TrajectorySample b = a;
  b.x_m = 20.5, b.s_m = 0.5, b.t_s = 1.0;
  two.samples = {a, b};
  const SmoothResult r2 = smooth(two, *s.model, *s.checker, {});
  ASSERT_GE(r2.trajectory.samples.size(), 2u);
  EXPECT_DOUBLE_EQ(r2.trajectory.samples.back().x_m, 20.5);
  // Duplicates and zero-length segments: repeated samples inside a run.
  Trajectory dup = two;
  dup.samples.insert(dup.samples.begin() + 1, a);
  dup.samples.insert(dup.samples.begin() + 1, a);
  const SmoothResult rd = smooth(dup, *s.model, *s.checker, {});
  EXPECT_NO_THROW(validate(rd.trajectory));
  EXPECT_DOUBLE_EQ(rd.trajectory.samples.back().x_m, 20.5);
}

TEST(Smoother, APathThroughAnObstacleIsReportedNotHidden) {
  const Planned s = plan(maps::load_field(test::source_path("examples/fields/example_local.geojson")));
  // Straight through the post at (55, 20).
  Trajectory t;
  for (int i = 0; i <= 60; ++i) {
    TrajectorySample q;
    q.x_m = 52.0 + 0.1 * i, q.y_m = 20.0, q.s_m = 0.1 * i, q.t_s = 0.1 * i;
    q.kind = SegmentKind::transition;
    t.samples.push_back(q);
  }
  const SmoothResult r = smooth(t, *s.model, *s.checker, {});
  EXPECT_LT(r.before.min_clearance_m, 0.0);
  EXPECT_LT(r.after.min_clearance_m, 0.0);  // not smoothed away: a straight run is kept, and the report says it collides
}

}  // namespace
}  // namespace rowpilot::planner
