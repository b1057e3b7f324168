#include "rowpilot/pipeline/field_plan.hpp"

#include <utility>

#include "rowpilot/core/error.hpp"
#include "rowpilot/maps/geometry.hpp"
#include "rowpilot/planner/motion_model.hpp"

namespace rowpilot::pipeline {

PreparedField prepare_field(const std::filesystem::path& field_path, const VehicleProfile& vehicle, const maps::LaneOptions& lanes,
                            const maps::FieldLoadOptions& load) {
  return prepare_field(maps::load_field(field_path, load), vehicle, lanes);
}

PreparedField prepare_field(maps::Field field, const VehicleProfile& vehicle, const maps::LaneOptions& lanes) {
  PreparedField p;
  p.field = std::move(field);
  p.vehicle = vehicle;
  p.layout = maps::derive_layout(p.field, p.vehicle, lanes);
  return p;
}

std::shared_ptr<const planner::Replanner> replanner_for(const PreparedField& field, const planner::Trajectory& plan,
                                                        const std::string& source) {
  std::vector<std::string> lanes;
  for (const maps::Lane& l : field.layout.lanes) lanes.push_back(l.id);
  if (!plan.lanes.empty() && plan.lanes != lanes) {
    throw_bad_input(source + ": not the field the plan was planned on (its " + std::to_string(lanes.size()) + " lanes are not the plan's " +
                    std::to_string(plan.lanes.size()) + ")");
  }
  return std::make_shared<const planner::Replanner>(field.layout, field.vehicle);
}

planner::SmoothResult smooth(const PreparedField& field, const planner::Trajectory& planned, const planner::MotionLimits& limits,
                             planner::SmootherOptions options) {
  limits.validate();
  const planner::MotionModel model(field.vehicle, limits);
  const planner::FootprintChecker checker = field.layout.checker(field.vehicle.geometry);
  options.corridor_half_width_m = planner::corridor_half_widths(field.layout.lanes);
  return planner::smooth(planned, model, checker, options);
}

nlohmann::json lane_json(const maps::Lane& l) {
  return {{"id", l.id},
          {"kind", maps::to_string(l.kind)},
          {"length_m", maps::length_m(l.centre)},
          {"corridor_half_width_m", l.corridor_half_width_m},
          {"spacing_m", l.spacing_m},
          {"left_row", l.left_row},
          {"right_row", l.right_row},
          {"headland_depth_start_m", l.headland_depth_start_m},
          {"headland_depth_end_m", l.headland_depth_end_m},
          {"start", maps::to_string(l.start)},
          {"end", maps::to_string(l.end)},
          {"slot", l.slot}};
}

planner::PathStats path_stats(const PreparedField& field, const planner::Trajectory& t, const planner::MotionLimits& limits) {
  const planner::MotionModel model(field.vehicle, limits);
  return planner::path_stats(t, model, field.layout.checker(field.vehicle.geometry));
}

FieldPlan plan_field(const PreparedField& field, const PlanJob& job) {
  FieldPlan out;
  planner::PlanOptions po = job.plan;
  if (job.smooth) {
    po.transition.curve_headroom = job.smoothing_curve_headroom;
    po.limits.rolling_joins = true;  // candidates are costed as the smoother will drive them
  }
  out.plan = planner::plan_field(field.field, field.layout, field.vehicle, po);
  if (job.smooth) {
    planner::SmootherOptions so = *job.smooth;
    so.lane_speed_mps = job.plan.lane_speed_mps;
    out.smoothing = smooth(field, out.plan.trajectory, job.plan.limits, so);
    out.plan.trajectory = std::move(out.smoothing->trajectory);
    out.smoothing->trajectory = {};
  }
  return out;
}

}  // namespace rowpilot::pipeline
