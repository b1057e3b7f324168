#pragma once
// OctoMap (.bt binary, .ot full) 3-D occupancy projected to the 2-D
// traversability of one vehicle. A voxel counts by the height of its top above
// the ground: up to one voxel is the ground itself; up to the vehicle's
// ground_clearance_m it is low crop (the body passes over it, the wheels must
// not: allowed when straddling); above that it blocks the footprint.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

#include "rowpilot/maps/grid.hpp"

namespace rowpilot::maps {

struct OctomapProjection {
  GridSpec spec;                   // covers the octree's occupied extent
  std::vector<std::uint8_t> tall;  // 1 where a voxel rises above the clearance
  std::vector<std::uint8_t> low;   // 1 where only low crop stands
  double ground_z_m = 0.0;
  double octree_resolution_m = 0.0;
  std::size_t occupied_leaves = 0;
  Box extent;  // xy extent of the occupied voxels
};

// ground_z: the ground height; by default the lowest occupied voxel bottom.
// Throws rowpilot::Error (bad_input) naming the file for anything that is not a
// readable octree (truncated, another format, empty).
[[nodiscard]] OctomapProjection project_octomap(const std::filesystem::path& path, double ground_clearance_m, double resolution_m,
                                                std::optional<double> ground_z = std::nullopt);

// Marks the tall cells of a projection as occupied in a grid (same frame).
void block_tall_cells(OccupancyGrid& grid, const OctomapProjection& projection);

}  // namespace rowpilot::maps
