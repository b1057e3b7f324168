#include "rowpilot/tracker/simulator.hpp"

#include <algorithm>
#include <cmath>

#include "rowpilot/core/angles.hpp"

namespace rowpilot::tracker {

Simulator::Simulator(const VehicleProfile& profile, const SimOptions& options, const Pose2& start)
    : p_(profile),
      o_(options),
      fk_(profile.geometry),
      rng_(options.seed),
      pose_(start),
      counts_per_rad_(profile.encoder.ppr * profile.encoder.quadrature * profile.encoder.gear_ratio / (2.0 * kPi)) {}

void Simulator::command(const WheelStates& setpoints) {
  if (o_.latency_s <= 0.0) {
    active_ = setpoints;
    return;
  }
  queue_.emplace_back(t_ + o_.latency_s, setpoints);
}

Pose2 Simulator::measured_pose() {
  std::normal_distribution<double> n(0.0, 1.0);
  return {pose_.x_m + o_.pose_noise_m * n(rng_), pose_.y_m + o_.pose_noise_m * n(rng_),
          wrap_to_pi(pose_.yaw_rad + o_.heading_noise_rad * n(rng_))};
}

WheelAngles Simulator::wheel_angles() const noexcept {
  WheelAngles a{};
  for (std::size_t i = 0; i < 4; ++i) a[i] = actual_[i].angle_rad;
  return a;
}

void Simulator::advance(double until_s) {
  while (t_ + 0.5 * o_.dt_s < until_s) step(o_.dt_s);
}

void Simulator::step(double dt) {
  // Times compare within half a step: t_ and next_tick_ are sums of many
  // steps and ticks, and a tick a step late measured 11 ms of counts as 10.
  while (!queue_.empty() && queue_.front().first <= t_ + 0.5 * dt) {
    active_ = queue_.front().second;
    queue_.pop_front();
  }
  const double rate = p_.steering.rate_max_radps;
  const double half_backlash = 0.5 * p_.steering.backlash_rad;
  const double tick = 1.0 / p_.control.tick_hz;
  const bool tick_now = t_ + 0.5 * dt >= next_tick_;
  if (tick_now) next_tick_ += tick;
  for (std::size_t i = 0; i < 4; ++i) {
    if (o_.perfect_actuators) {
      actual_[i] = active_[i];
      measured_[i] = active_[i].speed_mps;
      continue;
    }
    // Steering: the motor turns at the rate limit; the wheel follows it through the backlash.
    const double err = active_[i].angle_rad - motor_angle_[i];
    motor_angle_[i] += std::clamp(err, -rate * dt, rate * dt);
    double& wheel = actual_[i].angle_rad;
    if (motor_angle_[i] - wheel > half_backlash) wheel = motor_angle_[i] - half_backlash;
    if (wheel - motor_angle_[i] > half_backlash) wheel = motor_angle_[i] + half_backlash;
    // Drive: the PID runs once per tick on the encoder's counts.
    if (tick_now) {
      const long long now_counts = static_cast<long long>(std::floor(wheel_turn_rad_[i] * counts_per_rad_));
      measured_[i] = static_cast<double>(now_counts - counts_[i]) / counts_per_rad_ * p_.geometry.wheel_radius_m / tick;
      counts_[i] = now_counts;
      const PidGains& g = p_.control.pid;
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
    // First-order motor: full duty drives the wheel at the drive's speed limit.
    const double v_target = duty_[i] * p_.drive.max_speed_mps;
    actual_[i].speed_mps += (v_target - actual_[i].speed_mps) * (1.0 - std::exp(-dt / p_.drive.motor_time_constant_s));
    wheel_turn_rad_[i] += actual_[i].speed_mps / p_.geometry.wheel_radius_m * dt;
  }
  if (o_.perfect_actuators) {
    for (std::size_t i = 0; i < 4; ++i) wheel_turn_rad_[i] += actual_[i].speed_mps / p_.geometry.wheel_radius_m * dt;
  }
  if (!o_.wheels_off_ground) {
    const FkResult fk = fk_.solve(actual_);
    scrub_ = fk.residual_rms_mps;
    Twist2 tw = fk.twist;
    tw.vx_mps *= 1.0 - o_.slip_longitudinal;
    tw.vy_mps = tw.vy_mps * (1.0 - o_.slip_longitudinal) + o_.slip_lateral * tw.vx_mps;
    pose_ = integrate(pose_, tw, dt);
  }
  t_ += dt;
}

}  // namespace rowpilot::tracker
