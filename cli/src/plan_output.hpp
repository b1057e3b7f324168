#pragma once
// What `rowpilot plan` writes besides the trajectory JSON/CSV: GeoJSON for
// GIS tools, the drawing, the per-transition explanation and the summary.

#include <string>

#include "rowpilot/maps/field.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/planner/plan.hpp"
#include "rowpilot/planner/smoother.hpp"

namespace rowpilot::cli {

// One LineString per run of samples of the same kind, mode, direction and
// lane; WGS84 when the field came in WGS84, else local metres (the
// collection's "frame" says which).
[[nodiscard]] std::string plan_to_geojson(const planner::Plan& plan, const maps::Field& field);

// The field with the path over it, coloured by steering mode, reversing dashed.
void draw_plan(const std::string& path, const planner::Plan& plan, const maps::Field& field, const maps::FieldLayout& layout);

// For each transition: every candidate's time, length, headland depth and
// verdict, and why the winner won.
[[nodiscard]] std::string explain(const planner::Plan& plan);

// The smoother's before/after table.
// The before/after table and the runs smoothed, needing none and refused
// (with the reasons counted); `every_run` lists each refused run too.
[[nodiscard]] std::string smoothing_report(const planner::SmoothResult& r, bool every_run);

[[nodiscard]] std::string summary(const planner::Plan& plan, const maps::FieldLayout& layout, double planning_s);

}  // namespace rowpilot::cli
