#include "field_plot.hpp"

#include <algorithm>

namespace rowpilot::cli {

using namespace maps;

std::vector<Vec2> points_of(const Polyline& l) {
  std::vector<Vec2> out;
  for (const Point& p : l) out.push_back(to_vec(p));
  return out;
}

std::vector<std::vector<Vec2>> rings_of(const Polygon& p) {
  std::vector<std::vector<Vec2>> rings;
  std::vector<Vec2> outer;
  for (const Point& q : p.outer()) outer.push_back(to_vec(q));
  rings.push_back(outer);
  for (const auto& hole : p.inners()) {
    std::vector<Vec2> h;
    for (const Point& q : hole) h.push_back(to_vec(q));
    rings.push_back(h);
  }
  return rings;
}

void draw_field(Canvas& c, const Field& field, const FieldLayout* layout) {
  c.polygon(rings_of(field.boundary), {0.93, 0.96, 0.90}, {0.2, 0.3, 0.2}, 2.0);
  if (layout) {
    for (const Polygon& p : layout->headland) c.polygon(rings_of(p), {0.98, 0.90, 0.70, 0.8}, {0.85, 0.65, 0.3}, 0.5);
  }
  for (const NoGoZone& z : field.no_go) c.polygon(rings_of(z.shape), {0.9, 0.5, 0.5, 0.35}, {0.7, 0.1, 0.1}, 1.0);
  for (const Row& r : field.rows) c.polyline(points_of(r.line), {0.1, 0.55, 0.15}, 2.0);
  if (layout) {
    for (const Lane& l : layout->lanes) {
      c.polyline(points_of(l.centre), l.kind == LaneKind::edge ? Colour{0.5, 0.5, 0.9} : Colour{0.2, 0.3, 0.9}, 1.0, true);
    }
  }
  for (const Obstacle& ob : field.obstacles) c.polygon(rings_of(ob.shape), {0.35, 0.35, 0.35}, {0.1, 0.1, 0.1}, 1.0);
  for (const Vec2& e : field.entrances) c.circle(e, 5.0, {0.9, 0.4, 0.0});
}

void draw_driven_paths(const std::string& path, const planner::Trajectory& plan,
                       const std::vector<std::pair<std::string, std::vector<Vec2>>>& driven, const std::string& title) {
  Vec2 lo{1e300, 1e300}, hi{-1e300, -1e300};
  const auto grow = [&](Vec2 p) { lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)}, hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)}; };
  std::vector<Vec2> planned;
  for (const planner::TrajectorySample& s : plan.samples) planned.push_back({s.x_m, s.y_m}), grow(planned.back());
  for (const auto& [name, points] : driven) {
    for (Vec2 p : points) grow(p);
  }
  Canvas c(path, lo - Vec2{1.0, 1.0}, hi + Vec2{1.0, 1.0}, 1000);
  c.polyline(planned, {0.6, 0.6, 0.6}, 4.0);
  const Colour colours[] = {{0.1, 0.35, 0.85}, {0.85, 0.25, 0.2}, {0.1, 0.6, 0.2}};
  std::size_t k = 0;
  for (const auto& [name, points] : driven) {
    const Colour col = colours[k % 3];
    c.polyline(points, col, 1.5);
    c.text_px(40, 40 + 16.0 * static_cast<double>(k), name, 12, col);
    ++k;
  }
  c.text_px(40, 24, title, 13, {0, 0, 0});
  c.decorations();
  c.finish();
}

}  // namespace rowpilot::cli
