#include "rowpilot/planner/sweep.hpp"

#include <algorithm>
#include <cmath>

namespace rowpilot::planner {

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

Sweep sweep(const FootprintChecker& checker, const Pose2& start, const Maneuver& m, double step_m) {
  const double step = step_m > 0.0 ? step_m : 0.5 * checker.distance_field().spec().resolution_m;
  Sweep s;
  s.min_clearance_m = 1e300;
  for_each_pose(start, m, step, checker.half_diagonal_m(), [&](const Pose2& p, std::size_t) {
    const double c = checker.clearance(p);
    if (c < s.min_clearance_m) {
      s.min_clearance_m = c;
      s.worst = p;
    }
  });
  s.free = s.min_clearance_m >= 0.0;
  return s;
}

}  // namespace rowpilot::planner
