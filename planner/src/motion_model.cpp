#include "rowpilot/planner/motion_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"

namespace rowpilot::planner {

SteeringMode Primitive::mode() const noexcept {
  switch (kind) {
    case PrimitiveKind::arc:
    case PrimitiveKind::straight:
      return SteeringMode::counter_phase;
    case PrimitiveKind::crab:
    case PrimitiveKind::crab_ramp:
      return SteeringMode::crab;
    case PrimitiveKind::pivot:
      return SteeringMode::pivot;
  }
  return SteeringMode::counter_phase;
}

double Primitive::crab_at(double u_m) const noexcept {
  if (kind != PrimitiveKind::crab_ramp || length_m <= 0.0) return crab_rad;
  const double x = std::clamp(u_m / length_m, 0.0, 1.0);
  return crab_rad + (crab_end_rad - crab_rad) * x * x * (3.0 - 2.0 * x);
}

Primitive end_setting(const Primitive& p) noexcept {
  if (p.kind != PrimitiveKind::crab_ramp) return p;
  Primitive q = p;
  q.kind = PrimitiveKind::crab;
  q.crab_rad = p.crab_end_rad;
  return q;
}

double Maneuver::length_m() const noexcept {
  double l = 0.0;
  for (const Primitive& p : primitives) l += p.length_m;
  return l;
}

namespace {

// Over a crab ramp the travel direction turns with the crab angle while the
// heading stays: the displacement is the integral of the travel direction,
// by Simpson's rule on 32 intervals (the integrand is smooth: exact to well
// below a micrometre over a ramp's metre or two).
Vec2 crab_ramp_displacement(const Primitive& p, double heading, double u) {
  constexpr int kIntervals = 32;
  const double h = u / kIntervals;
  Vec2 sum{0.0, 0.0};
  for (int i = 0; i <= kIntervals; ++i) {
    const double w = i == 0 || i == kIntervals ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
    const double a = heading + p.crab_at(i * h);
    sum = sum + Vec2{std::cos(a), std::sin(a)} * w;
  }
  return sum * (h / 3.0);
}

}  // namespace

Pose2 advance(const Pose2& from, const Primitive& p, double u) noexcept {
  const double d = p.direction == DrivingDirection::forward ? 1.0 : -1.0;
  switch (p.kind) {
    case PrimitiveKind::crab_ramp: {
      const Vec2 moved = crab_ramp_displacement(p, from.yaw_rad, std::clamp(u, 0.0, p.length_m));
      return {from.x_m + d * moved.x, from.y_m + d * moved.y, from.yaw_rad};
    }
    case PrimitiveKind::pivot:
      return {from.x_m, from.y_m, wrap_to_pi(from.yaw_rad + p.turn_rad * std::clamp(u, 0.0, 1.0))};
    case PrimitiveKind::crab:
    case PrimitiveKind::straight: {
      const double a = from.yaw_rad + (p.kind == PrimitiveKind::crab ? p.crab_rad : 0.0);
      return {from.x_m + d * u * std::cos(a), from.y_m + d * u * std::sin(a), from.yaw_rad};
    }
    case PrimitiveKind::arc: {
      // dx/du = d cos(theta(u)), dy/du = d sin(theta(u)), theta(u) = theta0 + k u.
      const double k = p.curvature_1pm;
      const double t0 = from.yaw_rad, t1 = from.yaw_rad + k * u;
      if (std::abs(k * u) < 1e-9) return {from.x_m + d * u * std::cos(t0), from.y_m + d * u * std::sin(t0), wrap_to_pi(t1)};
      return {from.x_m + d * (std::sin(t1) - std::sin(t0)) / k, from.y_m - d * (std::cos(t1) - std::cos(t0)) / k, wrap_to_pi(t1)};
    }
  }
  return from;
}

Pose2 end_pose(const Pose2& from, const Maneuver& m) noexcept {
  Pose2 p = from;
  for (const Primitive& q : m.primitives) p = advance(p, q, q.kind == PrimitiveKind::pivot ? 1.0 : q.length_m);
  return p;
}

MotionModel::MotionModel(const VehicleProfile& profile, const MotionLimits& limits)
    : profile_(profile), caps_(rowpilot::capabilities(profile)), limits_(limits), ik_(profile) {}

Primitive setting_primitive(SteeringMode mode, DrivingDirection direction, double curvature_1pm, double crab_rad) noexcept {
  Primitive q;
  q.direction = direction;
  if (mode == SteeringMode::pivot) {
    q.kind = PrimitiveKind::pivot;
    q.turn_rad = 1.0;
  } else if (mode == SteeringMode::crab) {
    q.kind = PrimitiveKind::crab;
    q.crab_rad = crab_rad;
  } else {
    q.kind = std::abs(curvature_1pm) > 1e-9 ? PrimitiveKind::arc : PrimitiveKind::straight;
    q.curvature_1pm = curvature_1pm;
  }
  return q;
}

Twist2 MotionModel::unit_twist(const Primitive& p) noexcept {
  const double d = p.direction == DrivingDirection::forward ? 1.0 : -1.0;
  switch (p.kind) {
    // omega = d heading / dt = curvature * speed (the curvature's sign already holds the direction).
    case PrimitiveKind::arc:
      return {d, 0.0, p.curvature_1pm};
    case PrimitiveKind::straight:
      return {d, 0.0, 0.0};
    case PrimitiveKind::crab:
    case PrimitiveKind::crab_ramp:
      return {d * std::cos(p.crab_rad), d * std::sin(p.crab_rad), 0.0};  // a ramp: at its start
    case PrimitiveKind::pivot:
      return {0.0, 0.0, p.turn_rad >= 0.0 ? 1.0 : -1.0};
  }
  return {};
}

double MotionLimits::speed_cap_mps(SegmentKind kind) const noexcept {
  switch (kind) {
    case SegmentKind::lane:
      break;
    case SegmentKind::transition:
      return transition_speed_mps;
    case SegmentKind::transit:
      return transit_speed_mps.value_or(std::numeric_limits<double>::infinity());
  }
  return std::numeric_limits<double>::infinity();
}

void MotionLimits::validate(std::string_view owner) const {
  const auto key = [&](const char* member) { return std::string(owner) + "." + member; };
  require_option_in(key("transition_speed_mps"), transition_speed_mps, 0.0, 20.0, true, "m/s");
  if (transit_speed_mps) require_option_in(key("transit_speed_mps"), *transit_speed_mps, 0.0, 20.0, true, "m/s");
  require_option_in(key("max_lateral_accel_mps2"), max_lateral_accel_mps2, 0.0, 20.0, true, "m/s^2");
}

MotionModel MotionModel::for_transits() const {
  MotionLimits l = limits_;
  l.transition_speed_mps = l.speed_cap_mps(SegmentKind::transit);
  return MotionModel(profile_, l);
}

double MotionModel::top_speed(const Primitive& p, SegmentKind in) const noexcept {
  const ModeSpeedLimits& m = profile_.mode_limits;
  const double cap = limits_.speed_cap_mps(in);
  double v = 0.0;
  switch (p.kind) {
    case PrimitiveKind::pivot:
      v = m.pivot_yaw_rate_radps;
      break;
    case PrimitiveKind::crab:
    case PrimitiveKind::crab_ramp:
      v = std::min(m.crab_mps, cap);
      break;
    case PrimitiveKind::straight:
      v = std::min(m.counter_phase_mps, cap);
      break;
    case PrimitiveKind::arc:
      v = std::min({m.counter_phase_mps, cap, std::sqrt(limits_.max_lateral_accel_mps2 / std::max(std::abs(p.curvature_1pm), 1e-9))});
      break;
  }
  // No wheel above its limit: the fastest wheel at unit body speed scales it.
  const Twist2 t = unit_twist(p);
  double fastest = 0.0;
  for (Wheel w : kWheels) fastest = std::max(fastest, t.velocity_at(profile_.geometry.wheel_position(w)).norm());
  if (fastest > 0.0) v = std::min(v, profile_.drive.max_speed_mps / fastest);
  return v;
}

double MotionModel::crab_ramp_length_m(double from_rad, double to_rad) const noexcept {
  Primitive crab;
  crab.kind = PrimitiveKind::crab;
  const double v = top_speed(crab), turn = std::abs(to_rad - from_rad);
  const SteeringLimits& st = profile_.steering;
  return 1.1 * v * std::max(1.5 * turn / st.rate_max_radps, std::sqrt(6.0 * turn / st.accel_max_radps2));
}

Primitive MotionModel::crab_ramp(double from_rad, double to_rad, DrivingDirection direction) const noexcept {
  Primitive p;
  p.kind = PrimitiveKind::crab_ramp;
  p.direction = direction;
  p.crab_rad = from_rad;
  p.crab_end_rad = to_rad;
  p.length_m = crab_ramp_length_m(from_rad, to_rad);
  return p;
}

double MotionModel::drive_time_s(const Primitive& p) const noexcept {
  const double distance = p.kind == PrimitiveKind::pivot ? std::abs(p.turn_rad) : p.length_m;
  if (distance <= 0.0) return 0.0;
  const double v = top_speed(p);
  const double accel = p.kind == PrimitiveKind::pivot ? pivot_yaw_accel_radps2(profile_) : profile_.drive.max_accel_mps2;
  return RestToRest{distance, v, accel}.duration();
}

std::optional<WheelAngles> MotionModel::wheel_angles(const Primitive& p, const WheelAngles& current) const noexcept {
  const IkResult r = ik_.solve(unit_twist(p).scaled(0.1), current);
  if (!r.ok()) return std::nullopt;
  WheelAngles a{};
  for (std::size_t i = 0; i < 4; ++i) a[i] = r.wheels[i].angle_rad;
  return a;
}

double MotionModel::resteer_time_s(const WheelAngles& from, const WheelAngles& to) const noexcept {
  double t = 0.0;
  for (std::size_t i = 0; i < 4; ++i) t = std::max(t, steering_move_time_s(profile_.steering, std::abs(to[i] - from[i])));
  return t;
}

std::optional<MotionModel::Cost> MotionModel::cost(const Maneuver& m) const noexcept {
  if (limits_.rolling_joins) return rolling_cost(m);
  Cost c;
  WheelAngles wheels{};  // lanes are driven with straight wheels
  for (const Primitive& p : m.primitives) {
    const auto next = wheel_angles(p, wheels);
    if (!next) return std::nullopt;
    const double resteer = resteer_time_s(wheels, *next);
    c.resteer_s += resteer;
    c.time_s += resteer + drive_time_s(p);
    ++c.stops;
    wheels = wheel_angles(end_setting(p), *next).value_or(*next);
  }
  const double back = resteer_time_s(wheels, WheelAngles{});
  c.resteer_s += back;
  c.time_s += back;
  return c;
}

std::optional<MotionModel::Cost> MotionModel::rolling_cost(const Maneuver& m) const noexcept {
  const auto counter_phase = [](const Primitive& p) { return p.kind == PrimitiveKind::arc || p.kind == PrimitiveKind::straight; };
  const auto forward = [](const Primitive& p) { return p.direction == DrivingDirection::forward; };
  const auto kept = [&](const WheelAngles& a, const WheelAngles& b) { return resteer_time_s(a, b) < 1e-9; };
  const double a = profile_.drive.max_accel_mps2;
  Cost c;
  WheelAngles wheels{};  // lanes are driven with straight wheels
  bool rolling = true;   // out of the lane, forwards
  const std::size_t n = m.primitives.size();
  for (std::size_t i = 0; i < n;) {
    const Primitive& p = m.primitives[i];
    const auto first = wheel_angles(p, wheels);
    if (!first) return std::nullopt;
    if (p.kind == PrimitiveKind::pivot) {
      const double resteer = resteer_time_s(wheels, *first);
      c.resteer_s += resteer;
      c.time_s += resteer + drive_time_s(p);
      ++c.stops;
      wheels = *first;
      rolling = false;
      ++i;
      continue;
    }
    // A run in one direction, rolled through from its first primitive to its last.
    const bool from_lane = i == 0 && forward(p) && (counter_phase(p) || kept(wheels, *first));
    if (from_lane) {
      c.time_s += 0.25 * resteer_time_s(wheels, *first);
    } else {
      const double resteer = resteer_time_s(wheels, *first);
      c.resteer_s += resteer;
      c.time_s += resteer;
      ++c.stops;
    }
    wheels = *first;
    std::size_t j = i;
    const double v_first = top_speed(p);
    double v_last = v_first;
    for (;;) {
      const Primitive& q = m.primitives[j];
      v_last = top_speed(q);
      if (q.length_m > 0.0 && v_last > 0.0) c.time_s += q.length_m / v_last;
      wheels = wheel_angles(end_setting(q), wheels).value_or(wheels);
      if (++j == n) break;
      const Primitive& next = m.primitives[j];
      if (next.kind == PrimitiveKind::pivot || next.direction != q.direction) break;
      const auto start = wheel_angles(next, wheels);
      if (!start) return std::nullopt;
      if (!(counter_phase(q) && counter_phase(next)) && !kept(wheels, *start)) break;
      c.time_s += 0.25 * resteer_time_s(wheels, *start);
      wheels = *start;
    }
    const Primitive& last = m.primitives[j - 1];
    const bool into_lane = j == n && forward(last) && (counter_phase(last) || kept(wheels, WheelAngles{}));
    if (!from_lane) c.time_s += 0.5 * v_first / a;
    if (!into_lane) c.time_s += 0.5 * v_last / a;
    rolling = into_lane;
    i = j;
  }
  // Straight wheels into the lane: on the move when rolling into it, at rest otherwise.
  const double back = resteer_time_s(wheels, WheelAngles{});
  if (rolling && n > 0) {
    c.time_s += 0.25 * back;
  } else {
    c.resteer_s += back;
    c.time_s += back;
  }
  return c;
}

double longest_reverse_m(const Maneuver& m) noexcept {
  double longest = 0.0, run = 0.0;
  for (const Primitive& p : m.primitives) {
    run = p.kind != PrimitiveKind::pivot && p.direction == DrivingDirection::reverse ? run + p.length_m : 0.0;
    longest = std::max(longest, run);
  }
  return longest;
}

double reversed_m(const Maneuver& m, bool back_leads) noexcept {
  double total = 0.0;
  for (const Primitive& p : m.primitives) {
    if (p.kind != PrimitiveKind::pivot && (p.direction == DrivingDirection::reverse) != back_leads) total += p.length_m;
  }
  return total;
}

}  // namespace rowpilot::planner
