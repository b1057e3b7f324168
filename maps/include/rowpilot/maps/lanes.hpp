#pragma once
// What a robot drives in a field: lanes between (or over) crop rows, their
// ends, and the headland where it turns. Derived from a Field for a vehicle.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rowpilot/maps/field.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::maps {

enum class LaneKind {
  between_rows,  // centre line midway between two neighbouring rows
  edge,          // outside the outermost row of a block, half a spacing away
  straddle,      // over a row, wheels either side of the canopy
};

[[nodiscard]] const char* to_string(LaneKind kind) noexcept;

struct Lane {
  std::string id;
  LaneKind kind = LaneKind::between_rows;
  Polyline centre;  // driven line, from one headland end to the other
  // Lateral room for the body centre before the footprint (or, straddling,
  // a wheel) touches a canopy: min over the lane, m. Always > 0.
  double corridor_half_width_m = 0.0;
  double spacing_m = 0.0;  // local row spacing, median over the lane
  std::string left_row;    // rows on either side (for straddle: the row under it)
  std::string right_row;
  // Distance from each end along the lane's direction to the boundary, m.
  double headland_depth_start_m = 0.0;
  double headland_depth_end_m = 0.0;
};

enum class LanePlacement { between, straddle, automatic };
// "between", "straddle", "auto".
[[nodiscard]] std::optional<LanePlacement> parse_lane_placement(std::string_view name) noexcept;

struct LaneOptions {
  LanePlacement placement = LanePlacement::automatic;
  bool edge_lanes = true;           // also drive outside the outermost rows
  double sample_step_m = 0.5;       // resolution of the lane centre lines
  double min_lane_length_m = 2.0;   // shorter pieces (after cuts) are dropped
  double boundary_margin_m = 0.0;   // the headland keeps this far from the boundary
};

struct FieldLayout {
  std::vector<Lane> lanes;
  MultiPolygon cropped;   // the area taken by the rows (each row +- 0.525 of its spacing)
  MultiPolygon headland;  // boundary shrunk by the margin, minus cropped, obstacles and no-go zones
  double median_spacing_m = 0.0;
};

// Throws rowpilot::Error (infeasible) when the vehicle fits no lane.
[[nodiscard]] FieldLayout derive_layout(const Field& field, const VehicleProfile& vehicle, const LaneOptions& options = {});

}  // namespace rowpilot::maps
