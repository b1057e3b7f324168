// The smoother: smoothed plans still pass every path checker and now also
// drive through former stops within the steering rate; ends are kept
// exactly; a smooth path barely moves; degenerate input is handled.

#include "rowpilot/planner/smoother.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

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
  // The ends are kept exactly.
  for (const auto& [a, b] : {std::pair{t.samples.front(), s.planned.samples.front()}, std::pair{t.samples.back(), s.planned.samples.back()}}) {
    EXPECT_DOUBLE_EQ(a.x_m, b.x_m);
    EXPECT_DOUBLE_EQ(a.y_m, b.y_m);
    EXPECT_DOUBLE_EQ(a.heading_rad, b.heading_rad);
  }
  EXPECT_LE(r.after.duration_s, r.before.duration_s + 1e-6);
  EXPECT_LE(r.after.stops, r.before.stops);
  for (double rate : r.after.peak_steer_rate_radps) EXPECT_LE(rate, v.steering.rate_max_radps * 1.02);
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
