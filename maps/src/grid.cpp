#include "rowpilot/maps/grid.hpp"

#include <ceres/cubic_interpolation.h>

#include <algorithm>
#include <cmath>
#include <future>
#include <limits>

#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot::maps {
namespace {

// Squared distances in cells are whole numbers: int32 holds them exactly, with
// half the memory traffic of double, while dx^2 + dy^2 < kFar, i.e. for grids
// of at most kMaxGridSide cells a side (rasterize and DistanceField check it).
constexpr std::int32_t kFar = std::numeric_limits<std::int32_t>::max() / 2;
constexpr int kMaxGridSide = 23169;  // 2 * 23169^2 < kFar

// Squared Euclidean distance transform in one dimension (Felzenszwalb and
// Huttenlocher, "Distance Transforms of Sampled Functions", 2012): the lower
// envelope of the parabolas (q - p)^2 + f(p) over the finite f(p). kFar marks
// cells with no seed in their row.
void edt_1d(const std::int32_t* f, std::int32_t* d, int n, int* v, double* z) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  int k = 0;
  int first = 0;
  while (first < n && f[first] >= kFar) ++first;
  if (first == n) {
    std::fill(d, d + n, kFar);
    return;
  }
  v[0] = first;
  z[0] = -kInf;
  z[1] = kInf;
  for (int q = first + 1; q < n; ++q) {
    if (f[q] >= kFar) continue;
    double s = 0.0;
    while (true) {
      const int p = v[k];
      s = (static_cast<double>(f[q]) + static_cast<double>(q) * q - static_cast<double>(f[p]) - static_cast<double>(p) * p) /
          (2.0 * (q - p));
      if (s > z[k] || k == 0) break;
      --k;
    }
    if (s <= z[k]) {  // k == 0 and the new parabola dominates everywhere left
      v[0] = q;
      z[1] = kInf;
      continue;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = kInf;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    const std::int32_t dq = q - v[k];
    d[q] = dq * dq + f[v[k]];
  }
}

// Squared distance (in cells) from every cell to the nearest seed cell. The
// first pass, along rows, is the exact 1-D distance by two sweeps; the second,
// along columns, is the lower envelope of parabolas (edt_1d), run on blocks of
// columns copied out contiguously so that it does not stride through memory.
std::vector<std::int32_t> squared_edt(const GridSpec& s, const std::vector<std::uint8_t>& cells, std::uint8_t seed) {
  const int w = s.width, h = s.height;
  std::vector<std::int32_t> grid(s.size());
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* c = &cells[s.index(0, y)];
    std::int32_t* g = &grid[s.index(0, y)];
    int last = -1;
    for (int x = 0; x < w; ++x) {
      if (c[x] == seed) last = x;
      g[x] = last < 0 ? kFar : x - last;
    }
    last = -1;
    for (int x = w - 1; x >= 0; --x) {
      if (c[x] == seed) last = x;
      if (last >= 0) g[x] = std::min(g[x], last - x);
      g[x] = g[x] >= kFar ? kFar : g[x] * g[x];
    }
  }
  constexpr int kBlock = 16;
  std::vector<std::int32_t> f(static_cast<std::size_t>(kBlock) * static_cast<std::size_t>(h));
  std::vector<std::int32_t> d(static_cast<std::size_t>(h));
  std::vector<double> z(static_cast<std::size_t>(h) + 1);
  std::vector<int> v(static_cast<std::size_t>(h));
  for (int x0 = 0; x0 < w; x0 += kBlock) {
    const int n = std::min(kBlock, w - x0);
    for (int y = 0; y < h; ++y) {
      const std::int32_t* row = &grid[s.index(x0, y)];
      for (int b = 0; b < n; ++b) f[static_cast<std::size_t>(b * h + y)] = row[b];
    }
    for (int b = 0; b < n; ++b) {
      std::int32_t* column = &f[static_cast<std::size_t>(b * h)];
      edt_1d(column, d.data(), h, v.data(), z.data());
      std::copy(d.begin(), d.end(), column);
    }
    for (int y = 0; y < h; ++y) {
      std::int32_t* row = &grid[s.index(x0, y)];
      for (int b = 0; b < n; ++b) row[b] = f[static_cast<std::size_t>(b * h + y)];
    }
  }
  return grid;
}

}  // namespace

