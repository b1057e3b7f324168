#pragma once
// Collision checking of the vehicle's footprint on a signed distance field.
// The footprint rectangle is covered by a grid of circles; a pose is free
// when every circle's centre is at least its radius (plus the margin) from
// the nearest occupied cell. The cover over-approximates the
// rectangle, so a free pose is free for the true footprint too, within the
// distance field's one-cell accuracy (added to the margin).

#include <functional>
#include <vector>

#include "rowpilot/core/geometry.hpp"
#include "rowpilot/maps/grid.hpp"
#include "rowpilot/planner/motion_model.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::planner {

class FootprintChecker {
 public:
  // `distance` must outlive the checker.
  FootprintChecker(const maps::DistanceField& distance, const Geometry& geometry, double margin_m);

  // Smallest clearance of the footprint at `pose`: >= 0 free, < 0 by how much it overlaps.
  [[nodiscard]] double clearance(const Pose2& pose) const noexcept;
  [[nodiscard]] bool free(const Pose2& pose) const noexcept { return clearance(pose) >= 0.0; }

  // The four corners of the footprint at a pose (fl, fr, rr, rl).
  [[nodiscard]] std::array<Vec2, 4> corners(const Pose2& pose) const noexcept;

  struct Sweep {
    bool free = true;
    double min_clearance_m = 0.0;
    Pose2 worst{};  // where the clearance is smallest
  };
  // Checks the poses along a maneuver no further apart than `step_m` at any
  // footprint corner (default: half a grid cell).
  [[nodiscard]] Sweep sweep(const Pose2& start, const Maneuver& maneuver, double step_m = 0.0) const;

  [[nodiscard]] const maps::DistanceField& distance_field() const noexcept { return distance_; }
  [[nodiscard]] double half_diagonal_m() const noexcept { return half_diagonal_; }
  // The margin every clearance keeps, the distance field's cell included.
  [[nodiscard]] double margin_m() const noexcept { return margin_; }
  // The covering circles: centres in the body frame, and their common radius.
  [[nodiscard]] const std::vector<Vec2>& circle_centres() const noexcept { return centres_; }
  [[nodiscard]] double circle_radius_m() const noexcept { return radius_; }

 private:
  const maps::DistanceField& distance_;
  std::vector<Vec2> centres_;  // circle centres in the body frame
  double radius_;
  double margin_;
  double half_length_, half_width_, half_diagonal_;
};

// Calls `visit` at poses along a maneuver no further apart than step_m at
// any point within `reach_m` of the body origin (pivots are sampled by angle).
void for_each_pose(const Pose2& start, const Maneuver& maneuver, double step_m, double reach_m,
                   const std::function<void(const Pose2&, std::size_t primitive)>& visit);

}  // namespace rowpilot::planner
