#pragma once
// Checks of plans against the field itself, written without the planner's
// collision model: the footprint rectangle in exact geometry (Boost.Geometry)
// against the canopies (the plant line widened by half the row width, round
// past the last plant), obstacles, no-go zones and the boundary with its
// holes; coverage of every stretch beside a row where the footprint fits;
// and, for refusals, whether the footprint's inscribed disc could even
// travel from the start to a lane.

#include <gtest/gtest.h>

#include <boost/geometry/index/rtree.hpp>
#include <cmath>
#include <deque>
#include <limits>
#include <optional>
#include <sstream>
#include <vector>

#include "rowpilot/maps/field.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/planner/trajectory.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::test {

namespace bg = boost::geometry;
namespace bgi = boost::geometry::index;

// The field's geometry in an R-tree: every segment of the plant lines (with
// their row's half width), of the boundary's rings and of obstacle, no-go and
// measured canopy rings (half width 0).
class FieldGeometry {
 public:
  using Segment = bg::model::segment<maps::Point>;

  FieldGeometry(const maps::Field& field, bool rows_block) : field_(field) {
    std::vector<std::pair<Segment, double>> items;
    const auto add_line = [&](const auto& points, double half_width) {
      for (std::size_t i = 0; i + 1 < points.size(); ++i) items.push_back({Segment(points[i], points[i + 1]), half_width});
    };
    for (const maps::Row& r : field.rows) {
      // A measured canopy outline is the canopy; otherwise the band of the row's width.
      if (rows_block && r.outline)
        solids_.push_back(*r.outline);
      else if (rows_block)
        add_line(r.line, 0.5 * r.width_m);
      if (rows_block && !r.outline) widest_half_ = std::max(widest_half_, 0.5 * r.width_m);
    }
    add_line(field.boundary.outer(), 0.0);
    for (const auto& hole : field.boundary.inners()) add_line(hole, 0.0);
    for (const maps::Obstacle& o : field.obstacles) solids_.push_back(o.shape);
    for (const maps::NoGoZone& z : field.no_go) solids_.push_back(z.shape);
    for (const maps::Polygon& p : solids_) add_line(p.outer(), 0.0);
    tree_ = Tree(items.begin(), items.end());
    std::vector<std::pair<maps::Box, std::size_t>> boxes;
    for (std::size_t k = 0; k < solids_.size(); ++k) boxes.push_back({bg::return_envelope<maps::Box>(solids_[k]), k});
    solid_boxes_ = SolidTree(boxes.begin(), boxes.end());
  }

  static maps::Polygon rectangle(const Pose2& p, double length_m, double width_m) {
    const double c = std::cos(p.yaw_rad), s = std::sin(p.yaw_rad), hl = 0.5 * length_m, hw = 0.5 * width_m;
    const auto at = [&](double x, double y) { return maps::Point{p.x_m + c * x - s * y, p.y_m + s * x + c * y}; };
    maps::Polygon r;
    r.outer() = {at(hl, hw), at(-hl, hw), at(-hl, -hw), at(hl, -hw), at(hl, hw)};
    bg::correct(r);
    return r;
  }

