#include "rowpilot/tracker/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/vehicle_model/capabilities.hpp"

namespace rowpilot::tracker {

namespace {
// A wheel rolling slower than this has stopped (a re-steer waits for it).
constexpr double kStoppedMps = 0.01;
// How far on a plan at rest is read for the speed it starts with.
constexpr double kStartLookM = 0.05;
}  // namespace

double braking_decel_mps2(const VehicleProfile& profile) noexcept {
  return 0.9 * std::max(profile.drive.max_accel_mps2, profile.drive.brake_decel_mps2);
}

std::string_view to_string(TrackerPhase phase) noexcept {
  switch (phase) {
    case TrackerPhase::resteer:
      return "resteer";
    case TrackerPhase::drive:
      return "drive";
    case TrackerPhase::pivot:
      return "pivot";
    case TrackerPhase::done:
      return "done";
  }
  return "?";
}

PathTracker::PathTracker(std::shared_ptr<const PathReference> path, const VehicleProfile& profile, std::unique_ptr<Controller> controller,
                         const TrackerOptions& options)
    : path_(std::move(path)), profile_(profile), controller_(std::move(controller)), o_(options), envelope_(profile, options.dt_s) {
  if (!path_ || !controller_) throw_bad_input("a tracker needs a path and a controller");
  if (path_->segments().empty()) {
    phase_ = TrackerPhase::done;
  } else {
    start_segment(0);
  }
}

void PathTracker::start_from(const WheelStates& wheels) noexcept {
  if (!envelope_.at_rest()) return;  // only before the robot has been driven
  WheelStates at_rest = wheels;
  for (WheelState& w : at_rest) w.speed_mps = 0.0;
  envelope_.reset(at_rest);
  if (phase_ != TrackerPhase::done) start_segment(k_);
}

bool PathTracker::replace_path(std::shared_ptr<const PathReference> path, std::size_t first_changed) noexcept {
  if (!path || phase_ == TrackerPhase::done || first_changed == 0) return false;
  const auto& now = path_->segments();
  const auto& next = path->segments();
  if (k_ >= now.size() || k_ >= next.size() || next[k_].first != now[k_].first || now[k_].first + 1 > first_changed ||
      hint_ + 1 >= first_changed || next[k_].pivot != now[k_].pivot || next[k_].direction != now[k_].direction)
    return false;
  path_ = std::move(path);
  if (hold_ && hold_->sample >= first_changed) hold_.reset();  // it named a sample of the old path
  return true;
}

void PathTracker::start_segment(std::size_t k) noexcept {
  k_ = k;
  hint_ = path_->segments()[k].first;
  phase_ = TrackerPhase::resteer;
  resteer_target_ = controller_->start_setting(*path_, k, angles_of(envelope_.last()));
}

// The next segment, or done after the last.
void PathTracker::finish_segment() noexcept {
  if (k_ + 1 < path_->segments().size())
    start_segment(k_ + 1);
  else
    phase_ = TrackerPhase::done;
}

// Braking: the wheels to rest and their steering to a standstill, as fast as
// the envelope allows; `why` when the step had to (not the plan's own stops).
void PathTracker::stop(StepResult& r, std::optional<std::string_view> why) const noexcept {
  r.setpoints = envelope_.brake();
  r.twist = {};
  r.wish.reset();
  r.stop_reason = why;
}

StepResult PathTracker::step(const Pose2& measured, const WheelStates& wheels) noexcept {
  StepResult r;
  r.phase = phase_;
  r.segment = k_;
  if (phase_ == TrackerPhase::done) {
    stop(r);
  } else if (!std::isfinite(measured.x_m) || !std::isfinite(measured.y_m) || !std::isfinite(measured.yaw_rad)) {
    stop(r, "the measured pose is not finite");
  } else {
    r.reference = path_->nearest(k_, {measured.x_m, measured.y_m}, hint_);
    hint_ = r.reference.sample;
    r.heading_error_rad = angle_diff(measured.yaw_rad, r.reference.heading_rad);
    switch (phase_) {
      case TrackerPhase::resteer:
        resteer_step(wheels, r);
        break;
      case TrackerPhase::pivot:
        pivot_step(measured, r);
        break;
      case TrackerPhase::drive:
        drive_step(measured, wheels, r);
        break;
      case TrackerPhase::done:
        break;
    }
  }
  // The envelope is the contract: a setpoint outside it is never sent.
  if (!envelope_.admits(r.setpoints)) stop(r, "the controller's setpoints left the actuator envelope");
  envelope_.commit(r.setpoints, r.wish);
  return r;
}

// At rest until every wheel holds the segment's first setting: the
// setpoints move there on the steering's fastest profile, and the phase
// ends once they have arrived, at rest, and the measured wheels agree and
// have stopped rolling.
void PathTracker::resteer_step(const WheelStates& wheels, StepResult& r) noexcept {
  r.setpoints = envelope_.steer_toward(resteer_target_);
  bool ready = envelope_.at_rest();
  for (std::size_t i = 0; i < 4; ++i) {
    ready = ready && r.setpoints[i].angle_rad == resteer_target_[i] && r.setpoints[i].speed_mps == 0.0 &&
            std::abs(wheels[i].angle_rad - resteer_target_[i]) < o_.resteer_tolerance_rad && std::abs(wheels[i].speed_mps) < kStoppedMps;
  }
  if (!ready) return;
  if (hold_ && hold_->segment == k_ &&
      hold_->sample <= path_->segments()[k_].first) {  // its first stretch is blocked: re-steered, standing
    r.held = true;
    return;
  }
  const Segment& g = path_->segments()[k_];
  phase_ = g.pivot ? TrackerPhase::pivot : TrackerPhase::drive;
  r.phase = phase_;
  controller_->begin_segment(*path_, k_);
}

// Turning on the spot to the segment's last heading, braking in time.
void PathTracker::pivot_step(const Pose2& measured, StepResult& r) noexcept {
  if (hold_ && hold_->segment == k_) {  // the turn sweeps the obstacle: brake, and turn on once it is lifted
    stop(r);
    r.held = true;
    return;
  }
  const double target = path_->trajectory().samples[path_->segments()[k_].last].heading_rad;
  const double err = angle_diff(target, measured.yaw_rad);
  if (std::abs(err) < o_.pivot_tolerance_rad) {
    finish_segment();
    stop(r);
    r.phase = phase_;
    return;
  }
  const double w_max = profile_.mode_limits.pivot_yaw_rate_radps;
  // The yaw rate the remaining angle allows at the wheels' acceleration.
  const double acc = pivot_yaw_accel_radps2(profile_);
  const double w = std::min({w_max, std::sqrt(2.0 * acc * std::abs(err)), 0.05 + 2.0 * std::abs(err)});
  const Realised out = envelope_.realise({0.0, 0.0, err > 0 ? w : -w});
  r.wish = out.wish;
  r.setpoints = out.setpoints;
  r.twist = out.twist;
  r.limited = out.changed;
  r.rigid = out.rigid;
}

// Driving: the planned speed, kept above a creep so that the end is reached,
// and braking to stop at the segment's end; the controller steers.
std::optional<double> PathTracker::to_hold_m(const PathPoint& at) const noexcept {
  if (!hold_ || hold_->segment != k_) return std::nullopt;
  const Segment& g = path_->segments()[k_];
  return path_->distance_m(std::clamp(hold_->sample, g.first, g.last)) - path_->distance_m(g.first) - at.s_m;
}

void PathTracker::drive_step(const Pose2& measured, const WheelStates& wheels, StepResult& r) noexcept {
  double remaining = r.reference.remaining_m;
  if (const auto hold = to_hold_m(r.reference)) {
    if (*hold < o_.end_tolerance_m) {
      stop(r);
      r.held = true;
      return;
    }
    remaining = std::min(remaining, *hold);
  }
  if (remaining < o_.end_tolerance_m) {
    finish_segment();
    stop(r);
    r.phase = phase_;
    return;
  }
  // Braking to the end within what the wheels can: in a turn the outer
  // wheels roll faster than the body origin (g times), and decelerate g
  // times faster; 90 % of that, for the turn ahead tightening.
  const Twist2 unit{std::cos(r.reference.crab_rad), std::sin(r.reference.crab_rad), r.reference.curvature_1pm};
  double g = 1.0;
  for (const Vec2& q : envelope_.wheel_positions()) g = std::max(g, unit.velocity_at(q).norm());
  const double decel = braking_decel_mps2(profile_);
  // The wheels follow the setpoints lag_s later: by then the robot has
  // rolled on at the speed it has.
  double rolling = 0.0;
  for (const WheelState& w : wheels) rolling += 0.25 * std::abs(w.speed_mps);
  const double brake = std::sqrt(2.0 * decel / g * std::max(0.0, remaining - rolling * o_.lag_s));
  // The plan's speed here; where it is at rest (a segment's first sample,
  // and a robot measured behind it), the speed it starts with a few
  // centimetres on: never the braking bound, which on a long segment is
  // far beyond anything the wheels can reach and would be handed to the
  // controller as the speed to predict with.
  double planned = r.reference.speed_mps;
  if (!(planned > 0.0)) planned = path_->ahead(r.reference, kStartLookM).speed_mps;
  const double v = std::clamp(std::min(planned, brake), o_.min_speed_mps, std::max(o_.min_speed_mps, profile_.drive.max_speed_mps));
  const Segment& seg = path_->segments()[k_];
  const ControlContext c{*path_, k_,       measured, r.reference, v, seg.direction == planner::DrivingDirection::forward ? 1.0 : -1.0,
                         wheels, envelope_};
  const ControlOutput out = controller_->drive(c);
  r.wish = out.wish;
  r.setpoints = out.setpoints;
  r.twist = out.twist;
  r.limited = out.limited;
  r.rigid = out.rigid;
  if (out.stop_reason) stop(r, out.stop_reason);
}

PathTracker make_tracker(std::shared_ptr<const PathReference> path, const VehicleProfile& profile, const TrackerConfig& config,
                         double dt_s) {
  const ControllerInfo& info = controller_named(config.controller, "controller");
  const ControllerInfo* const taking[] = {&info};
  check_gains(config.gains, taking);
  if (!path) throw_bad_input("a tracker needs a path");
  if (const auto why = why_not_driveable(info, path->trajectory(), profile)) throw_bad_input(*why);
  const GainValues common(tracker_gain_specs(), config.gains, "the tracker");
  TrackerOptions o;
  o.dt_s = dt_s;
  o.min_speed_mps = common["min_speed_mps"];
  o.end_tolerance_m = common["end_tolerance_m"];
  o.resteer_tolerance_rad = common["resteer_tolerance_rad"];
  o.pivot_tolerance_rad = common["pivot_tolerance_rad"];
  o.lag_s = config.latency_s + profile.drive.motor_time_constant_s;
  ControllerSetup setup;
  setup.profile = profile;
  setup.dt_s = dt_s;
  setup.latency_s = config.latency_s;
  setup.seed = config.seed;
  setup.gains = GainValues(info.gains, config.gains, info.name);
  return PathTracker(std::move(path), profile, info.make(setup), o);
}

}  // namespace rowpilot::tracker
