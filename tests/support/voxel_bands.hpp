#pragma once
// OctoMaps for tests of fields that name one: a floor of ground voxels under
// the field's extent and bands of voxels 0.3 m thick across it, and how far
// east a plan's footprint reaches (the bands run north-south).

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <vector>

#include "rowpilot/maps/field.hpp"
#include "rowpilot/planner/trajectory.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::test {

// Writes `path` (.bt): the floor, and at each of `bands_x_m` a band from x to
// x + 0.3 m over the field's whole extent north-south, its voxels' tops up to
// `top_m` above the ground (0.1 m voxels; the ground voxel is z in [0, 0.1)).
inline std::filesystem::path write_voxel_bands(const maps::Field& f, const std::vector<double>& bands_x_m, double top_m,
                                               const std::filesystem::path& path) {
  constexpr double kRes = 0.1;
  octomap::OcTree tree(kRes);
  const maps::Box box = boost::geometry::return_envelope<maps::Box>(f.boundary);
  for (double x = box.min_corner().x(); x < box.max_corner().x(); x += kRes) {
    for (double y = box.min_corner().y(); y < box.max_corner().y(); y += kRes)
      tree.updateNode(octomap::point3d(float(x), float(y), 0.05f), true);
  }
  for (const double x_m : bands_x_m) {
    for (double x = x_m + 0.05; x < x_m + 0.3; x += kRes) {
      for (double y = box.min_corner().y(); y < box.max_corner().y(); y += kRes) {
        for (double z = 0.15; z < top_m; z += kRes) tree.updateNode(octomap::point3d(float(x), float(y), float(z)), true);
      }
    }
  }
  std::filesystem::create_directories(path.parent_path());
  tree.writeBinary(path.string());
  return path;
}

// The furthest east any corner of the footprint reaches over a trajectory.
inline double furthest_east(const planner::Trajectory& t, const Geometry& g) {
  double x = -INFINITY;
  for (const planner::TrajectorySample& s : t.samples) {
    x = std::max(x, s.x_m + 0.5 * g.footprint_length_m * std::abs(std::cos(s.heading_rad)) +
                        0.5 * g.footprint_width_m * std::abs(std::sin(s.heading_rad)));
  }
  return x;
}

}  // namespace rowpilot::test
