#pragma once
// The actuator envelope: where the four wheels can be commanded at the next
// control tick, given the setpoints sent before. Every setpoint the tracker
// sends comes from here, so none asks for more than the robot has:
//  - steering: each wheel's angle moves by at most the profile's rate, its
//    rate changes by at most the profile's acceleration, per tick, and it
//    can always stop inside the steering range (it brakes before an end);
//  - drive: each wheel's rim speed changes by at most the drive's
//    acceleration per tick (braking: the larger of it and brake_decel) and
//    stays within the drive's speed limit.
// The slow worm-gear steering (90 deg/s, 360 deg/s^2 on the prototype) makes
// the steering bands narrow: 1.8 deg of travel and 0.14 deg of change of
// travel per 20 ms tick.
//
// realise() turns a body twist a controller asks for into setpoints inside
// the envelope: the rigid twist (no wheel scrubs) nearest the desired one
// whose four wheel states all lie in their bands, a quadratic programme in
// (vx, vy, omega) (docs/tracker.md, "The actuator envelope"). When no rigid
// twist fits (four bands a rigid motion cannot meet at once) and the wheels
// can stand, they stand and steer toward the desired; moving, each wheel is
// set to the point of its band nearest the rigid twist that best fits the
// bands, and the result says so.

#include <cstddef>
#include <optional>

#include "rowpilot/core/geometry.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::tracker {

// One wheel's reachable set at the next tick.
struct WheelBand {
  double angle_lo_rad = 0.0;  // steering angle, within the range
  double angle_hi_rad = 0.0;
  double speed_lo_mps = 0.0;  // signed rim speed
  double speed_hi_mps = 0.0;
};

struct Realised {
  Twist2 wish{};  // the twist asked for
  WheelStates setpoints{};
  Twist2 twist{};        // the rigid twist the setpoints realise (rigid only)
  bool changed = false;  // the desired twist did not fit and was moved into the envelope
  bool rigid = true;     // false: no rigid twist fitted; the wheels were set one by one
};

class ActuatorEnvelope {
 public:
  // dt_s: the control period. Throws rowpilot::Error (bad_input) unless in (0, 1] s.
  ActuatorEnvelope(const VehicleProfile& profile, double dt_s);

  // The wheels as they are now, at rest (zero steering rates).
  void reset(const WheelStates& wheels) noexcept;
  // Records the setpoints that were sent: they become the previous tick.
  // `wish`: the twist they were realised for, if any (realise() then takes
  // the rate at which each wheel's wished angle moves as the rate of the
  // target it must not overshoot).
  void commit(const WheelStates& sent, const std::optional<Twist2>& wish = std::nullopt) noexcept;

  [[nodiscard]] const WheelArray<WheelBand>& bands() const noexcept { return bands_; }
  [[nodiscard]] const WheelStates& last() const noexcept { return last_; }
  // Each wheel's steering rate over the last tick, rad/s.
  [[nodiscard]] const WheelArray<double>& steer_rates_radps() const noexcept { return rate_; }
  [[nodiscard]] double dt_s() const noexcept { return dt_; }
  [[nodiscard]] const WheelArray<Vec2>& wheel_positions() const noexcept { return r_; }
  // Every wheel at rest: zero speed and zero steering rate.
  [[nodiscard]] bool at_rest() const noexcept;

  // Whether setpoints lie in the bands (to a numerical tolerance).
  [[nodiscard]] bool admits(const WheelStates& setpoints) const noexcept;

  // The setpoints for a desired body twist (see above). Never throws; a
  // non-finite twist is treated as a stop. `front_only`: the rear wheels
  // held straight (or as near straight as their bands allow), as a
  // front-steered vehicle drives.
  [[nodiscard]] Realised realise(const Twist2& desired, bool front_only = false) const noexcept;
  // At rest or coming to rest: every wheel's speed toward 0 as fast as the
  // drive allows, and its angle toward `target` on the fastest profile the
  // steering allows that arrives with zero rate (a re-steer).
  [[nodiscard]] WheelStates steer_toward(const WheelAngles& target) const noexcept;
  // Everything to rest as fast as allowed: speeds toward 0, steering rates toward 0.
  [[nodiscard]] WheelStates brake() const noexcept;

 private:
  void update_bands() noexcept;
  [[nodiscard]] double speed_toward(std::size_t i, double target_mps) const noexcept;
  [[nodiscard]] double angle_toward(std::size_t i, double target_rad) const noexcept;

  ForwardKinematics fk_;
  WheelArray<Vec2> r_{};
  double dt_;
  double rate_max_, accel_max_, angle_min_, angle_max_;
  double speed_max_, wheel_accel_, wheel_decel_;
  WheelStates last_{};
  WheelArray<double> rate_{};
  std::optional<WheelArray<double>> wish_angle_;  // each wheel's angle for the last wish
  WheelArray<WheelBand> bands_{};
};

}  // namespace rowpilot::tracker
