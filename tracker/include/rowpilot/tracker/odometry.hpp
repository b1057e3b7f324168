#pragma once
// Dead reckoning from the wheels: each measurement's body twist by least
// squares over the four wheels' angles and rim speeds (forward kinematics),
// integrated over the time since the previous one. It sees what the wheels
// did (the firmware's lag, the steering's rate limit, a wheel short of its
// setpoint), not what the ground did (slip): an external pose is better when
// there is one.

#include "rowpilot/core/geometry.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::tracker {

class WheelOdometry {
 public:
  WheelOdometry(const Geometry& geometry, const Pose2& start) : fk_(geometry), pose_(start) {}

  // The wheels as measured at t_s (any clock in seconds). The first
  // measurement only starts the clock; one whose time goes backwards or jumps
  // by more than max_gap_s (a firmware that rebooted) restarts it.
  void update(const WheelStates& measured, double t_s, double max_gap_s = 0.5) noexcept {
    const FkResult fk = fk_.solve(measured);
    scrub_mps_ = fk.residual_rms_mps;
    if (started_ && t_s > last_t_s_ && t_s - last_t_s_ <= max_gap_s && fk.twist.is_finite()) {
      pose_ = integrate(pose_, fk.twist, t_s - last_t_s_);
      distance_m_ += std::hypot(fk.twist.vx_mps, fk.twist.vy_mps) * (t_s - last_t_s_);
      turned_rad_ += std::abs(fk.twist.omega_radps) * (t_s - last_t_s_);
    }
    started_ = true;
    last_t_s_ = t_s;
    twist_ = fk.twist;
  }

  // An external fix (GNSS): the pose continues from here.
  void reset(const Pose2& pose) noexcept { pose_ = pose; }

  [[nodiscard]] const Pose2& pose() const noexcept { return pose_; }
  [[nodiscard]] const Twist2& twist() const noexcept { return twist_; }
  [[nodiscard]] double distance_m() const noexcept { return distance_m_; }
  // How far the body has turned, either way, since the start (rad).
  [[nodiscard]] double turned_rad() const noexcept { return turned_rad_; }
  // How far the four wheels disagree with any rigid-body motion (scrub), RMS m/s.
  [[nodiscard]] double scrub_rms_mps() const noexcept { return scrub_mps_; }

 private:
  ForwardKinematics fk_;
  Pose2 pose_;
  Twist2 twist_{};
  bool started_ = false;
  double last_t_s_ = 0.0;
  double distance_m_ = 0.0;
  double turned_rad_ = 0.0;
  double scrub_mps_ = 0.0;
};

}  // namespace rowpilot::tracker