  // The smallest distance from a shape to anything it must not touch
  // (negative: an overlap by that much, of a canopy or across a ring; -1
  // for a shape whose centre is outside the boundary, in a hole or in an
  // obstacle or no-go zone), capped at `cap`.
  // `centre` lies inside the shape: a shape crossing no ring with its centre
  // inside the boundary and outside every solid is inside the field.
  template <typename Shape>
  double clearance_of(const Shape& shape, Vec2 centre, double cap) const {
    const maps::Point c = maps::to_point(centre);
    if (!bg::covered_by(c, field_.boundary)) return -1.0;
    for (auto it = solid_boxes_.qbegin(bgi::intersects(c)); it != solid_boxes_.qend(); ++it) {
      if (bg::covered_by(c, solids_[it->second])) return -1.0;
    }
    const maps::Box box = bg::return_envelope<maps::Box>(shape);
    const double grow = cap + widest_half_;
    const maps::Box query(maps::Point{box.min_corner().x() - grow, box.min_corner().y() - grow},
                          maps::Point{box.max_corner().x() + grow, box.max_corner().y() + grow});
    double best = cap;
    for (auto it = tree_.qbegin(bgi::intersects(query)); it != tree_.qend(); ++it) {
      const double d = static_cast<double>(bg::distance(shape, it->first));
      if (it->second == 0.0 && d == 0.0)
        best = std::min(best, -crossing_depth(shape));  // crosses a ring
      else
        best = std::min(best, d - it->second);
    }
    return best;
  }
  // How far a shape that crosses a ring reaches beyond it: the furthest of
  // its corners outside the boundary or inside a hole or solid, and of the
  // rings' corners inside it, from the ring they are beyond.
  double crossing_depth(const maps::Point&) const { return 0.0; }
  double crossing_depth(const maps::Polygon& shape) const {
    double depth = 0.0;
    const auto beyond = [&](const maps::Point& p) {
      double d = 0.0;
      if (!bg::covered_by(p, field_.boundary)) d = std::max(d, static_cast<double>(bg::distance(p, field_.boundary)));
      for (const maps::Polygon& solid : solids_) {
        if (bg::within(p, solid))
          d = std::max(d, static_cast<double>(bg::distance(p, maps::Polyline(solid.outer().begin(), solid.outer().end()))));
      }
      return d;
    };
    for (const maps::Point& p : shape.outer()) depth = std::max(depth, beyond(p));
    const maps::Polyline edge(shape.outer().begin(), shape.outer().end());
    const auto poking = [&](const auto& ring) {
      for (const maps::Point& p : ring) {
        if (bg::within(p, shape)) depth = std::max(depth, static_cast<double>(bg::distance(p, edge)));
      }
    };
    poking(field_.boundary.outer());
    for (const auto& hole : field_.boundary.inners()) poking(hole);
    for (const maps::Polygon& solid : solids_) poking(solid.outer());
    return depth;
  }

  double clearance(const maps::Polygon& rect, double cap) const {
    maps::Point c;
    bg::centroid(rect, c);
    return clearance_of(rect, maps::to_vec(c), cap);
  }
  // Room for a disc centred at p: the distance to the nearest thing it must not touch (0 when p is not in the field).
  double point_clearance(Vec2 p, double cap) const { return std::max(0.0, clearance_of(maps::to_point(p), p, cap)); }

 private:
  using Tree = bgi::rtree<std::pair<Segment, double>, bgi::quadratic<16>>;
  using SolidTree = bgi::rtree<std::pair<maps::Box, std::size_t>, bgi::quadratic<16>>;
  const maps::Field& field_;
  Tree tree_;
  std::vector<maps::Polygon> solids_;
  SolidTree solid_boxes_;
  double widest_half_ = 0.0;  // the widest row's half width: how far beyond a shape a plant line may matter
};

// Every sample's footprint rectangle is clear of the field in exact geometry.
inline testing::AssertionResult FootprintClearOfField(const planner::Trajectory& t, const FieldGeometry& field, const Geometry& g,
                                                      double tolerance_m = 1e-3) {
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    const planner::TrajectorySample& s = t.samples[i];
    const double c = field.clearance(FieldGeometry::rectangle(s.pose(), g.footprint_length_m, g.footprint_width_m), 0.5);
    if (c < -tolerance_m) {
      return testing::AssertionFailure() << "sample " << i << " at (" << s.x_m << ", " << s.y_m << ", " << s.heading_rad << " rad), "
                                         << to_string(s.kind) << " lane " << s.lane_id << ": the footprint overlaps by " << -c << " m";
    }
  }
  return testing::AssertionSuccess();
}

// Where each sample's wheel `w` stands.
inline Vec2 wheel_at(const planner::TrajectorySample& s, const Geometry& g, Wheel w) {
  const Vec2 o = g.wheel_position(w);
  const double c = std::cos(s.heading_rad), sn = std::sin(s.heading_rad);
  return {s.x_m + c * o.x - sn * o.y, s.y_m + sn * o.x + c * o.y};
}

// No wheel's contact patch (half the tyre's width round its contact point)
// on any row's canopy, by the canopies themselves.
inline testing::AssertionResult WheelsOffEveryCanopy(const planner::Trajectory& t, const maps::Field& f, const Geometry& g) {
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    for (const Wheel w : kWheels) {
      const Vec2 p = wheel_at(t.samples[i], g, w);
      for (const maps::Row& r : f.rows) {
        const double d = maps::canopy_distance_m(r, p);
        if (d < 0.5 * g.wheel_width_m) {
          return testing::AssertionFailure() << "sample " << i << ": wheel " << static_cast<int>(w) << " at (" << p.x << ", " << p.y
                                             << ") is " << d << " m from row '" << r.id << "''s canopy";
        }
      }
    }
  }
  return testing::AssertionSuccess();
}

