#pragma once
// What a robot drives in a field: lanes between (or over) crop rows, their
// ends, and the headland where it turns. Derived from a Field for a vehicle.

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rowpilot/core/named.hpp"
#include "rowpilot/maps/field.hpp"
#include "rowpilot/maps/footprint.hpp"
#include "rowpilot/maps/grid.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::maps {

enum class LaneKind {
  between_rows,  // centre line midway between two neighbouring rows
  edge,          // outside the outermost row of a block, half a spacing away
  straddle,      // over a row, wheels either side of the canopy
};

[[nodiscard]] const char* to_string(LaneKind kind) noexcept;

// How a lane piece ends: where its rows end and the footprint can drive
// straight on until it is clear of them (the headland lies ahead), or where
// the footprint check stopped it or something stands just beyond (an
// obstacle, no-go zone, hole, the boundary or a canopy ahead: the robot
// cannot drive on, only back).
enum class LaneEnd { rows_end, blocked };
[[nodiscard]] const char* to_string(LaneEnd end) noexcept;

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
  LaneEnd start = LaneEnd::rows_end;  // how the piece ends at its first and last point
  LaneEnd end = LaneEnd::rows_end;
  // Lanes at one lateral position across their family of parallel rows
  // (the pieces of a lane cut by an obstacle, hole or no-go zone, or the
  // lanes either side of a hole) share a slot; slots are numbered right to
  // left across the family.
  std::size_t slot = 0;
  int family = 0;  // the family of parallel rows the lane runs along
  // Where the piece's ends lie along the family (arc length along its
  // longest row, extended), m: for comparing pieces of neighbouring slots.
  double station_start_m = 0.0;
  double station_end_m = 0.0;
};

enum class LanePlacement { between, straddle, automatic };
// Their names, in the order lists give them.
inline constexpr std::array<Named<LanePlacement>, 3> kLanePlacements{{
    {"auto", LanePlacement::automatic, "over the rows when the wheels clear every canopy, else between them"},
    {"between", LanePlacement::between, "in the gaps between rows"},
    {"straddle", LanePlacement::straddle, "over the rows"},
}};
[[nodiscard]] std::optional<LanePlacement> parse_lane_placement(std::string_view name) noexcept;
// The placement `name` names; else bad input "<what>: 'name' is not auto, between or straddle".
[[nodiscard]] LanePlacement lane_placement_named(std::string_view name, std::string_view what);

struct LaneOptions {
  LanePlacement placement = LanePlacement::automatic;
  bool edge_lanes = true;          // also drive outside the outermost rows
  double sample_step_m = 0.5;      // resolution of the lane centre lines
  double min_lane_length_m = 2.0;  // shorter pieces (after cuts) are dropped
  double boundary_margin_m = 0.0;  // the headland polygon keeps this far from the boundary
  // The collision model (footprint.hpp) every user of the layout shares.
  double grid_resolution_m = 0.1;    // of the occupancy grid and distance field
  double clearance_margin_m = 0.02;  // kept between the footprint and anything it must not touch

  // Throws rowpilot::Error (bad input) for a value out of its range, its
  // key in Error::options ("LaneOptions::grid_resolution_m"): the sample
  // step in (0, 10] m, the grid resolution in (0, 2] m, the lane length in
  // [0, 1000] m, the margins in [0, 100] m and the clearance margin in
  // [0, 1] m. derive_layout calls it first.
  void validate() const;
};

// What the layout took from the field's OctoMap (Field::octomap_path).
struct OctomapUse {
  std::size_t occupied_voxels = 0;
  std::size_t tall_cells = 0;  // grid cells blocked: a voxel rises above the ground clearance
  std::size_t low_cells = 0;   // cells with low crop only (the wheels keep off them)
  double cell_m = 0.0;         // the grid's resolution
};

struct FieldLayout {
  std::vector<Lane> lanes;
  MultiPolygon cropped;   // the area taken by the rows (each row +- 0.525 of its spacing)
  MultiPolygon headland;  // boundary shrunk by the margin, minus cropped, obstacles and no-go zones
  double median_spacing_m = 0.0;
  // Lanes dropped or cut, and why (for map info and the plan's report).
  std::vector<std::string> notes;
  // The distance field every collision check of this layout uses: outside
  // the boundary, holes, obstacles, no-go zones, OctoMap voxels above the
  // vehicle's ground clearance and (unless the lanes straddle them) row
  // canopies are occupied.
  std::shared_ptr<const DistanceField> distance;
  // What the wheels keep clear of while the body passes over it: the
  // canopies of straddled rows, OctoMap voxels no taller than the ground
  // clearance. Null when the field has none.
  std::shared_ptr<const LowCrop> low_crop;
  std::optional<OctomapUse> octomap;  // set when the field names an OctoMap
  double clearance_margin_m = 0.02;

  // The footprint checker lanes were cut with; `distance` must outlive it.
  [[nodiscard]] FootprintChecker checker(const Geometry& geometry) const { return {*distance, geometry, clearance_margin_m, low_crop}; }
};

// The lanes of a field for a vehicle: each lane is kept where the footprint,
// on its centre line and heading along it, is free (footprint.hpp), and cut
// into pieces where it is not; pieces shorter than min_lane_length_m are
// dropped with a note. Throws rowpilot::Error (infeasible) when the field has
// no lane the vehicle can drive (no rows, or none wide enough), bad_input for
// bad options or a grid too large.
[[nodiscard]] FieldLayout derive_layout(const Field& field, const VehicleProfile& vehicle, const LaneOptions& options = {});

// How the derived lanes run along the mid-row lines a mapping tool gives
// (Field::mid_row_lines): each line sampled every 0.25 m, each sample matched
// to the nearest lane within 1 m that it lies beside (its projection inside
// the lane, not beyond an end).
struct MidRowCheck {
  std::string id;
  std::vector<std::string> lanes;  // the lanes along it
  double length_m = 0.0;
  double covered_m = 0.0;    // of its length, how much has a lane beside it
  double deviation_m = 0.0;  // the largest distance of a lane from it there
  // The lane nearest the line's middle (whether beside it or not) and how far, m.
  std::string nearest_lane;
  double nearest_m = 0.0;
};
[[nodiscard]] std::vector<MidRowCheck> check_mid_row_lines(const Field& field, const FieldLayout& layout);

}  // namespace rowpilot::maps
