#pragma once
// Occupancy grid and signed Euclidean distance field of a field, metres.
// Cell (ix, iy) covers [x0 + ix*res, x0 + (ix+1)*res) x [y0 + iy*res, ...);
// values sit at cell centres. The distance field is positive in free space
// (distance to the nearest occupied cell centre) and negative inside obstacles
// (minus the distance to the nearest free cell centre), so it is exact to
// within one cell of the true Euclidean distance to the shapes.

#include <algorithm>
#include <cstdint>
#include <optional>
#include <vector>

#include "rowpilot/maps/field.hpp"

namespace rowpilot::maps {

struct GridSpec {
  Vec2 origin_m;  // lower-left corner of cell (0, 0)
  double resolution_m = 0.1;
  int width = 0;   // cells along x (east)
  int height = 0;  // cells along y (north)

  [[nodiscard]] std::size_t size() const noexcept { return static_cast<std::size_t>(width) * static_cast<std::size_t>(height); }
  [[nodiscard]] std::size_t index(int ix, int iy) const noexcept {
    return static_cast<std::size_t>(iy) * static_cast<std::size_t>(width) + static_cast<std::size_t>(ix);
  }
  [[nodiscard]] Vec2 centre(int ix, int iy) const noexcept {
    return {origin_m.x + (ix + 0.5) * resolution_m, origin_m.y + (iy + 0.5) * resolution_m};
  }
  [[nodiscard]] bool contains(int ix, int iy) const noexcept { return ix >= 0 && iy >= 0 && ix < width && iy < height; }
};

class OccupancyGrid {
 public:
  OccupancyGrid(GridSpec spec, bool occupied);

  [[nodiscard]] const GridSpec& spec() const noexcept { return spec_; }
  // Outside the grid counts as occupied.
  [[nodiscard]] bool occupied(int ix, int iy) const noexcept { return !spec_.contains(ix, iy) || cells_[spec_.index(ix, iy)] != 0; }
  void set(int ix, int iy, bool occupied) noexcept { cells_[spec_.index(ix, iy)] = occupied ? 1 : 0; }
  // Marks every cell whose centre lies inside the polygon (holes excluded).
  void fill(const Polygon& polygon, bool occupied);
  [[nodiscard]] const std::vector<std::uint8_t>& cells() const noexcept { return cells_; }
  [[nodiscard]] std::size_t count_occupied() const noexcept;

 private:
  GridSpec spec_;
  std::vector<std::uint8_t> cells_;
};

struct RasterOptions {
  double resolution_m = 0.1;
  double padding_m = 1.0;  // grid margin around the boundary (occupied)
  bool rows_block = true;  // row canopies (row_width_m bands) are occupied
};

// The field's OctoMap is not read here: derive_layout (lanes.hpp) projects it
// once for the vehicle and blocks its tall cells (block_tall_cells).
// Outside the boundary, its holes, obstacles, no-go zones and (optionally)
// row canopies are occupied. Throws rowpilot::Error (bad_input) for a grid of
// more than 100 million cells.
[[nodiscard]] OccupancyGrid rasterize(const Field& field, const RasterOptions& options = {});

class DistanceField {
 public:
  explicit DistanceField(const OccupancyGrid& grid);

  [[nodiscard]] const GridSpec& spec() const noexcept { return spec_; }
  // Signed distance at a cell centre, m.
  [[nodiscard]] double at(int ix, int iy) const noexcept;
  // Bilinear interpolation between cell centres; clamped at the grid edge.
  [[nodiscard]] double bilinear(Vec2 p_m) const noexcept;
  // Bicubic (Catmull-Rom) interpolation with its gradient, by Ceres'
  // BiCubicInterpolator over the same values (what the smoother uses).
  struct Sample {
    double distance_m;
    Vec2 gradient;
  };
  [[nodiscard]] Sample bicubic(Vec2 p_m) const noexcept;
  // Values row-major (y outer), for building a ceres::Grid2D elsewhere.
  [[nodiscard]] const std::vector<double>& values() const noexcept { return values_; }
  // Lowers the value at a cell to `value_m` if that is smaller: something
  // added that far away (a distance to a union is the least of the
  // distances to its parts).
  void lower(int ix, int iy, double value_m) noexcept {
    double& v = values_[spec_.index(ix, iy)];
    v = std::min(v, value_m);
  }

 private:
  GridSpec spec_;
  std::vector<double> values_;
};

}  // namespace rowpilot::maps
