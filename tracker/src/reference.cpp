#include "rowpilot/tracker/reference.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "rowpilot/core/angles.hpp"

namespace rowpilot::tracker {

namespace {
bool at_rest(const planner::TrajectorySample& s) { return s.speed_mps == 0.0 && s.yaw_rate_radps == 0.0; }
bool same_place(const planner::TrajectorySample& a, const planner::TrajectorySample& b) {
  return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m) < 1e-9 && std::abs(angle_diff(a.heading_rad, b.heading_rad)) < 1e-9;
}
}  // namespace

PathReference::PathReference(planner::Trajectory t) : trajectory_(std::move(t)) {
  validate(trajectory_);
  const auto& s = trajectory_.samples;
  // Distance along the samples from the first: a sample that ends one
  // segment and starts the next has one value for both.
  seg_s_.assign(s.size(), 0.0);
  for (std::size_t i = 1; i < s.size(); ++i) seg_s_[i] = seg_s_[i - 1] + std::hypot(s[i].x_m - s[i - 1].x_m, s[i].y_m - s[i - 1].y_m);
  // A segment runs from a sample at rest through samples in motion to the
  // next sample at rest; a repeated pose (a stop to re-steer) is skipped.
  for (std::size_t i = 1; i < s.size(); ++i) {
    if (same_place(s[i - 1], s[i])) continue;
    const bool starts = segments_.empty() || segments_.back().last != i - 1 || at_rest(s[i - 1]);
    if (starts) {
      Segment g;
      g.first = i - 1;
      g.pivot = s[i].mode == SteeringMode::pivot;
      g.direction = s[i].direction;
      g.mode = s[i].mode;
      segments_.push_back(g);
    }
    Segment& g = segments_.back();
    g.last = i;
    g.length_m = seg_s_[i] - seg_s_[g.first];
  }
}

PathPoint PathReference::at(std::size_t k, std::size_t i, double f) const noexcept {
  const auto& s = trajectory_.samples;
  const Segment& g = segments_[k];
  const std::size_t j = std::min(i + 1, g.last);
  const planner::TrajectorySample &a = s[i], &b = s[j];
  PathPoint p;
  p.segment = k;
  p.point = {a.x_m + f * (b.x_m - a.x_m), a.y_m + f * (b.y_m - a.y_m)};
  p.heading_rad = wrap_to_pi(a.heading_rad + f * angle_diff(b.heading_rad, a.heading_rad));
  p.curvature_1pm = b.curvature_1pm;
  p.crab_rad = a.crab_rad + f * (b.crab_rad - a.crab_rad);
  p.mode = b.mode;
  p.speed_mps = a.speed_mps + f * (b.speed_mps - a.speed_mps);
  p.lane_id = b.lane_id;
  p.kind = b.kind;
  p.s_m = seg_s_[i] + f * (seg_s_[j] - seg_s_[i]) - seg_s_[g.first];
  p.remaining_m = g.length_m - p.s_m;
  p.travel_rad = wrap_to_pi(p.heading_rad + p.crab_rad + (g.direction == planner::DrivingDirection::reverse ? kPi : 0.0));
  return p;
}

PathPoint PathReference::nearest(std::size_t k, Vec2 q, std::size_t hint) const noexcept {
  const auto& s = trajectory_.samples;
  const Segment& g = segments_[k];
  hint = std::clamp(hint, g.first, g.last);
  // Window: a few metres around the hint; the robot moves centimetres per step.
  const std::size_t lo = hint > g.first + 40 ? hint - 40 : g.first;
  const std::size_t hi = std::min(g.last, hint + 80);
  double best = 1e300;
  std::size_t best_i = lo;
  double best_f = 0.0;
  for (std::size_t i = lo; i < std::max(hi, lo + 1) && i < g.last; ++i) {
    const Vec2 a{s[i].x_m, s[i].y_m}, b{s[i + 1].x_m, s[i + 1].y_m};
    const Vec2 ab = b - a;
    const double len2 = ab.dot(ab);
    const double f = len2 > 1e-18 ? std::clamp((q - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const Vec2 c = a + ab * f;
    const double d = (q - c).dot(q - c);
    if (d < best) best = d, best_i = i, best_f = f;
  }
  if (g.first == g.last) best_i = g.first, best_f = 0.0;
  PathPoint p = at(k, best_i, best_f);
  p.sample = best_i;
  const Vec2 n{-std::sin(p.travel_rad), std::cos(p.travel_rad)};
  p.cross_track_m = (q - p.point).dot(n);
  return p;
}

PathPoint PathReference::ahead(const PathPoint& from, double ahead_m) const noexcept {
  const Segment& g = segments_[from.segment];
  const double target = seg_s_[g.first] + std::min(g.length_m, from.s_m + ahead_m);
  // The last sample before the target (seg_s_ does not decrease): a binary
  // search, since a lane can be thousands of samples and the MPC looks
  // ahead forty times a step.
  const auto begin = seg_s_.begin() + static_cast<std::ptrdiff_t>(g.first + 1);
  const auto end = seg_s_.begin() + static_cast<std::ptrdiff_t>(std::max(g.last, g.first + 1));
  const std::size_t i = static_cast<std::size_t>(std::lower_bound(begin, end, target) - seg_s_.begin()) - 1;
  const double span = seg_s_[std::min(i + 1, g.last)] - seg_s_[i];
  return at(from.segment, i, span > 1e-12 ? std::clamp((target - seg_s_[i]) / span, 0.0, 1.0) : 0.0);
}

}  // namespace rowpilot::tracker
