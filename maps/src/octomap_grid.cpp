#include "rowpilot/maps/octomap_grid.hpp"

#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <sstream>

#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot::maps {
namespace {

std::unique_ptr<octomap::OcTree> read_tree(const std::filesystem::path& path) {
  const std::string where = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorKind::bad_input, where + ": cannot open OctoMap file");
  std::string first_line;
  std::getline(in, first_line);
  in.seekg(0);
  std::unique_ptr<octomap::OcTree> tree;
  if (first_line.rfind("# Octomap OcTree binary file", 0) == 0) {
    tree = std::make_unique<octomap::OcTree>(0.1);
    if (!tree->readBinary(in) || in.bad()) throw Error(ErrorKind::bad_input, where + ": not a readable OctoMap binary (.bt) file");
  } else if (first_line.rfind("# Octomap OcTree file", 0) == 0) {
    std::unique_ptr<octomap::AbstractOcTree> abstract(octomap::AbstractOcTree::read(in));
    auto* occupancy = dynamic_cast<octomap::OcTree*>(abstract.get());
    if (occupancy == nullptr) throw Error(ErrorKind::bad_input, where + ": not a readable OcTree (.ot) file");
    abstract.release();
    tree.reset(occupancy);
  } else {
    throw Error(ErrorKind::bad_input, where + ": not an OctoMap file (no '# Octomap OcTree' header)");
  }
  // readBinary accepts a truncated body; a stream that ran dry is the sign.
  if (in.eof() && in.fail()) throw Error(ErrorKind::bad_input, where + ": the OctoMap file is truncated");
  if (tree->size() == 0) throw Error(ErrorKind::bad_input, where + ": the octree is empty");
  return tree;
}

}  // namespace

OctomapProjection project_octomap(const std::filesystem::path& path, double clearance, double resolution, std::optional<double> ground_z) {
  if (!(resolution > 0.0) || !(clearance >= 0.0)) throw_bad_input("octomap projection: resolution must be > 0, clearance >= 0");
  const auto tree = read_tree(path);
  OctomapProjection out;
  out.octree_resolution_m = tree->getResolution();

  double min_x = INFINITY, min_y = INFINITY, max_x = -INFINITY, max_y = -INFINITY, min_z = INFINITY;
  for (auto it = tree->begin_leafs(); it != tree->end_leafs(); ++it) {
    if (!tree->isNodeOccupied(*it)) continue;
    const double h = 0.5 * it.getSize();
    min_x = std::min(min_x, it.getX() - h);
    max_x = std::max(max_x, it.getX() + h);
    min_y = std::min(min_y, it.getY() - h);
    max_y = std::max(max_y, it.getY() + h);
    min_z = std::min(min_z, it.getZ() - h);
    ++out.occupied_leaves;
  }
  if (out.occupied_leaves == 0) throw Error(ErrorKind::bad_input, path.string() + ": the octree has no occupied voxel");
  out.ground_z_m = ground_z.value_or(min_z);
  out.extent = Box{{min_x, min_y}, {max_x, max_y}};
  const double cells = (max_x - min_x) / resolution * ((max_y - min_y) / resolution);
  if (!(cells <= 1e8)) throw_bad_input(path.string() + ": the projection would need more than 100 million cells");
  out.spec.origin_m = {min_x, min_y};
  out.spec.resolution_m = resolution;
  out.spec.width = std::max(1, static_cast<int>(std::ceil((max_x - min_x) / resolution)));
  out.spec.height = std::max(1, static_cast<int>(std::ceil((max_y - min_y) / resolution)));
  out.tall.assign(out.spec.size(), 0);
  out.low.assign(out.spec.size(), 0);

  const double ground_band = out.octree_resolution_m;
  for (auto it = tree->begin_leafs(); it != tree->end_leafs(); ++it) {
    if (!tree->isNodeOccupied(*it)) continue;
    const double h = 0.5 * it.getSize();
    const double top = it.getZ() + h - out.ground_z_m;
    if (top <= ground_band + 1e-9) continue;  // the ground itself
    const bool tall = top > clearance + 1e-9;
    // Every cell the voxel's xy square overlaps: a voxel smaller than a cell
    // still blocks it (erring on the safe side).
    const GridSpec& s = out.spec;
    const double eps = 1e-9;
    const int x0 = std::max(0, static_cast<int>(std::floor((it.getX() - h - s.origin_m.x) / resolution + eps)));
    const int x1 = std::min(s.width - 1, static_cast<int>(std::ceil((it.getX() + h - s.origin_m.x) / resolution - eps)) - 1);
    const int y0 = std::max(0, static_cast<int>(std::floor((it.getY() - h - s.origin_m.y) / resolution + eps)));
    const int y1 = std::min(s.height - 1, static_cast<int>(std::ceil((it.getY() + h - s.origin_m.y) / resolution - eps)) - 1);
    for (int iy = y0; iy <= y1; ++iy) {
      for (int ix = x0; ix <= x1; ++ix) (tall ? out.tall : out.low)[s.index(ix, iy)] = 1;
    }
  }
  // Low crop only where nothing taller stands.
  for (std::size_t i = 0; i < out.low.size(); ++i) out.low[i] = out.low[i] != 0 && out.tall[i] == 0 ? 1 : 0;
  return out;
}

void block_tall_cells(OccupancyGrid& grid, const OctomapProjection& p) {
  const GridSpec& g = grid.spec();
  for (int iy = 0; iy < g.height; ++iy) {
    for (int ix = 0; ix < g.width; ++ix) {
      const Vec2 c = g.centre(ix, iy);
      const int px = static_cast<int>(std::floor((c.x - p.spec.origin_m.x) / p.spec.resolution_m));
      const int py = static_cast<int>(std::floor((c.y - p.spec.origin_m.y) / p.spec.resolution_m));
      if (p.spec.contains(px, py) && p.tall[p.spec.index(px, py)] != 0) grid.set(ix, iy, true);
    }
  }
}

}  // namespace rowpilot::maps
