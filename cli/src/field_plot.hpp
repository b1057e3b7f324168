#pragma once
// A field drawn on a Canvas: boundary, headland, no-go zones, rows, lanes,
// obstacles and entrances (map render and plan drawings share it).

#include <string>
#include <utility>
#include <vector>

#include "plot.hpp"
#include "rowpilot/maps/field.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/planner/trajectory.hpp"

namespace rowpilot::cli {

[[nodiscard]] std::vector<Vec2> points_of(const maps::Polyline& line);
[[nodiscard]] std::vector<std::vector<Vec2>> rings_of(const maps::Polygon& polygon);

// `layout` may be null: then no lanes and headland.
void draw_field(Canvas& canvas, const maps::Field& field, const maps::FieldLayout* layout);

// A plan (grey) with named driven paths over it, each in its own colour.
void draw_driven_paths(const std::string& path, const planner::Trajectory& plan,
                       const std::vector<std::pair<std::string, std::vector<Vec2>>>& driven, const std::string& title);

}  // namespace rowpilot::cli
