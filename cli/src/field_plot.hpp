#pragma once
// A field drawn on a Canvas: boundary, headland, no-go zones, rows, lanes,
// obstacles and entrances (map render and plan drawings share it).

#include <vector>

#include "plot.hpp"
#include "rowpilot/maps/field.hpp"
#include "rowpilot/maps/lanes.hpp"

namespace rowpilot::cli {

[[nodiscard]] std::vector<Vec2> points_of(const maps::Polyline& line);
[[nodiscard]] std::vector<std::vector<Vec2>> rings_of(const maps::Polygon& polygon);

// `layout` may be null: then no lanes and headland.
void draw_field(Canvas& canvas, const maps::Field& field, const maps::FieldLayout* layout);

}  // namespace rowpilot::cli
