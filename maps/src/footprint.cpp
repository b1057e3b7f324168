#include "rowpilot/maps/footprint.hpp"

#include <algorithm>
#include <cmath>

namespace rowpilot::maps {

FootprintCover FootprintCover::of(const Geometry& g) {
  // A grid of nx x ny circles, each circumscribing one cell of the rectangle:
  // radius sqrt((L/2nx)^2 + (W/2ny)^2). A grid rather than a row of circles
  // keeps the cover tight at the corners: for the prototype's 0.8 x 0.6 m deck
  // (4 x 2) it sticks out 0.08 m ahead and behind and 0.03 m at the sides,
  // where one row of circles would stick out 0.22 m ahead.
  const int ny = 2;
  // Cells a little shorter than wide: 4 along the prototype's deck.
  const int nx = std::max(2, static_cast<int>(std::ceil(g.footprint_length_m / (0.75 * g.footprint_width_m / ny))));
  const double cx = g.footprint_length_m / nx, cy = g.footprint_width_m / ny;
  FootprintCover c;
  c.radius_m = std::hypot(0.5 * cx, 0.5 * cy);
  c.side_overhang_m = c.radius_m - 0.5 * cy;
  c.end_overhang_m = c.radius_m - 0.5 * cx;
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      c.centres.push_back({-0.5 * g.footprint_length_m + (i + 0.5) * cx, -0.5 * g.footprint_width_m + (j + 0.5) * cy});
    }
  }
  return c;
}

double lateral_reach_m(const Geometry& g, double margin_m, double resolution_m) {
  return 0.5 * g.footprint_width_m + FootprintCover::of(g).side_overhang_m + margin_m + 0.71 * resolution_m;
}

FootprintChecker::FootprintChecker(const DistanceField& distance, const Geometry& g, double margin_m,
                                   std::shared_ptr<const LowCrop> low_crop)
    : distance_(distance),
      cover_(FootprintCover::of(g)),
      // The field holds distances to occupied cell centres: the occupied
      // region's edge may be up to half a cell diagonal nearer.
      margin_(margin_m + 0.71 * distance.spec().resolution_m),
      half_length_(0.5 * g.footprint_length_m),
      half_width_(0.5 * g.footprint_width_m),
      half_diagonal_(std::hypot(half_length_, half_width_)),
      low_(low_crop && !low_crop->empty() ? std::move(low_crop) : nullptr),
      low_margin_(margin_m),
      wheels_{g.wheel_position(Wheel::fl), g.wheel_position(Wheel::fr), g.wheel_position(Wheel::rl), g.wheel_position(Wheel::rr)},
      wheel_radius_(std::hypot(g.wheel_radius_m, 0.5 * g.wheel_width_m)) {}

double FootprintChecker::wheel_clearance(const Pose2& pose) const noexcept {
  // Clearances beyond this are not told apart.
  constexpr double kReachM = 1.0;
  const double reach = kReachM + wheel_radius_ + low_margin_;
  if (!low_) return kReachM;
  const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
  double worst = kReachM;
  for (const Vec2& o : wheels_) {
    const Vec2 centre{pose.x_m + c * o.x - s * o.y, pose.y_m + s * o.x + c * o.y};
    worst = std::min(worst, low_->distance_m(centre, reach) - wheel_radius_ - low_margin_);
  }
  return worst;
}

double FootprintChecker::clearance(const Pose2& pose) const noexcept {
  const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
  double worst = 1e300;
  for (const Vec2& o : cover_.centres) {
    const Vec2 centre{pose.x_m + c * o.x - s * o.y, pose.y_m + s * o.x + c * o.y};
    worst = std::min(worst, distance_.bilinear(centre) - cover_.radius_m - margin_);
  }
  // The wheels only where the body is free: a colliding pose needs no more.
  if (low_ && worst >= 0.0) worst = std::min(worst, wheel_clearance(pose));
  return worst;
}

std::array<Vec2, 4> FootprintChecker::corners(const Pose2& p) const noexcept {
  const double c = std::cos(p.yaw_rad), s = std::sin(p.yaw_rad);
  const auto at = [&](double x, double y) { return Vec2{p.x_m + c * x - s * y, p.y_m + s * x + c * y}; };
  return {at(half_length_, half_width_), at(half_length_, -half_width_), at(-half_length_, -half_width_), at(-half_length_, half_width_)};
}

}  // namespace rowpilot::maps
