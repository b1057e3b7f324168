#include "rowpilot/maps/low_crop.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <boost/geometry/index/rtree.hpp>
#include <boost/iterator/function_output_iterator.hpp>

namespace rowpilot::maps {
namespace {

namespace bgi = boost::geometry::index;
using Entry = std::pair<Box, std::size_t>;
using Tree = bgi::rtree<Entry, bgi::rstar<16>>;

// A piece of a canopy's spine or edge: everything within half_width_m of it
// is canopy (0 for an outline's edge, whose inside the outline test finds).
struct Segment {
  Vec2 a, b;
  double half_width_m = 0.0;
};

double segment_distance(const Segment& s, Vec2 p) {
  const Vec2 d = s.b - s.a;
  const double len2 = d.dot(d);
  const double t = len2 > 0.0 ? std::clamp((p - s.a).dot(d) / len2, 0.0, 1.0) : 0.0;
  return (p - (s.a + d * t)).norm();
}

Box padded_envelope(Vec2 a, Vec2 b, double pad) {
  return Box{{std::min(a.x, b.x) - pad, std::min(a.y, b.y) - pad}, {std::max(a.x, b.x) + pad, std::max(a.y, b.y) + pad}};
}

}  // namespace

struct LowCrop::Index {
  std::vector<Segment> segments;
  Tree segment_tree;
  std::vector<Polygon> outlines;
  Tree outline_tree;
  std::vector<Box> cells;
  Tree cell_tree;
};

LowCrop::LowCrop(const std::vector<const Row*>& rows, const OctomapProjection* octomap) : index_(std::make_unique<Index>()) {
  Index& ix = *index_;
  std::vector<Entry> segment_entries, outline_entries, cell_entries;
  const auto add_line = [&](const auto& points, double half_width) {
    for (std::size_t k = 0; k + 1 < points.size(); ++k) {
      const Segment s{to_vec(points[k]), to_vec(points[k + 1]), half_width};
      segment_entries.emplace_back(padded_envelope(s.a, s.b, half_width), ix.segments.size());
      ix.segments.push_back(s);
    }
  };
  for (const Row* r : rows) {
    if (r->outline) {
      outline_entries.emplace_back(bg::return_envelope<Box>(*r->outline), ix.outlines.size());
      ix.outlines.push_back(*r->outline);
      add_line(r->outline->outer(), 0.0);
      for (const auto& hole : r->outline->inners()) add_line(hole, 0.0);
    } else {
      add_line(r->line, 0.5 * r->width_m);
    }
    ++shapes_;
  }
  if (octomap != nullptr) {
    // Runs of low cells along x, one box each.
    const GridSpec& g = octomap->spec;
    for (int iy = 0; iy < g.height; ++iy) {
      for (int x0 = 0; x0 < g.width;) {
        if (octomap->low[g.index(x0, iy)] == 0) {
          ++x0;
          continue;
        }
        int x1 = x0;
        while (x1 + 1 < g.width && octomap->low[g.index(x1 + 1, iy)] != 0) ++x1;
        const Box b{{g.origin_m.x + x0 * g.resolution_m, g.origin_m.y + iy * g.resolution_m},
                    {g.origin_m.x + (x1 + 1) * g.resolution_m, g.origin_m.y + (iy + 1) * g.resolution_m}};
        cell_entries.emplace_back(b, ix.cells.size());
        ix.cells.push_back(b);
        ++shapes_;
        x0 = x1 + 1;
      }
    }
  }
  // The packing constructors build the same trees from the same input.
  ix.segment_tree = Tree(segment_entries);
  ix.outline_tree = Tree(outline_entries);
  ix.cell_tree = Tree(cell_entries);
}

LowCrop::~LowCrop() = default;

double LowCrop::distance_m(Vec2 p, double reach_m) const {
  const Index& ix = *index_;
  const Box query{{p.x - reach_m, p.y - reach_m}, {p.x + reach_m, p.y + reach_m}};
  double best = reach_m;
  double edge = reach_m;  // nearest outline edge, for a point inside an outline
  ix.segment_tree.query(bgi::intersects(query), boost::make_function_output_iterator([&](const Entry& e) {
                          const Segment& s = ix.segments[e.second];
                          const double d = segment_distance(s, p);
                          best = std::min(best, d - s.half_width_m);
                          if (s.half_width_m == 0.0) edge = std::min(edge, d);
                        }));
  const Point pt = to_point(p);
  bool inside_outline = false;
  ix.outline_tree.query(bgi::contains(pt), boost::make_function_output_iterator([&](const Entry& e) {
                          inside_outline = inside_outline || bg::within(pt, ix.outlines[e.second]);
                        }));
  if (inside_outline) best = std::min(best, -edge);
  ix.cell_tree.query(bgi::intersects(query), boost::make_function_output_iterator([&](const Entry& e) {
                       const Box& b = ix.cells[e.second];
                       const double dx = std::max({b.min_corner().x() - p.x, 0.0, p.x - b.max_corner().x()});
                       const double dy = std::max({b.min_corner().y() - p.y, 0.0, p.y - b.max_corner().y()});
                       if (dx > 0.0 || dy > 0.0) {
                         best = std::min(best, std::hypot(dx, dy));
                       } else {
                         best = std::min(best, -std::min({p.x - b.min_corner().x(), b.max_corner().x() - p.x, p.y - b.min_corner().y(),
                                                          b.max_corner().y() - p.y}));
                       }
                     }));
  return best;
}

}  // namespace rowpilot::maps
