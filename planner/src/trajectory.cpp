#include "rowpilot/planner/trajectory.hpp"

#include <cmath>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot::planner {

std::string_view to_string(SegmentKind kind) noexcept {
  switch (kind) {
    case SegmentKind::lane:
      return "lane";
    case SegmentKind::transition:
      return "transition";
    case SegmentKind::transit:
      return "transit";
  }
  return "?";
}

std::string_view to_string(DrivingDirection direction) noexcept {
  switch (direction) {
    case DrivingDirection::forward:
      return "forward";
    case DrivingDirection::reverse:
      return "reverse";
  }
  return "?";
}

Twist2 TrajectorySample::body_twist() const noexcept {
  const double v = direction == DrivingDirection::forward ? speed_mps : -speed_mps;
  return {v * std::cos(crab_rad), v * std::sin(crab_rad), yaw_rate_radps};
}

ReverseStats reverse_stats(const Trajectory& t) noexcept {
  ReverseStats r;
  double run = 0.0, run_from = 0.0;
  for (std::size_t i = 1; i < t.samples.size(); ++i) {
    const TrajectorySample& s = t.samples[i];
    // A forward sample or a pivot ends a stretch (the robot faces another way after a pivot).
    if (s.direction != DrivingDirection::reverse || s.mode == SteeringMode::pivot) {
      run = 0.0;
      continue;
    }
    const double ds = s.s_m - t.samples[i - 1].s_m;
    if (run == 0.0) run_from = t.samples[i - 1].t_s;
    run += ds;
    (s.kind == SegmentKind::lane ? r.lanes_m : r.transitions_m) += ds;
    if (run > r.longest_m) r.longest_m = run, r.longest_from_s = run_from;
  }
  return r;
}

void validate(const Trajectory& t) {
  if (t.samples.empty()) throw_bad_input("the trajectory has no samples");
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    const TrajectorySample& s = t.samples[i];
    const auto fail = [&](const char* field, double value, const char* why) {
      throw_bad_input("sample " + std::to_string(i) + ": " + field + " = " + fixed(value, 6) + " " + why);
    };
    const std::pair<const char*, double> values[] = {{"t", s.t_s},
                                                     {"s", s.s_m},
                                                     {"x", s.x_m},
                                                     {"y", s.y_m},
                                                     {"heading", s.heading_rad},
                                                     {"curvature", s.curvature_1pm},
                                                     {"crab", s.crab_rad},
                                                     {"speed", s.speed_mps},
                                                     {"yaw_rate", s.yaw_rate_radps}};
    for (const auto& [name, v] : values) {
      if (!std::isfinite(v)) fail(name, v, "is not finite");
    }
    if (s.speed_mps < 0.0) fail("speed", s.speed_mps, "is negative (reverse is the direction field)");
    if (std::abs(wrap_to_pi(s.heading_rad) - s.heading_rad) > 1e-9) fail("heading", s.heading_rad, "is outside (-pi, pi]");
    if (std::abs(s.crab_rad) > kPi / 2.0) fail("crab", s.crab_rad, "is beyond +-pi/2 (drive the other direction)");
    if (i > 0) {
      if (s.t_s < t.samples[i - 1].t_s) fail("t", s.t_s, "is earlier than the sample before");
      if (s.s_m < t.samples[i - 1].s_m) fail("s", s.s_m, "is less than the sample before");
    }
  }
}

Trajectory without_samples(const Trajectory& trajectory) {
  Trajectory t;
  t.vehicle = trajectory.vehicle;
  t.origin_lat_deg = trajectory.origin_lat_deg;
  t.origin_lon_deg = trajectory.origin_lon_deg;
  t.field = trajectory.field;
  t.lanes = trajectory.lanes;
  t.skipped_lanes = trajectory.skipped_lanes;
  return t;
}

}  // namespace rowpilot::planner
