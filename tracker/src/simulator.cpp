#include "rowpilot/tracker/simulator.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "rowpilot/core/angles.hpp"

namespace rowpilot::tracker {

namespace {

constexpr double kGravity = 9.81;
// Below these speeds the slip ratio and the slip angle are taken over this
// speed instead (they are undefined at rest): the tyre then acts as a stiff
// damper, and a robot standing on a slope creeps at about a millimetre a
// second instead of sliding.
constexpr double kSlipSpeedFloorMps = 0.05;
// The load transfer follows the body's acceleration through this low-pass
// (the chassis and tyres do not pass on 1 ms force ripple).
constexpr double kLoadTransferTauS = 0.05;
// Setpoints further apart than this are not one moving target (the planner takes the target as still).
constexpr double kTargetRateGapS = 0.2;

}  // namespace

Simulator::Simulator(const VehicleProfile& profile, const SimOptions& options, const Pose2& start)
    : p_(profile),
      o_(options),
      fk_(profile.geometry),
      rng_(options.seed),
      error_(options.pose_error, profile.gnss, options.pose_noise_m, options.heading_noise_rad, options.fix_losses_per_hour),
      pose_(start),
      counts_per_rad_(profile.encoder.ppr * profile.encoder.quadrature * profile.encoder.gear_ratio / (2.0 * kPi)) {
  for (Wheel w : kWheels) r_[index(w)] = profile.geometry.wheel_position(w);
  tyre_forces();
}

void Simulator::set_active(const WheelStates& setpoints) {
  // The firmware's step planner takes the setpoints' rate from the last two
  // it received (a target that moves), the rate capped at the steering's.
  const double gap = last_arrival_ < 0.0 ? 1e9 : t_ - last_arrival_;
  for (std::size_t i = 0; i < 4; ++i) {
    const double rate = gap > 1e-9 && gap <= kTargetRateGapS ? (setpoints[i].angle_rad - active_[i].angle_rad) / gap : 0.0;
    target_rate_[i] = std::clamp(rate, -p_.steering.rate_max_radps, p_.steering.rate_max_radps);
    target_at_[i] = t_;
  }
  arrival_gap_ = std::min(gap, kTargetRateGapS);
  last_arrival_ = t_;
  active_ = setpoints;
}

void Simulator::command(const WheelStates& setpoints) {
  if (o_.latency_s <= 0.0) {
    set_active(setpoints);
    return;
  }
  queue_.emplace_back(t_ + o_.latency_s, setpoints);
}

Pose2 Simulator::measured_pose() {
  const Pose2 e = error_.sample(t_, rng_);
  return {pose_.x_m + e.x_m, pose_.y_m + e.y_m, wrap_to_pi(pose_.yaw_rad + e.yaw_rad)};
}

WheelAngles Simulator::wheel_angles() const noexcept {
  WheelAngles a{};
  for (std::size_t i = 0; i < 4; ++i) a[i] = actual_[i].angle_rad;
  return a;
}

void Simulator::advance(double until_s) {
  while (t_ + 0.5 * o_.dt_s < until_s) step(o_.dt_s);
}

// One steering axis as the firmware's step planner drives it
// (firmware/core/firmware_core.hpp, StepPlanner): toward the target, which
// moves on at the setpoints' rate until the next one (for at most the gap
// between the last two), at the speed that still stops there
// (target rate + sqrt(2 a d)), braking for the end of the range, within the
// rate limit, the speed changing by at most the acceleration limit.
void Simulator::steer(std::size_t i, double dt) {
  const double rate = p_.steering.rate_max_radps, accel = p_.steering.accel_max_radps2;
  const double ahead = std::min(t_ - target_at_[i], arrival_gap_);
  const double target = std::clamp(active_[i].angle_rad + target_rate_[i] * ahead, p_.steering.angle_min_rad, p_.steering.angle_max_rad);
  const double to_go = target - motor_angle_[i];
  const double moving = ahead < arrival_gap_ ? target_rate_[i] : 0.0;
  double goal = moving + std::copysign(std::sqrt(2.0 * accel * std::abs(to_go)), to_go);
  if (moving != 0.0) {  // braking for the range's end, where a moving target stops
    const double room = moving > 0.0 ? p_.steering.angle_max_rad - motor_angle_[i] : motor_angle_[i] - p_.steering.angle_min_rad;
    const double v_end = std::sqrt(2.0 * accel * std::max(room, 0.0));
    goal = moving > 0.0 ? std::min(goal, v_end) : std::max(goal, -v_end);
  }
  goal = std::clamp(goal, -rate, rate);
  double& v = motor_rate_[i];
  v = std::clamp(goal, v - accel * dt, v + accel * dt);
  double next = motor_angle_[i] + v * dt;
  // Arriving at a still target: stop there (the firmware stops at its step).
  if (moving == 0.0 && (to_go > 0.0) != (target - next > 0.0)) next = target, v = 0.0;
  motor_angle_[i] = next;
  const double half_backlash = 0.5 * p_.steering.backlash_rad;
  double& wheel = actual_[i].angle_rad;
  if (motor_angle_[i] - wheel > half_backlash) wheel = motor_angle_[i] - half_backlash;
  if (wheel - motor_angle_[i] > half_backlash) wheel = motor_angle_[i] + half_backlash;
}

void Simulator::tyre_forces() {
  const Dynamics& d = p_.dynamics;
  const Geometry& g = p_.geometry;
  if (o_.wheels_off_ground || o_.body == BodyModel::kinematic) {
    tyre_ = {};
    return;
  }
  // Loads: the weight's share by the centre of gravity, plus the load
  // transfer of the specific force (acceleration less gravity along the
  // ground) at the centre's height.
  const double normal = d.mass_kg * kGravity * std::cos(o_.side_slope_rad) * std::cos(o_.grade_rad);
  const double front = 0.5 + d.cog_x_m / g.wheelbase_m, left = 0.5 + d.cog_y_m / g.track_m;
  const double to_front = -d.mass_kg * d.cog_height_m * specific_force_.x / g.wheelbase_m;
  const double to_left = -d.mass_kg * d.cog_height_m * specific_force_.y / g.track_m;
  for (Wheel w : kWheels) {
    const std::size_t i = index(w);
    const bool is_front = w == Wheel::fl || w == Wheel::fr, is_left = w == Wheel::fl || w == Wheel::rl;
    TyreState& t = tyre_[i];
    t.load_n = std::max(0.0, normal * (is_front ? front : 1.0 - front) * (is_left ? left : 1.0 - left) +
                                 0.5 * (is_front ? to_front : -to_front) + 0.5 * (is_left ? to_left : -to_left));
    // The contact point's velocity in the wheel's frame.
    const Vec2 vc = nu_.velocity_at(r_[i]);
    const double c = std::cos(actual_[i].angle_rad), s = std::sin(actual_[i].angle_rad);
    const double v_long = c * vc.x + s * vc.y, v_lat = -s * vc.x + c * vc.y;
    const double v_rim = actual_[i].speed_mps;
    t.slip_ratio = (v_rim - v_long) / std::max({std::abs(v_rim), std::abs(v_long), kSlipSpeedFloorMps});
    t.slip_angle_rad = std::atan(v_lat / std::max(std::abs(v_long), kSlipSpeedFloorMps));
    double fx = d.longitudinal_stiffness * t.load_n * t.slip_ratio;
    double fy = -d.cornering_stiffness_per_rad * t.load_n * t.slip_angle_rad;
    const double limit = o_.mu * t.load_n, f = std::hypot(fx, fy);
    t.sliding = f > limit;
    if (t.sliding) fx *= limit / f, fy *= limit / f;
    t.force_long_n = fx;
    t.force_lat_n = fy;
  }
}

// The body's velocity by a semi-implicit step: the tyres' linear range is a
// stiff damper (thousands of N per m/s per wheel near rest), taken
// implicitly, (M + dt D) dnu = dt (F + gravity + Coriolis), with D the
// damping of the linear range (scaled down on the friction circle).
void Simulator::body_step(double dt) {
  const Dynamics& d = p_.dynamics;
  Eigen::Matrix3d D = Eigen::Matrix3d::Zero();
  Eigen::Vector3d F = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < 4; ++i) {
    const TyreState& t = tyre_[i];
    const double c = std::cos(actual_[i].angle_rad), s = std::sin(actual_[i].angle_rad);
    const Vec2 fb{c * t.force_long_n - s * t.force_lat_n, s * t.force_long_n + c * t.force_lat_n};
    F += Eigen::Vector3d(fb.x, fb.y, -r_[i].y * fb.x + r_[i].x * fb.y);
    const Vec2 vc = nu_.velocity_at(r_[i]);
    const double v_long = c * vc.x + s * vc.y;
    const double scale = t.sliding ? o_.mu * t.load_n /
                                         std::max(1e-9, std::hypot(d.longitudinal_stiffness * t.load_n * t.slip_ratio,
                                                                   d.cornering_stiffness_per_rad * t.load_n * t.slip_angle_rad))
                                   : 1.0;
    const double kx =
        scale * d.longitudinal_stiffness * t.load_n / std::max({std::abs(actual_[i].speed_mps), std::abs(v_long), kSlipSpeedFloorMps});
    const double ky = scale * d.cornering_stiffness_per_rad * t.load_n / std::max(std::abs(v_long), kSlipSpeedFloorMps);
    Eigen::Matrix<double, 2, 3> J;
    J << 1.0, 0.0, -r_[i].y, 0.0, 1.0, r_[i].x;
    Eigen::Matrix2d R;
    R << c, -s, s, c;
    const Eigen::Matrix2d K = R * Eigen::Vector2d(kx, ky).asDiagonal() * R.transpose();
    D += J.transpose() * K * J;
  }
  // Gravity along the ground, in the body frame.
  const double gx = -kGravity * std::sin(o_.grade_rad), gy = -kGravity * std::sin(o_.side_slope_rad);
  const double cy = std::cos(pose_.yaw_rad), sy = std::sin(pose_.yaw_rad);
  const Vec2 gb{cy * gx + sy * gy, -sy * gx + cy * gy};
  const double m = d.mass_kg;
  const Eigen::Vector3d rhs =
      dt * (F + Eigen::Vector3d(m * (gb.x + nu_.omega_radps * nu_.vy_mps), m * (gb.y - nu_.omega_radps * nu_.vx_mps), 0.0));
  const Eigen::Matrix3d M = Eigen::Vector3d(m, m, d.yaw_inertia_kgm2).asDiagonal();
  const Eigen::Vector3d dnu = (M + dt * D).ldlt().solve(rhs);
  const Twist2 before = nu_;
  nu_ = {nu_.vx_mps + dnu(0), nu_.vy_mps + dnu(1), nu_.omega_radps + dnu(2)};
  // Specific force (acceleration less gravity) for the next step's loads.
  const Vec2 a{(nu_.vx_mps - before.vx_mps) / dt - before.omega_radps * before.vy_mps,
               (nu_.vy_mps - before.vy_mps) / dt + before.omega_radps * before.vx_mps};
  const double k = 1.0 - std::exp(-dt / kLoadTransferTauS);
  specific_force_ = specific_force_ + ((a - gb) - specific_force_) * k;
  pose_ = integrate(pose_, nu_, dt);
}

