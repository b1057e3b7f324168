// The planning pipeline from a field file: the OctoMap the file names blocks
// the plan (the CLI's plan once ignored it), the plan is the planner's own,
// and smoothing runs on the same collision model.

#include "rowpilot/pipeline/field_plan.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "rowpilot/maps/generator.hpp"
#include "rowpilot/maps/geojson.hpp"
#include "support/test_data.hpp"
#include "support/voxel_bands.hpp"

namespace rowpilot::pipeline {
namespace {

std::filesystem::path temp_dir() {
  const auto dir = std::filesystem::temp_directory_path() / "rowpilot_pipeline_tests";
  std::filesystem::create_directories(dir);
  return dir;
}

maps::SyntheticFieldSpec small_field() {
  maps::SyntheticFieldSpec spec;
  spec.rows = 4;
  spec.spacing_m = 2.5;
  spec.length_m = 15.0;
  spec.headland_m = 8.0;
  return spec;
}

// The field written as its file, naming `octomap` (a file beside it) when given.
std::filesystem::path write_field(const maps::Field& f, const std::string& name) {
  const auto path = temp_dir() / name;
  std::ofstream(path) << maps::to_geojson(f);
  return path;
}

TEST(FieldPlan, TheOctomapAFieldFileNamesBlocksThePlan) {
  const VehicleProfile v = test::paper_prototype();
  maps::Field open = maps::generate_field(small_field());
  PlanJob job;
  job.smooth.reset();
  const FieldPlan free_plan = plan_field(prepare_field(write_field(open, "open.geojson"), v), job);
  const double reach = test::furthest_east(free_plan.plan.trajectory, v.geometry);
  ASSERT_GT(reach, 16.0);  // the turns use the east headland

  // The same field naming a wall just inside that reach, as a file beside it.
  const double wall = reach - 0.6;
  test::write_voxel_bands(open, {wall}, 1.5, temp_dir() / "wall.bt");
  maps::Field walled = open;
  walled.octomap_path = "wall.bt";
  const PreparedField prepared = prepare_field(write_field(walled, "walled.geojson"), v);
  ASSERT_TRUE(prepared.field.octomap_path.has_value());
  const maps::GridSpec& g = prepared.layout.distance->spec();
  const int ix = static_cast<int>((wall + 0.15 - g.origin_m.x) / g.resolution_m);
  const int iy = static_cast<int>((2.0 - g.origin_m.y) / g.resolution_m);
  EXPECT_LT(prepared.layout.distance->at(ix, iy), 0.0);  // the wall is occupied in the plan's grid
  const FieldPlan p = plan_field(prepared, job);
  EXPECT_LT(test::furthest_east(p.plan.trajectory, v.geometry), wall);
}

TEST(FieldPlan, PlanThenSmoothIsThePlannersPlanWithCurveHeadroomSmoothed) {
  const VehicleProfile v = test::paper_prototype();
  const PreparedField f = prepare_field(maps::generate_field(small_field()), v);
  PlanJob raw;
  raw.smooth.reset();
  const FieldPlan planned = plan_field(f, raw);
  EXPECT_FALSE(planned.smoothing.has_value());
  const planner::Plan direct = planner::plan_field(f.field, f.layout, v, raw.plan);
  ASSERT_EQ(planned.plan.trajectory.samples.size(), direct.trajectory.samples.size());
  EXPECT_EQ(planned.plan.trajectory.duration_s(), direct.trajectory.duration_s());

  // Smoothing plans the curves with headroom for the smoother and costs the
  // candidates as the smoother drives them, then smooths that plan.
  const FieldPlan smoothed = plan_field(f, PlanJob{});
  ASSERT_TRUE(smoothed.smoothing.has_value());
  planner::PlanOptions roomy = raw.plan;
  roomy.transition.curve_headroom = PlanJob{}.smoothing_curve_headroom;
  roomy.limits.rolling_joins = true;
  const planner::Plan with_room = planner::plan_field(f.field, f.layout, v, roomy);
  const planner::SmoothResult again = smooth(f, with_room.trajectory, raw.plan.limits);
  EXPECT_EQ(smoothed.plan.trajectory.samples.size(), again.trajectory.samples.size());
  EXPECT_EQ(smoothed.plan.trajectory.duration_s(), again.trajectory.duration_s());
  EXPECT_EQ(smoothed.smoothing->runs_smoothed, again.runs_smoothed);
}

}  // namespace
}  // namespace rowpilot::pipeline
