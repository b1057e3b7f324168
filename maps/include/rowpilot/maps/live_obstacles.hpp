#pragma once
// Obstacles that appear while the robot drives (a person, an animal, a fallen
// branch, a parked trailer), as reported from outside the plan: each has an
// id, a shape in the field frame (a disc or a polygon), an optional height
// and a lifetime. The set of those standing now: a report with the same id
// replaces the last, one whose lifetime ends or a "clear" removes it. Reports
// come from the authenticated obstacle datagrams (inputs/obstacle_input.hpp)
// or from a program (pipeline::TrackingSource::report_obstacle, Python's
// track(obstacles=...)); the tracker keeps clear of them
// (tracker/obstacle_guard.hpp).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rowpilot/core/geometry.hpp"
#include "rowpilot/maps/geometry.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::maps {

struct LiveObstacle {
  std::string id;
  Polygon shape;  // a disc is kept as the polygon circumscribing it
  Vec2 centre;    // a circle holding the shape: a quick test before the exact one
  double radius_m = 0.0;
  // 0: unknown, blocking the body. Above 0 and below the profile's ground
  // clearance: the body passes over it and only the wheels must miss it.
  double height_m = 0.0;
  std::optional<double> expires_s;  // when its lifetime ends; none: until cleared
};

enum class ObstacleAction { place, clear, clear_all };

struct ObstacleReport {
  ObstacleAction action = ObstacleAction::place;
  std::string id;              // place and clear
  std::vector<Vec2> vertices;  // place, a polygon: 3 or more, in order, not closed
  std::optional<Vec2> centre;  // place, a disc: its centre and radius
  double radius_m = 0.0;
  double lifetime_s = 0.0;  // 0: until cleared
  double height_m = 0.0;    // 0: unknown
};

// The reports a program builds.
[[nodiscard]] ObstacleReport disc_obstacle(std::string id, Vec2 centre, double radius_m, double lifetime_s = 0.0, double height_m = 0.0);
[[nodiscard]] ObstacleReport polygon_obstacle(std::string id, std::vector<Vec2> vertices, double lifetime_s = 0.0, double height_m = 0.0);
[[nodiscard]] ObstacleReport clear_obstacle(std::string id);
[[nodiscard]] ObstacleReport clear_all_obstacles();

// "disc 'post' at (12.00, 3.50) r 0.40 m", "clear 'post'", "clear all".
[[nodiscard]] std::string describe(const ObstacleReport& report);

// What a report must be, whatever brought it: an id of 1 to 64 characters
// from letters, digits and "-_.:"; finite coordinates within 1e6 m of the
// field frame's origin; a radius in
// (0, 50] m; a polygon of 3 to 64 vertices that does not cross itself, with
// an area; a lifetime in [0, 86400] s and a height in [0, 100] m. Why it is
// not, or nullopt.
[[nodiscard]] std::optional<std::string> why_invalid(const ObstacleReport& report);

class ObstacleSet {
 public:
  // Without a boundary every valid obstacle is taken; with one, an
  // obstacle that does not meet the field's boundary polygon is refused.
  ObstacleSet() = default;
  explicit ObstacleSet(Polygon boundary) : boundary_(std::move(boundary)) {}
  // The boundary later reports are checked against (nullopt: none).
  void set_boundary(std::optional<Polygon> boundary) { boundary_ = std::move(boundary); }

  // Applies a report received at `now_s` (the same clock as expire()'s):
  // nullopt when applied, else why it was refused (nothing changes). A
  // clear of an id not standing is applied and changes nothing.
  std::optional<std::string> apply(const ObstacleReport& report, double now_s);
  // Removes the obstacles whose lifetime has ended by `now_s`: their ids.
  std::vector<std::string> expire(double now_s);

  [[nodiscard]] const std::vector<LiveObstacle>& obstacles() const noexcept { return obstacles_; }
  [[nodiscard]] bool empty() const noexcept { return obstacles_.empty(); }
  // Changes whenever the set does.
  [[nodiscard]] std::uint64_t version() const noexcept { return version_; }

 private:
  std::optional<Polygon> boundary_;
  std::vector<LiveObstacle> obstacles_;  // in the order first reported
  std::uint64_t version_ = 0;
};

// The footprint's clearance from an obstacle at `pose`: the distance from
// the body rectangle (geometry.footprint_length_m x footprint_width_m,
// centred on the body origin) to the obstacle's shape, or, for an obstacle
// lower than the ground clearance, from the four wheels (each the disc it
// sweeps as it steers, of radius hypot(wheel radius, wheel width / 2),
// around its contact point); 0 when they touch or overlap.
[[nodiscard]] double obstacle_clearance(const LiveObstacle& obstacle, const Geometry& geometry, const Pose2& pose);

}  // namespace rowpilot::maps
