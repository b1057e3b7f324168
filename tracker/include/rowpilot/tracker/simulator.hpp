#pragma once
// Closed-loop simulator of the 4WIS/4WID robot with its real actuators, in
// simulated time (1 ms steps), deterministic per seed:
//  - steering: each wheel turns toward its setpoint at the profile's rate
//    through the worm gear's backlash (the wheel lags the motor by up to the
//    dead band);
//  - drive: per wheel, a discrete PID at the firmware's tick rate on the
//    encoder's counts (ppr x quadrature x gear per turn, whole counts per
//    tick), driving a first-order motor (time constant, full-duty speed =
//    the drive's speed limit), as in the paper's Simulink model;
//  - latency between a setpoint and the actuators;
//  - the body moves with the least-squares twist of the wheels' actual
//    states (forward kinematics), less longitudinal slip, plus lateral slip;
//  - the pose the controller sees carries RTK-like noise.
// `perfect_actuators` makes the wheels take their setpoints at once (no
// PID, no quantisation): with no noise and no slip the robot then drives
// the commanded twists exactly.

#include <cstdint>
#include <deque>
#include <random>

#include "rowpilot/core/geometry.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::tracker {

struct SimOptions {
  double dt_s = 0.001;
  double latency_s = 0.0;           // setpoint to actuators
  double pose_noise_m = 0.0;        // sigma of measured x and y
  double heading_noise_rad = 0.0;   // sigma of measured heading
  double slip_longitudinal = 0.0;   // fraction of the wheels' speed the body loses
  double slip_lateral = 0.0;        // sideways drift per unit of forward speed (a side slope)
  bool perfect_actuators = false;
  bool wheels_off_ground = false;   // the paper's bench: wheels spin, the body stays
  std::uint64_t seed = 1;
};

class Simulator {
 public:
  Simulator(const VehicleProfile& profile, const SimOptions& options, const Pose2& start);

  // Setpoints from the controller at the current time; they reach the
  // actuators after the latency.
  void command(const WheelStates& setpoints);
  // Integrates to `until_s`.
  void advance(double until_s);

  [[nodiscard]] double time_s() const noexcept { return t_; }
  [[nodiscard]] const Pose2& true_pose() const noexcept { return pose_; }
  // What the controller sees: the true pose plus noise (a new draw per call).
  [[nodiscard]] Pose2 measured_pose();
  [[nodiscard]] const WheelStates& wheels() const noexcept { return actual_; }  // actual angle and rim speed
  [[nodiscard]] WheelAngles wheel_angles() const noexcept;
  // Wheel speeds as the firmware measures them (encoder counts over the last tick).
  [[nodiscard]] const WheelArray<double>& measured_speeds_mps() const noexcept { return measured_; }
  [[nodiscard]] const WheelStates& active_setpoints() const noexcept { return active_; }
  [[nodiscard]] double scrub_rms_mps() const noexcept { return scrub_; }

 private:
  void step(double dt);
  VehicleProfile p_;
  SimOptions o_;
  ForwardKinematics fk_;
  std::mt19937_64 rng_;
  double t_ = 0.0;
  Pose2 pose_;
  std::deque<std::pair<double, WheelStates>> queue_;  // (apply at, setpoints)
  WheelStates active_{};
  WheelStates actual_{};
  WheelArray<double> motor_angle_{};  // steering, motor side of the backlash
  WheelArray<double> integral_{};
  WheelArray<double> last_error_{};
  WheelArray<double> duty_{};
  WheelArray<double> wheel_turn_rad_{};  // integrated wheel rotation, for the encoder
  WheelArray<long long> counts_{};
  WheelArray<double> measured_{};
  double next_tick_ = 0.0;
  double counts_per_rad_ = 0.0;
  double scrub_ = 0.0;
};

}  // namespace rowpilot::tracker
