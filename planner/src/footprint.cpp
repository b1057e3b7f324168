#include "rowpilot/planner/footprint.hpp"

#include <algorithm>
#include <cmath>

namespace rowpilot::planner {

FootprintChecker::FootprintChecker(const maps::DistanceField& distance, const Geometry& g, double margin_m)
    : distance_(distance),
      // The field holds distances to occupied cell centres: the occupied
      // region's edge may be up to half a cell diagonal nearer.
      margin_(margin_m + 0.71 * distance.spec().resolution_m),
      half_length_(0.5 * g.footprint_length_m),
      half_width_(0.5 * g.footprint_width_m),
      half_diagonal_(std::hypot(half_length_, half_width_)) {
  // A grid of nx x ny circles, each circumscribing one cell of the rectangle:
  // radius sqrt((L/2nx)^2 + (W/2ny)^2). A grid rather than a row of circles
  // keeps the cover tight at the corners: for the prototype's 0.8 x 0.6 m deck
  // (4 x 2) it sticks out 0.08 m ahead and behind and 0.03 m at the sides,
  // where one row of circles would stick out 0.22 m ahead.
  const int ny = 2;
  // Cells a little shorter than wide: 4 along the prototype's deck.
  const int nx = std::max(2, static_cast<int>(std::ceil(g.footprint_length_m / (0.75 * g.footprint_width_m / ny))));
  const double cx = g.footprint_length_m / nx, cy = g.footprint_width_m / ny;
  radius_ = std::hypot(0.5 * cx, 0.5 * cy);
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) centres_.push_back({-half_length_ + (i + 0.5) * cx, -half_width_ + (j + 0.5) * cy});
  }
}

double FootprintChecker::clearance(const Pose2& pose) const noexcept {
  const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
  double worst = 1e300;
  for (const Vec2& o : centres_) {
    const Vec2 centre{pose.x_m + c * o.x - s * o.y, pose.y_m + s * o.x + c * o.y};
    worst = std::min(worst, distance_.bilinear(centre) - radius_ - margin_);
  }
  return worst;
}

std::array<Vec2, 4> FootprintChecker::corners(const Pose2& p) const noexcept {
  const double c = std::cos(p.yaw_rad), s = std::sin(p.yaw_rad);
  const auto at = [&](double x, double y) { return Vec2{p.x_m + c * x - s * y, p.y_m + s * x + c * y}; };
  return {at(half_length_, half_width_), at(half_length_, -half_width_), at(-half_length_, -half_width_),
          at(-half_length_, half_width_)};
}

void for_each_pose(const Pose2& start, const Maneuver& m, double step_m, double reach_m,
                   const std::function<void(const Pose2&, std::size_t)>& visit) {
  Pose2 at = start;
  visit(at, 0);
  for (std::size_t i = 0; i < m.primitives.size(); ++i) {
    const Primitive& p = m.primitives[i];
    // A point at distance r from the origin moves by ds * (1 + r |k|) along an arc, r * dtheta in a pivot.
    double n_steps = 0.0;
    if (p.kind == PrimitiveKind::pivot) {
      n_steps = std::abs(p.turn_rad) * reach_m / step_m;
    } else {
      n_steps = p.length_m * (1.0 + reach_m * std::abs(p.curvature_1pm)) / step_m;
    }
    const int n = std::max(1, static_cast<int>(std::ceil(n_steps)));
    const double total = p.kind == PrimitiveKind::pivot ? 1.0 : p.length_m;
    for (int k = 1; k <= n; ++k) visit(advance(at, p, total * k / n), i);
    at = advance(at, p, total);
  }
}

FootprintChecker::Sweep FootprintChecker::sweep(const Pose2& start, const Maneuver& m, double step_m) const {
  const double step = step_m > 0.0 ? step_m : 0.5 * distance_.spec().resolution_m;
  Sweep s;
  s.min_clearance_m = 1e300;
  for_each_pose(start, m, step, half_diagonal_, [&](const Pose2& p, std::size_t) {
    const double c = clearance(p);
    if (c < s.min_clearance_m) {
      s.min_clearance_m = c;
      s.worst = p;
    }
  });
  s.free = s.min_clearance_m >= 0.0;
  return s;
}

}  // namespace rowpilot::planner