// Every stretch beside a row where the footprint fits with room to spare,
// wherever between the row and half a spacing away a lane might run (clear
// by `room_m` both as close to the canopy as it could be and at half a
// spacing, every 0.5 m over 1.5 m either side along the row), is driven: a
// lane sample passes on that side within a metre along, no further out than
// that, or, where something stands within `swerve_window_m` along (a lane
// may swerve round it and ramp back), than `swerve_m` further.
inline testing::AssertionResult CoverableStretchesDriven(const planner::Trajectory& t, const maps::Field& field,
                                                         const FieldGeometry& geometry, const Geometry& g, double spacing_m, double room_m,
                                                         double swerve_m, double swerve_window_m) {
  using Item = std::pair<maps::Point, std::size_t>;
  std::vector<Item> lane_points;
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    if (t.samples[i].kind == planner::SegmentKind::lane) lane_points.push_back({{t.samples[i].x_m, t.samples[i].y_m}, i});
  }
  const bgi::rtree<Item, bgi::quadratic<16>> driven(lane_points.begin(), lane_points.end());
  const auto fits = [&](const maps::Row& r, double s, double side, double offset, double window) {
    const double len = maps::length_m(r.line);
    for (double ds = -window; ds <= window + 1e-9; ds += 0.5) {
      if (s + ds < 0.0 || s + ds > len) continue;
      const maps::PolylineSample p = maps::sample_at(r.line, s + ds);
      const Vec2 q = p.point + Vec2{-p.tangent.y, p.tangent.x} * (side * offset);
      const Pose2 pose{q.x, q.y, std::atan2(p.tangent.y, p.tangent.x)};
      if (geometry.clearance(FieldGeometry::rectangle(pose, g.footprint_length_m, g.footprint_width_m), room_m) < room_m) return false;
    }
    return true;
  };
  for (const maps::Row& r : field.rows) {
    const double len = maps::length_m(r.line);
    const double closest = 0.5 * r.width_m + 0.5 * g.footprint_width_m + room_m, half = 0.5 * spacing_m;
    for (const double side : {1.0, -1.0}) {
      for (double s = 1.5; s + 1.5 <= len; s += 1.0) {
        if (!fits(r, s, side, closest, 1.5) || !fits(r, s, side, half, 1.5)) continue;
        const bool open = fits(r, s, side, closest, swerve_window_m) && fits(r, s, side, half, swerve_window_m);
        const double reach = std::max(closest, half) + 0.1 + (open ? 0.0 : swerve_m);
        const maps::PolylineSample p = maps::sample_at(r.line, s);
        const Vec2 n{-p.tangent.y, p.tangent.x};
        const maps::Box box(maps::Point{p.point.x - reach - 1.0, p.point.y - reach - 1.0},
                            maps::Point{p.point.x + reach + 1.0, p.point.y + reach + 1.0});
        bool found = false;
        for (auto it = driven.qbegin(bgi::intersects(box)); it != driven.qend() && !found; ++it) {
          const Vec2 d = maps::to_vec(it->first) - p.point;
          const double lateral = side * n.dot(d), along = std::abs(p.tangent.dot(d));
          found = lateral > 0.5 * r.width_m && lateral <= reach && along <= 1.0;
        }
        if (!found) {
          return testing::AssertionFailure() << "beside row '" << r.id << "' at " << s << " m (" << p.point.x << ", " << p.point.y << "), "
                                             << (side > 0 ? "left" : "right") << " side, the footprint fits with " << room_m
                                             << " m to spare, but no lane passes within " << reach << " m";
        }
      }
    }
  }
  return testing::AssertionSuccess();
}

