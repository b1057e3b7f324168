#include "rowpilot/vehicle_model/kinematics.hpp"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot {
namespace {

WheelArray<Vec2> positions_of(const Geometry& g) noexcept {
  WheelArray<Vec2> r{};
  for (Wheel w : kWheels) r[index(w)] = g.wheel_position(w);
  return r;
}

bool all_finite(const WheelAngles& a) noexcept {
  return std::all_of(a.begin(), a.end(), [](double x) { return std::isfinite(x); });
}

}  // namespace

std::string describe_failure(const IkResult& result, const SteeringLimits& limits) {
  switch (result.status) {
    case IkStatus::ok:
      return "ok";
    case IkStatus::non_finite_input:
      return "the command or the current wheel angles are not finite (NaN or infinity)";
    case IkStatus::angle_out_of_range: {
      const double a = result.required_angle_rad;
      return std::string("wheel ") + wheel_name(result.failed_wheel) + " must point at " + fixed(rad_to_deg(a), 1) + " deg (or " +
             fixed(rad_to_deg(opposite_direction(a)), 1) + " deg reversed); the steering range is [" +
             fixed(rad_to_deg(limits.angle_min_rad), 1) + ", " + fixed(rad_to_deg(limits.angle_max_rad), 1) + "] deg";
    }
  }
  return "unknown";
}

InverseKinematics::InverseKinematics(const VehicleProfile& profile) noexcept
    : positions_m_(positions_of(profile.geometry)),
      angle_min_rad_(profile.steering.angle_min_rad),
      angle_max_rad_(profile.steering.angle_max_rad),
      max_speed_mps_(profile.drive.max_speed_mps) {}

IkResult InverseKinematics::solve(const Twist2& twist, const WheelAngles& current_angles_rad) const noexcept {
  IkResult result;
  for (Wheel w : kWheels) result.wheels[index(w)] = {current_angles_rad[index(w)], 0.0};
  if (!twist.is_finite() || !all_finite(current_angles_rad)) {
    result.status = IkStatus::non_finite_input;
    return result;
  }
  // A tolerance at the range ends so that a command exactly at a limit, after
  // round-off through tan/atan2, is not refused.
  constexpr double kAngleTolRad = 1e-9;
  const auto in_range = [&](double a) { return a >= angle_min_rad_ - kAngleTolRad && a <= angle_max_rad_ + kAngleTolRad; };

  // First the four directions, with no branch between them, so that the four
  // atan calls (most of the cost) overlap; then the decisions per wheel.
  WheelArray<double> forward_rad{}, speed_mps{};
  for (std::size_t i = 0; i < 4; ++i) {
    const Vec2 v = twist.velocity_at(positions_m_[i]);  // v + omega x r_i
    forward_rad[i] = direction_of(v.y, v.x);
    speed_mps[i] = std::sqrt(v.x * v.x + v.y * v.y);
  }
  // A finite twist so large that a square overflows: its speeds again without
  // the overflow (hypot), and one no double holds is not a command.
  for (std::size_t i = 0; i < 4; ++i) {
    if (std::isfinite(speed_mps[i])) continue;
    const Vec2 v = twist.velocity_at(positions_m_[i]);
    speed_mps[i] = std::hypot(v.x, v.y);
    if (!std::isfinite(speed_mps[i])) {
      result.status = IkStatus::non_finite_input;
      return result;
    }
  }

  double fastest_mps = 0.0;
  for (Wheel w : kWheels) {
    const std::size_t i = index(w);
    const double speed = speed_mps[i];
    if (speed < kWheelAtRestMps) continue;  // keeps its current angle
    const double forward = forward_rad[i];
    const double reversed = opposite_direction(forward);
    const bool forward_ok = in_range(forward);
    const bool reversed_ok = in_range(reversed);
    if (!forward_ok && !reversed_ok) {
      result.status = IkStatus::angle_out_of_range;
      result.failed_wheel = w;
      result.required_angle_rad = forward;
      for (Wheel k : kWheels) result.wheels[index(k)] = {current_angles_rad[index(k)], 0.0};
      return result;
    }
    bool flip = !forward_ok;
    if (forward_ok && reversed_ok) {
      const double current = current_angles_rad[i];
      flip = std::abs(angle_diff(reversed, current)) < std::abs(angle_diff(forward, current));
    }
    result.flipped[i] = flip;
    result.wheels[i] = flip ? WheelState{reversed, -speed} : WheelState{forward, speed};
    fastest_mps = std::max(fastest_mps, speed);
  }
  result.twist = twist;
  if (fastest_mps > max_speed_mps_) {
    result.speed_scale = max_speed_mps_ / fastest_mps;
    result.twist = twist.scaled(result.speed_scale);
    for (WheelState& s : result.wheels) s.speed_mps *= result.speed_scale;
  }
  return result;
}

ForwardKinematics::ForwardKinematics(const Geometry& geometry) : positions_m_(positions_of(geometry)) {
  // Rows 2i and 2i+1: the x and y velocity of wheel i as a linear function of (vx, vy, omega).
  Eigen::Matrix<double, 8, 3> A;
  for (std::size_t i = 0; i < 4; ++i) {
    const Vec2 r = positions_m_[i];
    const auto row = static_cast<Eigen::Index>(2 * i);
    A.row(row) << 1.0, 0.0, -r.y;
    A.row(row + 1) << 0.0, 1.0, r.x;
  }
  pseudo_inverse_ = A.completeOrthogonalDecomposition().pseudoInverse();
}

FkResult ForwardKinematics::solve(const WheelStates& measured) const noexcept {
  Eigen::Matrix<double, 8, 1> b;
  for (std::size_t i = 0; i < 4; ++i) {
    const auto row = static_cast<Eigen::Index>(2 * i);
    b(row) = measured[i].speed_mps * std::cos(measured[i].angle_rad);
    b(row + 1) = measured[i].speed_mps * std::sin(measured[i].angle_rad);
  }
  const Eigen::Vector3d x = pseudo_inverse_ * b;
  FkResult result;
  result.twist = {x(0), x(1), x(2)};
  double sum_sq = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    const Vec2 rigid = result.twist.velocity_at(positions_m_[i]);
    const auto row = static_cast<Eigen::Index>(2 * i);
    const Vec2 err{b(row) - rigid.x, b(row + 1) - rigid.y};
    result.residual_mps[i] = err.norm();
    sum_sq += err.dot(err);
  }
  result.residual_rms_mps = std::sqrt(sum_sq / 4.0);
  return result;
}

}  // namespace rowpilot
