#pragma once
// Exact 4WIS kinematics by the rigid-body rule v_i = v + omega x r_i
// (docs/kinematics.md). Inverse: body twist -> four wheel setpoints that do not
// scrub. Forward: four measured wheel states -> least-squares twist and the
// residual that no rigid motion explains (slip or scrub).
//
// Neither throws: both run inside control loops and report through a status.

#include <Eigen/Core>
#include <string>

#include "rowpilot/core/geometry.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot {

// A wheel's steering angle (CCW from the body x axis, left is +) and its signed
// rim speed along the direction the angle points (+ rolls forward along it).
struct WheelState {
  double angle_rad = 0.0;
  double speed_mps = 0.0;
};

using WheelStates = WheelArray<WheelState>;
using WheelAngles = WheelArray<double>;

// The steering angles of a set of wheel states.
[[nodiscard]] constexpr WheelAngles angles_of(const WheelStates& w) noexcept {
  return {w[0].angle_rad, w[1].angle_rad, w[2].angle_rad, w[3].angle_rad};
}

enum class IkStatus {
  ok,
  angle_out_of_range,  // a wheel's direction, flipped or not, lies outside the steering range
  non_finite_input,    // NaN or infinity in the twist or the current angles
};

struct IkResult {
  IkStatus status = IkStatus::ok;
  // On success the setpoints; on failure the safe stop: current angles, zero speed.
  WheelStates wheels{};
  // The twist the setpoints realise: the command scaled by speed_scale.
  Twist2 twist{};
  // 1 when no wheel exceeds drive.max_speed_mps; otherwise the factor (< 1) that
  // brought the fastest wheel to the limit. The whole twist is scaled, so the
  // path's geometry (the ICR) is kept.
  double speed_scale = 1.0;
  // Which wheels were flipped by pi (angle + pi, speed reversed) to stay in range.
  WheelArray<bool> flipped{};
  // For angle_out_of_range: the first wheel that failed and the direction it needed.
  Wheel failed_wheel = Wheel::fl;
  double required_angle_rad = 0.0;

  [[nodiscard]] bool ok() const noexcept { return status == IkStatus::ok; }
};

// Human-readable reason for a failed result, e.g.
// "wheel fl must point at 95.0 deg (or -85.0 deg reversed); the steering range is [-60.0, 60.0] deg".
[[nodiscard]] std::string describe_failure(const IkResult& result, const SteeringLimits& limits);

// Below this rim speed a wheel is at rest and keeps its current angle.
inline constexpr double kWheelAtRestMps = 1e-9;

class InverseKinematics {
 public:
  explicit InverseKinematics(const VehicleProfile& profile) noexcept;

  // current_angles_rad: the wheels' present angles. A wheel that may point
  // either way (both the direction and its flip are in range) takes the one
  // nearer its current angle; a wheel at rest keeps its current angle.
  [[nodiscard]] IkResult solve(const Twist2& twist, const WheelAngles& current_angles_rad) const noexcept;

  [[nodiscard]] const WheelArray<Vec2>& wheel_positions() const noexcept { return positions_m_; }

 private:
  WheelArray<Vec2> positions_m_{};
  double angle_min_rad_ = 0.0;
  double angle_max_rad_ = 0.0;
  double max_speed_mps_ = 0.0;
};

struct FkResult {
  Twist2 twist{};                     // least-squares body twist
  WheelArray<double> residual_mps{};  // |measured - rigid| wheel velocity, per wheel
  double residual_rms_mps = 0.0;      // slip/scrub indicator: 0 for a rigid motion
};

class ForwardKinematics {
 public:
  explicit ForwardKinematics(const Geometry& geometry);

  // Each wheel measures the velocity vector speed * (cos angle, sin angle) of its
  // contact point; the twist minimises the sum of squared differences to
  // v + omega x r_i over the eight components.
  [[nodiscard]] FkResult solve(const WheelStates& measured) const noexcept;

 private:
  WheelArray<Vec2> positions_m_{};
  Eigen::Matrix<double, 3, 8> pseudo_inverse_;
};

}  // namespace rowpilot
