#include "rowpilot/planner/footprint.hpp"

#include <algorithm>
#include <cmath>

namespace rowpilot::planner {

FootprintChecker::FootprintChecker(const maps::DistanceField& distance, const Geometry& g, double margin_m)
    : distance_(distance),
      margin_(margin_m + distance.spec().resolution_m),
      half_length_(0.5 * g.footprint_length_m),
      half_width_(0.5 * g.footprint_width_m),
      half_diagonal_(std::hypot(half_length_, half_width_)) {
  // n circles, each covering a slice of length L/n: radius sqrt((L/2n)^2 + (W/2)^2).
  const int n = std::max(2, static_cast<int>(std::ceil(1.5 * g.footprint_length_m / g.footprint_width_m)));
  const double slice = g.footprint_length_m / n;
  radius_ = std::hypot(0.5 * slice, half_width_);
  for (int i = 0; i < n; ++i) offsets_x_.push_back(-half_length_ + (i + 0.5) * slice);
}

double FootprintChecker::clearance(const Pose2& pose) const noexcept {
  const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
  double worst = 1e300;
  for (const double dx : offsets_x_) {
    const Vec2 centre{pose.x_m + c * dx, pose.y_m + s * dx};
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