OccupancyGrid::OccupancyGrid(GridSpec spec, bool occupied) : spec_(spec), cells_(spec.size(), occupied ? 1 : 0) {}

std::size_t OccupancyGrid::count_occupied() const noexcept {
  return static_cast<std::size_t>(std::count(cells_.begin(), cells_.end(), std::uint8_t{1}));
}

void OccupancyGrid::fill(const Polygon& polygon, bool occupied) {
  // Scanline fill with the even-odd rule over all rings (outer and holes),
  // sampling each grid row at its cell centres.
  std::vector<const Polygon::ring_type*> rings{&polygon.outer()};
  for (const auto& hole : polygon.inners()) rings.push_back(&hole);
  Box box = bg::return_envelope<Box>(polygon.outer());
  const double res = spec_.resolution_m;
  const int y_lo = std::max(0, static_cast<int>(std::floor((box.min_corner().y() - spec_.origin_m.y) / res - 0.5)));
  const int y_hi = std::min(spec_.height - 1, static_cast<int>(std::ceil((box.max_corner().y() - spec_.origin_m.y) / res)));
  std::vector<double> xs;
  for (int iy = y_lo; iy <= y_hi; ++iy) {
    const double y = spec_.origin_m.y + (iy + 0.5) * res;
    xs.clear();
    for (const auto* ring : rings) {
      for (std::size_t i = 0; i + 1 < ring->size(); ++i) {
        const Point& a = (*ring)[i];
        const Point& b = (*ring)[i + 1];
        // Half-open rule so that a vertex on the scanline counts once.
        if ((a.y() <= y) == (b.y() <= y)) continue;
        xs.push_back(a.x() + (y - a.y()) * (b.x() - a.x()) / (b.y() - a.y()));
      }
    }
    std::sort(xs.begin(), xs.end());
    for (std::size_t k = 0; k + 1 < xs.size(); k += 2) {
      // Cells whose centre x lies in [xs[k], xs[k+1]).
      const int x_lo = std::max(0, static_cast<int>(std::ceil((xs[k] - spec_.origin_m.x) / res - 0.5)));
      const int x_hi = std::min(spec_.width - 1, static_cast<int>(std::ceil((xs[k + 1] - spec_.origin_m.x) / res - 0.5)) - 1);
      for (int ix = x_lo; ix <= x_hi; ++ix) cells_[spec_.index(ix, iy)] = occupied ? 1 : 0;
    }
  }
}

OccupancyGrid rasterize(const Field& field, const RasterOptions& o) {
  if (!(o.resolution_m > 0.0) || !(o.padding_m >= 0.0)) throw_bad_input("grid resolution must be > 0 and padding >= 0");
  const Box box = bg::return_envelope<Box>(field.boundary);
  GridSpec spec;
  spec.resolution_m = o.resolution_m;
  spec.origin_m = {box.min_corner().x() - o.padding_m, box.min_corner().y() - o.padding_m};
  const double w = (box.max_corner().x() - box.min_corner().x() + 2.0 * o.padding_m) / o.resolution_m;
  const double h = (box.max_corner().y() - box.min_corner().y() + 2.0 * o.padding_m) / o.resolution_m;
  if (!(w * h <= 1e8)) {
    throw_bad_input("a " + fixed(w, 0) + " x " + fixed(h, 0) + " cell grid is too large; use a coarser resolution than " +
                    fixed(o.resolution_m, 3) + " m");
  }
  if (!(w <= kMaxGridSide && h <= kMaxGridSide)) {
    throw_bad_input("a " + fixed(w, 0) + " x " + fixed(h, 0) + " cell grid is too large (at most " + std::to_string(kMaxGridSide) +
                    " cells a side); use a coarser resolution than " + fixed(o.resolution_m, 3) + " m");
  }
  spec.width = std::max(1, static_cast<int>(std::ceil(w)));
  spec.height = std::max(1, static_cast<int>(std::ceil(h)));
  OccupancyGrid grid(spec, true);
  grid.fill(field.boundary, false);
  for (const Obstacle& ob : field.obstacles) grid.fill(ob.shape, true);
  for (const NoGoZone& z : field.no_go) grid.fill(z.shape, true);
  if (o.rows_block) {
    for (const Row& r : field.rows) {
      for (const Polygon& p : canopy(r)) grid.fill(p, true);
    }
  }
  return grid;
}

