#include "rowpilot/maps/live_obstacles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <boost/geometry/geometries/segment.hpp>

#include "rowpilot/core/format.hpp"

namespace rowpilot::maps {

namespace {

constexpr std::size_t kMaxIdLength = 64;
constexpr std::size_t kMaxVertices = 64;
constexpr double kMaxRadiusM = 50.0;
constexpr double kMaxLifetimeS = 86400.0;
constexpr double kMaxHeightM = 100.0;
constexpr int kDiscSides = 32;

bool id_char(char c) noexcept {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_' || c == '.' || c == ':';
}

constexpr double kMaxCoordinateM = 1e6;

// Finite, and within 1000 km of the field frame's origin (beyond, the geometry's arithmetic loses its metres).
bool usable(Vec2 v) noexcept { return std::abs(v.x) <= kMaxCoordinateM && std::abs(v.y) <= kMaxCoordinateM; }

std::string point_text(Vec2 v) { return "(" + fixed(v.x, 2) + ", " + fixed(v.y, 2) + ")"; }

// The shape of a valid place report.
LiveObstacle shape_of(const ObstacleReport& r) {
  LiveObstacle o;
  o.id = r.id;
  o.height_m = r.height_m;
  if (r.centre) {
    o.shape = circle(*r.centre, r.radius_m, kDiscSides);
    o.centre = *r.centre;
    o.radius_m = r.radius_m / std::cos(kPi / kDiscSides);  // the polygon's corners
    return o;
  }
  for (const Vec2& v : r.vertices) o.shape.outer().push_back(to_point(v));
  bg::correct(o.shape);  // either winding, closed
  Vec2 c;
  for (const Vec2& v : r.vertices) c = c + v * (1.0 / static_cast<double>(r.vertices.size()));
  o.centre = c;
  for (const Vec2& v : r.vertices) o.radius_m = std::max(o.radius_m, (v - c).norm());
  return o;
}

// Whether two edges of the ring that do not share a vertex meet.
bool crosses_itself(const std::vector<Vec2>& v) {
  using Segment = bg::model::segment<Point>;
  const std::size_t n = v.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Segment a{to_point(v[i]), to_point(v[(i + 1) % n])};
    for (std::size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // they share vertex 0
      if (bg::intersects(a, Segment{to_point(v[j]), to_point(v[(j + 1) % n])})) return true;
    }
  }
  return false;
}

Polygon rectangle(const Pose2& pose, double half_length_m, double half_width_m) {
  const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
  Polygon p;
  for (const auto& [bx, by] : {std::pair{half_length_m, half_width_m},
                               {-half_length_m, half_width_m},
                               {-half_length_m, -half_width_m},
                               {half_length_m, -half_width_m},
                               {half_length_m, half_width_m}}) {
    p.outer().emplace_back(pose.x_m + c * bx - s * by, pose.y_m + s * bx + c * by);
  }
  return p;
}

}  // namespace

ObstacleReport disc_obstacle(std::string id, Vec2 centre, double radius_m, double lifetime_s, double height_m) {
  ObstacleReport r;
  r.id = std::move(id);
  r.centre = centre;
  r.radius_m = radius_m;
  r.lifetime_s = lifetime_s;
  r.height_m = height_m;
  return r;
}

ObstacleReport polygon_obstacle(std::string id, std::vector<Vec2> vertices, double lifetime_s, double height_m) {
  ObstacleReport r;
  r.id = std::move(id);
  r.vertices = std::move(vertices);
  r.lifetime_s = lifetime_s;
  r.height_m = height_m;
  return r;
}

ObstacleReport clear_obstacle(std::string id) {
  ObstacleReport r;
  r.action = ObstacleAction::clear;
  r.id = std::move(id);
  return r;
}

ObstacleReport clear_all_obstacles() {
  ObstacleReport r;
  r.action = ObstacleAction::clear_all;
  return r;
}

std::string describe(const ObstacleReport& r) {
  switch (r.action) {
    case ObstacleAction::clear:
      return "clear '" + r.id + "'";
    case ObstacleAction::clear_all:
      return "clear all";
    case ObstacleAction::place:
      break;
  }
  std::string text = r.centre ? "disc '" + r.id + "' at " + point_text(*r.centre) + " r " + fixed(r.radius_m, 2) + " m"
                              : "polygon '" + r.id + "' of " + std::to_string(r.vertices.size()) + " vertices" +
                                    (r.vertices.empty() ? "" : " from " + point_text(r.vertices.front()));
  if (r.lifetime_s > 0.0) text += " for " + fixed(r.lifetime_s, 1) + " s";
  if (r.height_m > 0.0) text += ", " + fixed(r.height_m, 2) + " m high";
  return text;
}

