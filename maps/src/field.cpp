#include "rowpilot/maps/field.hpp"

#include <algorithm>
#include <cmath>

#include "rowpilot/core/error.hpp"

namespace rowpilot::maps {
namespace {

template <typename Range>
bool all_finite(const Range& points) {
  return std::all_of(points.begin(), points.end(), [](const Point& p) { return std::isfinite(p.x()) && std::isfinite(p.y()); });
}

void check_polygon(const Polygon& poly, const std::string& what) {
  if (!all_finite(poly.outer())) throw_bad_input(what + ": a coordinate is not finite");
  if (poly.outer().size() < 4) throw_bad_input(what + ": needs at least three distinct vertices");
  // The GeoJSON loader's test too, so that every loader refuses what a
  // written field would be refused for when read back.
  if (bg::intersects(poly)) throw_bad_input(what + ": the polygon crosses itself");
  std::string reason;
  if (!bg::is_valid(poly, reason)) throw_bad_input(what + ": invalid polygon: " + reason);
}

}  // namespace

MultiPolygon canopy(const Row& row) {
  if (row.outline) return MultiPolygon{*row.outline};
  if (row.width_m <= 0.0 || row.line.empty()) return {};
  // Simplified to 1 mm first (buffers cost per vertex), and that 1 mm added.
  constexpr double kSimplifyM = 0.001;
  Polyline line;
  bg::simplify(row.line, line, kSimplifyM);
  if (line.size() < 2) line = row.line;
  return disc_band(line, 0.5 * row.width_m + kSimplifyM);
}

bool is_anchor(const Obstacle& o) noexcept { return o.kind == "anchor post" || o.kind == "anchor wire"; }

std::string describe(const Obstacle& o) {
  const std::string kind = o.kind.empty() ? "obstacle" : o.kind;
  if (o.row.empty()) return kind + " '" + o.id + "'";
  return kind + " of row '" + o.row + "' ('" + o.id + "')";
}

double canopy_distance_m(const Row& row, Vec2 p) {
  if (row.outline) {
    const double d = static_cast<double>(bg::distance(to_point(p), *row.outline));
    if (d > 0.0) return d;
    double inside = INFINITY;
    const auto ring_distance = [&](const auto& ring) {
      Polyline l(ring.begin(), ring.end());
      inside = std::min(inside, static_cast<double>(bg::distance(to_point(p), l)));
    };
    ring_distance(row.outline->outer());
    for (const auto& hole : row.outline->inners()) ring_distance(hole);
    return -inside;
  }
  return static_cast<double>(bg::distance(to_point(p), row.line)) - 0.5 * row.width_m;
}

void validate(const Field& field) {
  check_polygon(field.boundary, "boundary");
  for (const Obstacle& o : field.obstacles) check_polygon(o.shape, "obstacle '" + o.id + "'");
  for (const NoGoZone& z : field.no_go) check_polygon(z.shape, "no_go zone '" + z.id + "'");

  std::vector<Box> boxes;
  boxes.reserve(field.rows.size());
  for (const Row& r : field.rows) {
    const std::string what = "row '" + r.id + "'";
    if (r.line.size() < 2) throw_bad_input(what + ": needs at least two points");
    if (!all_finite(r.line)) throw_bad_input(what + ": a coordinate is not finite");
    if (!bg::intersects(r.line, field.boundary)) throw_bad_input(what + ": lies entirely outside the boundary");
    if (r.outline) check_polygon(*r.outline, what + ": canopy outline");
    boxes.push_back(bg::return_envelope<Box>(r.line));
  }
  // Rows may not cross or touch: sweep over the boxes sorted by min x.
  std::vector<std::size_t> order(field.rows.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return boxes[a].min_corner().x() < boxes[b].min_corner().x(); });
  for (std::size_t a = 0; a < order.size(); ++a) {
    const Box& ba = boxes[order[a]];
    for (std::size_t b = a + 1; b < order.size(); ++b) {
      const Box& bb = boxes[order[b]];
      if (bb.min_corner().x() > ba.max_corner().x()) break;
      if (!bg::intersects(ba, bb)) continue;
      if (bg::intersects(field.rows[order[a]].line, field.rows[order[b]].line)) {
        throw_bad_input("rows '" + field.rows[order[a]].id + "' and '" + field.rows[order[b]].id + "' overlap");
      }
    }
  }
}

}  // namespace rowpilot::maps
