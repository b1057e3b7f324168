#pragma once
// The planning pipeline in one place: a field file and a vehicle become the
// field, its layout (lanes, headland, the distance field with the field's
// OctoMap, low crop) and a plan, smoothed with Ceres and timed. The CLI's
// plan and smooth commands, the tests and a program embedding rowpilot call
// these and nothing else to plan a field.

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "rowpilot/maps/field.hpp"
#include "rowpilot/maps/field_io.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/planner/plan.hpp"
#include "rowpilot/planner/replan.hpp"
#include "rowpilot/planner/smoother.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::pipeline {

// A field as the planner sees it for one vehicle.
struct PreparedField {
  maps::Field field;
  maps::FieldLayout layout;
  VehicleProfile vehicle;
};

// Loads the field file (any format maps::load_field reads) and derives its
// layout. Throws rowpilot::Error: bad_input for a file, profile or option
// that is not one (naming it), infeasible for a field without a lane the
// vehicle can drive.
[[nodiscard]] PreparedField prepare_field(const std::filesystem::path& field_path, const VehicleProfile& vehicle,
                                          const maps::LaneOptions& lanes = {}, const maps::FieldLoadOptions& load = {});
// The same for a field already in memory.
[[nodiscard]] PreparedField prepare_field(maps::Field field, const VehicleProfile& vehicle, const maps::LaneOptions& lanes = {});

struct PlanJob {
  planner::PlanOptions plan;
  // Smoothing (Ceres); without a value the plan stays as planned, stopping
  // to re-steer at every joint. Its lane speed and lanes are the plan's.
  std::optional<planner::SmootherOptions> smooth = planner::SmootherOptions{};
  // When smoothing: the transitions' curve headroom (TransitionOptions::
  // curve_headroom), so that the smoother can blend their joints.
  double smoothing_curve_headroom = 0.25;
};

struct FieldPlan {
  planner::Plan plan;                              // plan.trajectory is the final (smoothed, timed) trajectory
  std::optional<planner::SmoothResult> smoothing;  // the smoother's report, when it ran (its trajectory moved into plan)
};

// Plans every lane and its transitions, then smooths. Throws rowpilot::Error
// as planner::plan_field does: bad input for an option out of range
// (PlanOptions::validate), infeasible; the options a message names are in
// Error::options, for Error::respelled.
[[nodiscard]] FieldPlan plan_field(const PreparedField& field, const PlanJob& job = {});

// The replanner that dodges obstacles in `plan`'s lanes (planner/replan.hpp),
// on the field it was planned on. Throws rowpilot::Error (bad_input)
// naming `source` (the field's file) when `plan` lists its field's lanes
// and they are not this field's.
[[nodiscard]] std::shared_ptr<const planner::Replanner> replanner_for(const PreparedField& field, const planner::Trajectory& plan,
                                                                      const std::string& source);

// Smooths a trajectory planned on `field` (rowpilot plan --no-smooth, or
// any trajectory) within `limits`, lanes driven at `options.lane_speed_mps`.
[[nodiscard]] planner::SmoothResult smooth(const PreparedField& field, const planner::Trajectory& planned,
                                           const planner::MotionLimits& limits, planner::SmootherOptions options = {});

// A lane as `rowpilot map info --format json` lists it (docs/cli.md): id,
// kind, length, corridor, spacing, rows, headland depths, ends, slot.
[[nodiscard]] nlohmann::json lane_json(const maps::Lane& lane);

// What a trajectory on `field` demands of the vehicle within `limits`
// (curvature, clearance, stops, steering rates): the smoothing report's
// figures for any trajectory.
[[nodiscard]] planner::PathStats path_stats(const PreparedField& field, const planner::Trajectory& t, const planner::MotionLimits& limits);

}  // namespace rowpilot::pipeline
