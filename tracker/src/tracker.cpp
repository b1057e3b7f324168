#include "rowpilot/tracker/tracker.hpp"

#include <algorithm>
#include <cmath>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/vehicle_model/steering_mode.hpp"

namespace rowpilot::tracker {

std::optional<ControllerKind> parse_controller(std::string_view n) noexcept {
  if (n == "4ws") return ControllerKind::four_ws;
  if (n == "pure-pursuit") return ControllerKind::pure_pursuit;
  if (n == "stanley") return ControllerKind::stanley;
  return std::nullopt;
}

std::string_view to_string(ControllerKind k) noexcept {
  switch (k) {
    case ControllerKind::four_ws: return "4ws";
    case ControllerKind::pure_pursuit: return "pure-pursuit";
    case ControllerKind::stanley: return "stanley";
  }
  return "?";
}

PathTracker::PathTracker(const PathReference& path, const VehicleProfile& profile, ControllerKind kind, const TrackerGains& gains)
    : path_(path), profile_(profile), kind_(kind), g_(gains), ik_(profile), caps_(capabilities(profile)) {
  if (path_.segments().empty()) {
    phase_ = TrackerPhase::done;
  } else {
    start_segment(0);
  }
}

void PathTracker::start_segment(std::size_t k) noexcept {
  k_ = k;
  hint_ = path_.segments()[k].first;
  phase_ = TrackerPhase::resteer;
}

// The wheel setting the segment starts with (at rest, for the re-steer).
WheelStates PathTracker::setting_for_segment(std::size_t k, const WheelAngles& current) const noexcept {
  const Segment& g = path_.segments()[k];
  const planner::TrajectorySample& s = path_.trajectory().samples[std::min(g.first + 1, g.last)];
  Twist2 unit = s.body_twist();
  if (g.pivot) unit = {0.0, 0.0, s.yaw_rate_radps >= 0.0 ? 1.0 : -1.0};
  const double n = std::max({std::abs(unit.vx_mps), std::abs(unit.vy_mps), std::abs(unit.omega_radps)});
  if (n > 0.0) unit = unit.scaled(0.1 / n);
  if (kind_ != ControllerKind::four_ws && !g.pivot) {
    // Front-only Ackermann: the setting of its own steering law at the start.
    unit = {g.direction == planner::DrivingDirection::forward ? 0.1 : -0.1, 0.0, 0.0};
  }
  IkResult r = ik_.solve(unit, current);
  WheelStates w = r.wheels;
  for (WheelState& x : w) x.speed_mps = 0.0;
  return w;
}

Twist2 PathTracker::drive_twist(const Pose2& pose, const PathPoint& ref, double v, double feedback) const noexcept {
  const Segment& seg = path_.segments()[k_];
  const double d = seg.direction == planner::DrivingDirection::forward ? 1.0 : -1.0;
  const double L = profile_.geometry.wheelbase_m;
  switch (kind_) {
    case ControllerKind::four_ws: {
      const double e_heading = angle_diff(pose.yaw_rad, ref.heading_rad);
      const double travel = ref.travel_rad - feedback * std::atan(g_.k_lateral_1pm * ref.cross_track_m);
      const double rel = travel - pose.yaw_rad;
      // In path terms (per metre, times the speed): the wheel angles then do
      // not depend on the speed, and creeping does not make them jitter.
      const double omega = v * (ref.curvature_1pm - feedback * g_.k_heading_1pm * e_heading);
      return {v * std::cos(rel), v * std::sin(rel), omega};
    }
    case ControllerKind::pure_pursuit: {
      // At the rear axle (the front axle when reversing), toward a point a lookahead ahead.
      const double lookahead = std::max(g_.lookahead_min_m, v * g_.lookahead_s);
      const PathPoint goal = path_.ahead(ref, lookahead);
      const double h = d > 0 ? pose.yaw_rad : wrap_to_pi(pose.yaw_rad + kPi);
      const Vec2 axle{pose.x_m - 0.5 * L * std::cos(h), pose.y_m - 0.5 * L * std::sin(h)};
      const Vec2 to = goal.point - axle;
      const double alpha = angle_diff(direction_of(to.y, to.x), h);
      const double kappa = 2.0 * std::sin(alpha) / std::max(to.norm(), 1e-3);
      double delta = std::atan(L * kappa);
      delta = std::clamp(delta, -caps_.max_delta_front_ackermann_rad, caps_.max_delta_front_ackermann_rad);
      return to_twist(FrontAckermann{d * v, d * delta}, profile_.geometry).value_or(Twist2{});
    }
    case ControllerKind::stanley: {
      const double h = d > 0 ? pose.yaw_rad : wrap_to_pi(pose.yaw_rad + kPi);
      const Vec2 front{pose.x_m + 0.5 * L * std::cos(h), pose.y_m + 0.5 * L * std::sin(h)};
      const PathPoint at_front = path_.nearest(k_, front, hint_);
      const double travel_heading = at_front.travel_rad;
      double delta = angle_diff(travel_heading, h) - std::atan2(g_.k_stanley * at_front.cross_track_m, v + 0.1);
      delta = std::clamp(delta, -caps_.max_delta_front_ackermann_rad, caps_.max_delta_front_ackermann_rad);
      return to_twist(FrontAckermann{d * v, d * delta}, profile_.geometry).value_or(Twist2{});
    }
  }
  return {};
}

namespace {

// Wheels held where they are at zero speed: a stop when the step had to
// (`why` says why), or the plan's own end or a pivot's settling (no reason).
void hold(StepResult& r, const WheelAngles& wheels, std::optional<std::string_view> why = std::nullopt) noexcept {
  for (std::size_t i = 0; i < 4; ++i) r.setpoints[i] = {wheels[i], 0.0};
  r.twist = {};
  r.stop_reason = why;
}

}  // namespace

StepResult PathTracker::step(const Pose2& measured, const WheelAngles& wheels) noexcept {
  StepResult r;
  r.phase = phase_;
  r.segment = k_;
  if (phase_ == TrackerPhase::done) {
    hold(r, wheels);
    return r;
  }
  if (!std::isfinite(measured.x_m) || !std::isfinite(measured.y_m) || !std::isfinite(measured.yaw_rad)) {
    hold(r, wheels, "the measured pose is not finite");
    return r;
  }
  r.reference = path_.nearest(k_, {measured.x_m, measured.y_m}, hint_);
  hint_ = r.reference.sample;
  r.heading_error_rad = angle_diff(measured.yaw_rad, r.reference.heading_rad);
  switch (phase_) {
    case TrackerPhase::resteer: resteer_step(wheels, r); break;
    case TrackerPhase::pivot: pivot_step(measured, wheels, r); break;
    case TrackerPhase::drive: drive_step(measured, wheels, r); break;
    case TrackerPhase::done: break;
  }
  return r;
}

// The next segment, or done after the last.
void PathTracker::finish_segment() noexcept {
  if (k_ + 1 < path_.segments().size()) start_segment(k_ + 1);
  else phase_ = TrackerPhase::done;
}

// At rest until every wheel holds the segment's first setting.
void PathTracker::resteer_step(const WheelAngles& wheels, StepResult& r) noexcept {
  r.setpoints = setting_for_segment(k_, wheels);
  bool ready = true;
  for (std::size_t i = 0; i < 4; ++i) ready = ready && std::abs(wheels[i] - r.setpoints[i].angle_rad) < g_.resteer_tolerance_rad;
  if (ready) phase_ = path_.segments()[k_].pivot ? TrackerPhase::pivot : TrackerPhase::drive;
  r.phase = phase_;
}

// Turning on the spot to the segment's last heading, braking in time.
void PathTracker::pivot_step(const Pose2& measured, const WheelAngles& wheels, StepResult& r) noexcept {
  const double target = path_.trajectory().samples[path_.segments()[k_].last].heading_rad;
  const double err = angle_diff(target, measured.yaw_rad);
  if (std::abs(err) < g_.pivot_tolerance_rad) {
    finish_segment();
    hold(r, wheels);
    r.phase = phase_;
    return;
  }
  const double w_max = profile_.mode_limits.pivot_yaw_rate_radps;
  // The yaw rate the remaining angle allows at the wheels' acceleration.
  const double acc = pivot_yaw_accel_radps2(profile_);
  const double w = std::min({w_max, std::sqrt(2.0 * acc * std::abs(err)), 0.05 + 2.0 * std::abs(err)});
  r.twist = {0.0, 0.0, err > 0 ? w : -w};
  const IkResult ik = ik_.solve(r.twist, wheels);
  if (!ik.ok()) {
    hold(r, wheels, "no wheel setting for the pivot");
    return;
  }
  r.setpoints = ik.wheels;
}

// Driving: the planned speed, kept above a creep so that the end is reached,
// and braking to stop at the segment's end.
void PathTracker::drive_step(const Pose2& measured, const WheelAngles& wheels, StepResult& r) noexcept {
  const double remaining = r.reference.remaining_m;
  if (remaining < g_.end_tolerance_m) {
    finish_segment();
    hold(r, wheels);
    r.phase = phase_;
    return;
  }
  const double brake = std::sqrt(2.0 * profile_.drive.max_accel_mps2 * remaining);
  const double v = std::max(g_.min_speed_mps, std::min(r.reference.speed_mps > 0 ? r.reference.speed_mps : brake, brake));
  // Full feedback first; if no wheel setting realises it, halve the correction.
  for (double feedback = 1.0; feedback > 0.01; feedback *= 0.5) {
    r.twist = drive_twist(measured, r.reference, v, feedback);
    const IkResult ik = ik_.solve(r.twist, wheels);
    if (ik.ok()) {
      r.setpoints = ik.wheels;
      r.feedback_reduced = feedback < 1.0;
      return;
    }
  }
  // At the tightest turn any correction is beyond the wheels: drive the
  // planned wheel setting itself (the path's curvature and crab angle in the
  // body frame), a hair wider if even that is at the limit.
  const double d = path_.segments()[k_].direction == planner::DrivingDirection::forward ? 1.0 : -1.0;
  for (const double widen : {1.0, 0.99, 0.97}) {
    r.twist = {d * v * std::cos(r.reference.crab_rad), d * v * std::sin(r.reference.crab_rad), widen * v * r.reference.curvature_1pm};
    const IkResult ik = ik_.solve(r.twist, wheels);
    if (ik.ok()) {
      r.setpoints = ik.wheels;
      r.feedback_reduced = true;
      return;
    }
  }
  hold(r, wheels, "no wheel setting realises the path here, even without correction");
}

}  // namespace rowpilot::tracker
