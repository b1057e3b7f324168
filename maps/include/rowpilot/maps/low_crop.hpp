#pragma once
// What the body passes over but the wheels must not touch: the canopies of
// rows the lanes straddle, and OctoMap voxels of low crop (taller than the
// ground, no taller than the vehicle's ground clearance). The footprint
// checker (footprint.hpp) keeps every wheel clear of them.
//
// Distances are exact to the shapes, not to a grid: a straddled canopy is its
// plant line buffered by half its width (or its outline), a voxel column is
// the projected cell it stands in. A straddled row leaves a few centimetres
// beside each wheel, far less than a distance field's cell.

#include <cstddef>
#include <memory>
#include <vector>

#include "rowpilot/maps/field.hpp"
#include "rowpilot/maps/octomap_grid.hpp"

namespace rowpilot::maps {

class LowCrop {
 public:
  // The canopies of `rows`, and the low cells of `octomap` where it is given.
  LowCrop(const std::vector<const Row*>& rows, const OctomapProjection* octomap);
  ~LowCrop();
  LowCrop(const LowCrop&) = delete;
  LowCrop& operator=(const LowCrop&) = delete;

  [[nodiscard]] bool empty() const noexcept { return shapes_ == 0; }
  // How many shapes: canopies plus runs of low cells.
  [[nodiscard]] std::size_t shapes() const noexcept { return shapes_; }
  // Distance from p to the nearest low shape, m: <= 0 on or inside one;
  // `reach_m` when nothing lies within reach_m.
  [[nodiscard]] double distance_m(Vec2 p, double reach_m) const;

 private:
  struct Index;
  std::unique_ptr<Index> index_;
  std::size_t shapes_ = 0;
};

}  // namespace rowpilot::maps