std::optional<std::string> why_invalid(const ObstacleReport& r) {
  if (r.action == ObstacleAction::clear_all) return std::nullopt;
  if (r.id.empty() || r.id.size() > kMaxIdLength || !std::all_of(r.id.begin(), r.id.end(), id_char)) {
    return "an obstacle id is 1 to 64 letters, digits or -_.: (got '" + r.id.substr(0, kMaxIdLength) + "')";
  }
  if (r.action == ObstacleAction::clear) return std::nullopt;
  const std::string who = "obstacle '" + r.id + "': ";
  if (!(r.lifetime_s >= 0.0 && r.lifetime_s <= kMaxLifetimeS)) return who + "the lifetime must be in [0, 86400] s (0: until cleared)";
  if (!(r.height_m >= 0.0 && r.height_m <= kMaxHeightM)) return who + "the height must be in [0, 100] m (0: unknown)";
  if (r.centre) {
    if (!r.vertices.empty()) return who + "a disc or a polygon, not both";
    if (!usable(*r.centre)) return who + "the centre is not finite, or beyond 1e6 m of the field's origin";
    if (!(r.radius_m > 0.0 && r.radius_m <= kMaxRadiusM)) return who + "the radius must be in (0, 50] m";
    return std::nullopt;
  }
  if (r.vertices.size() < 3 || r.vertices.size() > kMaxVertices) return who + "a polygon has 3 to 64 vertices";
  if (!std::all_of(r.vertices.begin(), r.vertices.end(), usable))
    return who + "a vertex is not finite, or beyond 1e6 m of the field's origin";
  const LiveObstacle o = shape_of(r);
  if (crosses_itself(r.vertices)) return who + "the polygon crosses itself";
  if (!(bg::area(o.shape) > 1e-9) || !bg::is_valid(o.shape)) return who + "the polygon has no area";
  return std::nullopt;
}

std::optional<std::string> ObstacleSet::apply(const ObstacleReport& r, double now_s) {
  if (auto why = why_invalid(r)) return why;
  if (r.action == ObstacleAction::clear_all) {
    if (!obstacles_.empty()) obstacles_.clear(), ++version_;
    return std::nullopt;
  }
  const auto same = std::find_if(obstacles_.begin(), obstacles_.end(), [&](const LiveObstacle& o) { return o.id == r.id; });
  if (r.action == ObstacleAction::clear) {
    if (same != obstacles_.end()) obstacles_.erase(same), ++version_;
    return std::nullopt;
  }
  LiveObstacle o = shape_of(r);
  if (boundary_ && !bg::intersects(o.shape, *boundary_)) {
    return "obstacle '" + r.id + "' lies outside the field's boundary (" + describe(r) + ")";
  }
  if (r.lifetime_s > 0.0) o.expires_s = now_s + r.lifetime_s;
  if (same != obstacles_.end()) {
    *same = std::move(o);
  } else {
    obstacles_.push_back(std::move(o));
  }
  ++version_;
  return std::nullopt;
}

std::vector<std::string> ObstacleSet::expire(double now_s) {
  std::vector<std::string> gone;
  std::erase_if(obstacles_, [&](const LiveObstacle& o) {
    if (!o.expires_s || *o.expires_s > now_s) return false;
    gone.push_back(o.id);
    return true;
  });
  if (!gone.empty()) ++version_;
  return gone;
}

double obstacle_clearance(const LiveObstacle& o, const Geometry& g, const Pose2& pose) {
  const bool low = o.height_m > 0.0 && o.height_m < g.ground_clearance_m;
  if (!low) return bg::distance(rectangle(pose, 0.5 * g.footprint_length_m, 0.5 * g.footprint_width_m), o.shape);
  const double wheel_r = std::hypot(g.wheel_radius_m, 0.5 * g.wheel_width_m);
  const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
  double clearance = std::numeric_limits<double>::infinity();
  for (Wheel w : kWheels) {
    const Vec2 b = g.wheel_position(w);
    const Point at{pose.x_m + c * b.x - s * b.y, pose.y_m + s * b.x + c * b.y};
    clearance = std::min(clearance, bg::distance(at, o.shape) - wheel_r);
  }
  return std::max(clearance, 0.0);
}

}  // namespace rowpilot::maps
