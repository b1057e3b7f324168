#pragma once
// What a field holds and, for a vehicle, what its layout makes of it: the
// figures `rowpilot map info` prints (docs/cli.md), for any program that wants
// them without formatting its own.

#include <cstddef>
#include <string>
#include <vector>

#include "rowpilot/maps/field.hpp"
#include "rowpilot/maps/lanes.hpp"

namespace rowpilot::maps {

struct Spread {
  double min = 0.0;
  double median = 0.0;  // the upper median of an even count
  double max = 0.0;
};

// How the lanes follow the mapping tool's mid-row lines, over all of them.
struct MidRowCoverage {
  std::vector<MidRowCheck> lines;
  double covered_pct = 0.0;  // of their total length, the share a lane runs beside
  double worst_m = 0.0;      // the largest lane-to-line distance there
  std::string worst_id;      // the line where it is
};

struct LayoutSummary {
  double median_row_spacing_m = 0.0;
  double headland_area_m2 = 0.0;
  std::size_t between_lanes = 0;
  std::size_t edge_lanes = 0;
  std::size_t straddle_lanes = 0;
  std::optional<MidRowCoverage> mid_row;  // set when the field has mid-row lines
};

struct FieldSummary {
  double area_m2 = 0.0;
  std::size_t boundary_vertices = 0;
  std::size_t boundary_holes = 0;
  Box bbox;
  std::size_t rows = 0;
  Spread row_length_m;  // all 0 without rows
  std::size_t obstacles = 0;
  std::size_t no_go_zones = 0;
  std::size_t entrances = 0;
  // The loader's notes, then the layout's, then one for each mid-row line a
  // lane runs beside for less than 90 % of its length.
  std::vector<std::string> notes;
  std::optional<LayoutSummary> layout;  // set when a layout was given
};

// `layout`: the field's layout for a vehicle, or null for the field alone.
[[nodiscard]] FieldSummary summarize(const Field& field, const FieldLayout* layout = nullptr);

}  // namespace rowpilot::maps
