#pragma once
// What `rowpilot plan` writes besides the trajectory JSON/CSV: GeoJSON for
// GIS tools and the drawing (the report's text is pipeline/plan_report.hpp).

#include <string>

#include "rowpilot/maps/field.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/pipeline/plan_report.hpp"
#include "rowpilot/planner/plan.hpp"
#include "rowpilot/planner/smoother.hpp"

namespace rowpilot::cli {

// One LineString per run of samples of the same kind, mode, direction and
// lane; WGS84 when the field came in WGS84, else local metres (the
// collection's "frame" says which).
[[nodiscard]] std::string plan_to_geojson(const planner::Plan& plan, const maps::Field& field);

// The field with the path over it, coloured by steering mode, reversing dashed.
void draw_plan(const std::string& path, const planner::Plan& plan, const maps::Field& field, const maps::FieldLayout& layout);

}  // namespace rowpilot::cli