void Simulator::step(double dt) {
  // Times compare within half a step: t_ and next_tick_ are sums of many
  // steps and ticks, and a tick a step late measured 11 ms of counts as 10.
  while (!queue_.empty() && queue_.front().first <= t_ + 0.5 * dt) {
    set_active(queue_.front().second);
    queue_.pop_front();
  }
  const double tick = 1.0 / p_.control.tick_hz;
  const bool tick_now = t_ + 0.5 * dt >= next_tick_;
  if (tick_now) next_tick_ += tick;
  const bool ground = !o_.wheels_off_ground && o_.body == BodyModel::tyres;
  // The motor's response mass: full duty from rest gives drive_force_max_n,
  // and unloaded the wheel follows the duty with the profile's time constant.
  const double tau = p_.drive.motor_time_constant_s;
  const double rim_mass = p_.dynamics.drive_force_max_n * tau / p_.drive.max_speed_mps;
  for (std::size_t i = 0; i < 4; ++i) {
    if (o_.perfect_actuators) {
      actual_[i] = active_[i];
      measured_[i] = active_[i].speed_mps;
      wheel_turn_rad_[i] += actual_[i].speed_mps / p_.geometry.wheel_radius_m * dt;
      continue;
    }
    steer(i, dt);
    // Drive: the PID runs once per tick on the encoder's counts.
    if (tick_now) {
      const long long now_counts = static_cast<long long>(std::floor(wheel_turn_rad_[i] * counts_per_rad_));
      measured_[i] = static_cast<double>(now_counts - counts_[i]) / counts_per_rad_ * p_.geometry.wheel_radius_m / tick;
      counts_[i] = now_counts;
      const PidGains& g = p_.control.pid;
      // As the firmware does: the integral restarts when the setpoint comes
      // to zero or reverses (what it held the wheel against has ended).
      const double reference = active_[i].speed_mps;
      if ((reference == 0.0 && last_reference_[i] != 0.0) || reference * last_reference_[i] < 0.0) integral_[i] = 0.0;
      last_reference_[i] = reference;
      const double e = active_[i].speed_mps - measured_[i];
      const double deriv = (e - last_error_[i]) / tick;
      last_error_[i] = e;
      const double limit = g.output_limit;
      const double candidate = integral_[i] + e * tick;
      // Anti-windup: integrate only while the output is not saturated by it.
      const double unsat = g.kp * e + g.ki * candidate + g.kd * deriv;
      if (std::abs(unsat) <= limit) integral_[i] = candidate;
      duty_[i] = std::clamp(g.kp * e + g.ki * integral_[i] + g.kd * deriv, -limit, limit);
    }
    // The hub motor: rim_mass dv/dt = F_max (duty - v / v_max) - F_tyre - F_rolling,
    // implicit in v through the tyre's slip stiffness (stiff near rest).
    double& v = actual_[i].speed_mps;
    if (!ground) {
      v += (duty_[i] * p_.drive.max_speed_mps - v) * (1.0 - std::exp(-dt / tau));
    } else {
      const TyreState& t = tyre_[i];
      const double f_max = p_.dynamics.drive_force_max_n;
      const double rolling = p_.dynamics.rolling_resistance * t.load_n * std::tanh(v / kSlipSpeedFloorMps);
      const Vec2 vc = nu_.velocity_at(r_[i]);
      const double v_long = std::cos(actual_[i].angle_rad) * vc.x + std::sin(actual_[i].angle_rad) * vc.y;
      const double k =
          t.sliding ? 0.0 : p_.dynamics.longitudinal_stiffness * t.load_n / std::max({std::abs(v), std::abs(v_long), kSlipSpeedFloorMps});
      v += dt * (f_max * (duty_[i] - v / p_.drive.max_speed_mps) - t.force_long_n - rolling) /
           (rim_mass + dt * (f_max / p_.drive.max_speed_mps + k));
    }
    wheel_turn_rad_[i] += v / p_.geometry.wheel_radius_m * dt;
  }
  if (o_.wheels_off_ground) {
    // The body stays.
  } else if (o_.body == BodyModel::kinematic) {
    const FkResult fk = fk_.solve(actual_);
    scrub_ = fk.residual_rms_mps;
    nu_ = fk.twist;
    pose_ = integrate(pose_, nu_, dt);
  } else {
    scrub_ = fk_.solve(actual_).residual_rms_mps;
    tyre_forces();  // with the rims' new speeds
    body_step(dt);
  }
  t_ += dt;
}

}  // namespace rowpilot::tracker
