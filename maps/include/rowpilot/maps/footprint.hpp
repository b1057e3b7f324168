#pragma once
// The vehicle's footprint against a field's signed distance field: the one
// collision model that lane derivation (lanes.hpp), the planner's transitions
// and the smoother share, so that a lane the layout lists is a lane the
// planner can drive.
//
// The footprint is the profile's body rectangle (footprint_length_m along the
// body x axis, footprint_width_m across), centred on the body origin: the
// point a trajectory sample's x, y gives, midway between the axles. It is
// covered by a grid of circles; a pose is free when every circle's centre is
// at least its radius plus the margin from the nearest occupied cell. The
// cover over-approximates the rectangle, so a free pose is free for the true
// footprint too, within the distance field's accuracy (0.71 of a cell, added
// to the margin: the field holds distances to occupied cell centres).

#include <array>
#include <memory>
#include <vector>

#include "rowpilot/core/geometry.hpp"
#include "rowpilot/maps/grid.hpp"
#include "rowpilot/maps/low_crop.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::maps {

// The circles that cover the footprint rectangle: a grid of nx x ny, each
// circumscribing one cell of the rectangle (body frame).
struct FootprintCover {
  std::vector<Vec2> centres;
  double radius_m = 0.0;
  double side_overhang_m = 0.0;  // how far the cover reaches beyond the rectangle's sides
  double end_overhang_m = 0.0;   // and beyond its front and back

  [[nodiscard]] static FootprintCover of(const Geometry& geometry);
};

// Lateral room the footprint needs from its centre line to anything it must
// not touch, for the checker to accept it: half its width, the cover's
// overhang, the margin and the distance field's accuracy (0.71 of a cell).
[[nodiscard]] double lateral_reach_m(const Geometry& geometry, double margin_m, double resolution_m);

class FootprintChecker {
 public:
  // `distance` must outlive the checker. Without `low_crop` (or with an
  // empty one) only the body is checked.
  FootprintChecker(const DistanceField& distance, const Geometry& geometry, double margin_m, std::shared_ptr<const LowCrop> low_crop = {});
  // A temporary distance field would dangle: refused at compile time.
  FootprintChecker(DistanceField&& distance, const Geometry& geometry, double margin_m,
                   std::shared_ptr<const LowCrop> low_crop = {}) = delete;

  // Smallest clearance of the footprint at `pose`: >= 0 free, < 0 by how
  // much it overlaps. The body's and, over low crop, the wheels' (which is
  // exact only up to 1 m: a wheel's clearance reads at most about 1 m).
  [[nodiscard]] double clearance(const Pose2& pose) const noexcept;
  // The wheels' clearance from low crop alone (about 1 m where there is none).
  [[nodiscard]] double wheel_clearance(const Pose2& pose) const noexcept;
  [[nodiscard]] bool free(const Pose2& pose) const noexcept { return clearance(pose) >= 0.0; }

  // The four corners of the footprint at a pose (fl, fr, rr, rl).
  [[nodiscard]] std::array<Vec2, 4> corners(const Pose2& pose) const noexcept;

  [[nodiscard]] const DistanceField& distance_field() const noexcept { return distance_; }
  [[nodiscard]] double half_length_m() const noexcept { return half_length_; }
  [[nodiscard]] double half_width_m() const noexcept { return half_width_; }
  [[nodiscard]] double half_diagonal_m() const noexcept { return half_diagonal_; }
  // The margin every clearance keeps, the distance field's cell included.
  [[nodiscard]] double margin_m() const noexcept { return margin_; }
  // How far the circle cover reaches beyond the rectangle's sides and ends.
  [[nodiscard]] double side_overhang_m() const noexcept { return cover_.side_overhang_m; }
  [[nodiscard]] double end_overhang_m() const noexcept { return cover_.end_overhang_m; }
  // The covering circles: centres in the body frame, and their common radius.
  [[nodiscard]] const std::vector<Vec2>& circle_centres() const noexcept { return cover_.centres; }
  [[nodiscard]] double circle_radius_m() const noexcept { return cover_.radius_m; }
  // The low crop the wheels keep clear of; null when there is none.
  [[nodiscard]] const std::shared_ptr<const LowCrop>& low_crop() const noexcept { return low_; }
  // Radius of the disc a wheel sweeps as it steers.
  [[nodiscard]] double wheel_disc_radius_m() const noexcept { return wheel_radius_; }

 private:
  const DistanceField& distance_;
  FootprintCover cover_;
  double margin_ = 0.0;
  double half_length_, half_width_, half_diagonal_;
  std::shared_ptr<const LowCrop> low_;
  double low_margin_ = 0.0;  // the margin alone: low crop is checked exactly
  std::array<Vec2, 4> wheels_{};
  double wheel_radius_ = 0.0;
};

}  // namespace rowpilot::maps