// Where the footprint's inscribed disc (radius half its width) can go from
// `from`: a flood fill over a grid of `cell_m` cells whose centres are at
// least the radius, less 0.75 of a cell, from everything (exact distances:
// the grid over-approximates the room, so it never misses a passage). A
// footprint that is free contains that disc, so a lane none of whose centre
// points the fill reaches cannot be reached by any plan.
class DiscReach {
 public:
  // `lenient`: cells count as free down to 0.75 of a cell less room, so that
  // the fill never misses a passage as wide as the disc (for proofs); without
  // it a passage that wide may be missed by the cells' alignment.
  DiscReach(const maps::Field& field, const FieldGeometry& geometry, double radius_m, double cell_m, Vec2 from, bool lenient = true)
      : cell_(cell_m) {
    const maps::Box box = bg::return_envelope<maps::Box>(field.boundary);
    origin_ = maps::to_vec(box.min_corner());
    nx_ = static_cast<int>(std::ceil((box.max_corner().x() - origin_.x) / cell_m));
    ny_ = static_cast<int>(std::ceil((box.max_corner().y() - origin_.y) / cell_m));
    // Cells are tested as the fill reaches them: 0 untested, 1 free, 2 blocked.
    state_.assign(static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_), 0);
    reached_.assign(state_.size(), 0);
    parent_.assign(state_.size(), SIZE_MAX);
    const auto free = [&](int ix, int iy) {
      std::uint8_t& st = state_[index(ix, iy)];
      if (st == 0) st = geometry.point_clearance(centre(ix, iy), radius_m + 1.0) >= radius_m - (lenient ? 0.75 * cell_m : 0.0) ? 1 : 2;
      return st == 1;
    };
    // Seed at the free cells within a cell of `from`.
    std::deque<std::size_t> todo;
    const auto [sx, sy] = cell_of(from);
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = sx + dx, y = sy + dy;
        if (inside(x, y) && free(x, y) && !reached_[index(x, y)]) reached_[index(x, y)] = 1, todo.push_back(index(x, y));
      }
    }
    while (!todo.empty()) {
      const std::size_t c = todo.front();
      todo.pop_front();
      const int cx = static_cast<int>(c % static_cast<std::size_t>(nx_)), cy = static_cast<int>(c / static_cast<std::size_t>(nx_));
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = cx + dx, y = cy + dy;
          if (inside(x, y) && !reached_[index(x, y)] && free(x, y)) {
            reached_[index(x, y)] = 1, parent_[index(x, y)] = c, todo.push_back(index(x, y));
          }
        }
      }
    }
  }
  // The way the fill took to p (every 20th cell), for failure messages.
  [[nodiscard]] std::string way_to(Vec2 p) const {
    const auto [px, py] = cell_of(p);
    std::size_t c = SIZE_MAX;
    for (int dy = -1; dy <= 1 && c == SIZE_MAX; ++dy) {
      for (int dx = -1; dx <= 1 && c == SIZE_MAX; ++dx) {
        if (inside(px + dx, py + dy) && reached_[index(px + dx, py + dy)]) c = index(px + dx, py + dy);
      }
    }
    std::ostringstream o;
    for (int k = 0; c != SIZE_MAX; ++k, c = parent_[c]) {
      if (k % 20 == 0) {
        const Vec2 q = centre(static_cast<int>(c % static_cast<std::size_t>(nx_)), static_cast<int>(c / static_cast<std::size_t>(nx_)));
        o << " (" << q.x << ", " << q.y << ")";
      }
    }
    return o.str();
  }
  // Whether the disc reaches within a cell of p.
  [[nodiscard]] bool reaches(Vec2 p) const {
    const auto [px, py] = cell_of(p);
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (inside(px + dx, py + dy) && reached_[index(px + dx, py + dy)]) return true;
      }
    }
    return false;
  }

 private:
  std::size_t index(int ix, int iy) const {
    return static_cast<std::size_t>(iy) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(ix);
  }
  bool inside(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < nx_ && iy < ny_; }
  Vec2 centre(int ix, int iy) const { return {origin_.x + (ix + 0.5) * cell_, origin_.y + (iy + 0.5) * cell_}; }
  std::pair<int, int> cell_of(Vec2 p) const {
    return {static_cast<int>(std::floor((p.x - origin_.x) / cell_)), static_cast<int>(std::floor((p.y - origin_.y) / cell_))};
  }
  double cell_;
  Vec2 origin_;
  int nx_ = 0, ny_ = 0;
  std::vector<std::uint8_t> state_, reached_;
  std::vector<std::size_t> parent_;
};

}  // namespace rowpilot::test