DistanceField::DistanceField(const OccupancyGrid& grid) : spec_(grid.spec()), values_(spec_.size()) {
  if (spec_.width > kMaxGridSide || spec_.height > kMaxGridSide) {
    throw_bad_input("a distance field is limited to " + std::to_string(kMaxGridSide) + " cells a side");
  }
  // The two transforms are independent: the second runs on another thread.
  auto to_free_future = std::async(std::launch::async, [&] { return squared_edt(spec_, grid.cells(), 0); });
  const auto to_occupied = squared_edt(spec_, grid.cells(), 1);
  const auto to_free = to_free_future.get();
  const double res = spec_.resolution_m;
  // A grid with no free cell (or no occupied one) has no finite distance:
  // cap it at the grid's diagonal.
  const double cap = res * std::hypot(spec_.width, spec_.height);
  for (std::size_t i = 0; i < values_.size(); ++i) {
    const bool occupied = grid.cells()[i] != 0;
    const std::int32_t d2 = occupied ? to_free[i] : to_occupied[i];
    const double d = d2 >= kFar ? cap : res * std::sqrt(static_cast<double>(d2));
    values_[i] = occupied ? -d : d;
  }
}

double DistanceField::at(int ix, int iy) const noexcept {
  ix = std::clamp(ix, 0, spec_.width - 1);
  iy = std::clamp(iy, 0, spec_.height - 1);
  return values_[spec_.index(ix, iy)];
}

double DistanceField::bilinear(Vec2 p) const noexcept {
  const double gx = (p.x - spec_.origin_m.x) / spec_.resolution_m - 0.5;
  const double gy = (p.y - spec_.origin_m.y) / spec_.resolution_m - 0.5;
  if (!std::isfinite(gx) || !std::isfinite(gy)) return -INFINITY;
  const double fx = std::floor(gx), fy = std::floor(gy);
  const double tx = gx - fx, ty = gy - fy;
  const int ix = static_cast<int>(std::clamp(fx, -1.0, static_cast<double>(spec_.width)));
  const int iy = static_cast<int>(std::clamp(fy, -1.0, static_cast<double>(spec_.height)));
  const double v00 = at(ix, iy), v10 = at(ix + 1, iy), v01 = at(ix, iy + 1), v11 = at(ix + 1, iy + 1);
  return (1 - ty) * ((1 - tx) * v00 + tx * v10) + ty * ((1 - tx) * v01 + tx * v11);
}

DistanceField::Sample DistanceField::bicubic(Vec2 p) const noexcept {
  // Grid2D indexes (row, col) = (y, x) over [0, height) x [0, width).
  const ceres::Grid2D<double, 1> g(values_.data(), 0, spec_.height, 0, spec_.width);
  const ceres::BiCubicInterpolator<ceres::Grid2D<double, 1>> interpolator(g);
  const double r = (p.y - spec_.origin_m.y) / spec_.resolution_m - 0.5;
  const double c = (p.x - spec_.origin_m.x) / spec_.resolution_m - 0.5;
  if (!std::isfinite(r) || !std::isfinite(c)) return {-INFINITY, {0.0, 0.0}};
  double f = 0, dfdr = 0, dfdc = 0;
  interpolator.Evaluate(r, c, &f, &dfdr, &dfdc);
  return {f, {dfdc / spec_.resolution_m, dfdr / spec_.resolution_m}};
}

}  // namespace rowpilot::maps
