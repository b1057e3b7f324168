#pragma once
// Closed-loop simulator of the 4WIS/4WID robot with its real actuators, in
// simulated time (1 ms steps), deterministic per seed (docs/tracker.md,
// "Simulator"):
//  - steering: each axis as the firmware's step planner drives it (rate and
//    acceleration limited, braking to stop at its target, following a
//    target that moves at the rate of the setpoints); the wheel follows the
//    motor through the worm gear's backlash;
//  - drive: per wheel, a discrete PID at the firmware's tick rate on the
//    encoder's counts (ppr x quadrature x gear per turn, whole counts per
//    tick) driving a hub motor: a first-order response to the duty (the
//    profile's time constant, full duty = the drive's speed limit) loaded by
//    the tyre's longitudinal force and rolling resistance;
//  - latency between a setpoint and the actuators;
//  - body (BodyModel::tyres): planar rigid-body dynamics with mass and yaw
//    inertia; per wheel a longitudinal force from the slip ratio and a
//    lateral force from the slip angle, linear in them and saturating on the
//    friction circle at mu times the wheel's load; loads from the mass, the
//    centre of gravity and the load transfer of the body's acceleration and
//    of the ground's slope (side slope and grade); gravity along the slope.
//    BodyModel::kinematic instead moves the body with the least-squares
//    twist of the wheels (forward kinematics): no slip at all;
//  - the pose the controller sees: the true pose with white noise, or the
//    profile's RTK error model (a Gauss-Markov process, loss of fix).
// Wheel odometry sees the wheels (angles and encoder speeds), not the ground.
// `perfect_actuators` makes the wheels take their setpoints at once (no
// planner, no PID, no quantisation): with the kinematic body and no noise
// the robot then drives the commanded twists exactly.

#include <cstdint>
#include <deque>
#include <optional>
#include <random>

#include "rowpilot/core/geometry.hpp"
#include "rowpilot/tracker/pose_error.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::tracker {

enum class BodyModel { tyres, kinematic };

struct SimOptions {
  double dt_s = 0.001;
  double latency_s = 0.0;  // setpoint to actuators
  BodyModel body = BodyModel::tyres;
  double mu = 0.8;              // the ground's friction coefficient (dry soil; wet about 0.4)
  double side_slope_rad = 0.0;  // the ground rises toward the field's +y by this angle
  double grade_rad = 0.0;       // ... and toward its +x
  PoseErrorKind pose_error = PoseErrorKind::white;
  double pose_noise_m = 0.0;                  // white: sigma of measured x and y
  double heading_noise_rad = 0.0;             // white: sigma of measured heading (rtk: added to the model's)
  std::optional<double> fix_losses_per_hour;  // rtk: instead of the profile's
  bool perfect_actuators = false;
  bool wheels_off_ground = false;  // the paper's bench: wheels spin, the body stays
  std::uint64_t seed = 1;
};

// One wheel's contact with the ground (tyre body model).
struct TyreState {
  double load_n = 0.0;          // Fz
  double slip_ratio = 0.0;      // (rim speed - ground speed along the wheel) / speed
  double slip_angle_rad = 0.0;  // of the contact point's velocity from the wheel's heading
  double force_long_n = 0.0;    // along the wheel (+ pushes the robot the way the wheel points)
  double force_lat_n = 0.0;     // across it (+ to the wheel's left)
  bool sliding = false;         // on the friction circle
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
  // The body's velocity (body frame, at the body origin).
  [[nodiscard]] const Twist2& body_velocity() const noexcept { return nu_; }
  // What the controller sees: the true pose plus the pose error, sampled now.
  [[nodiscard]] Pose2 measured_pose();
  [[nodiscard]] bool rtk_fixed() const noexcept { return error_.fixed(); }
  [[nodiscard]] const WheelStates& wheels() const noexcept { return actual_; }  // actual angle and rim speed
  [[nodiscard]] WheelAngles wheel_angles() const noexcept;
  // Wheel speeds as the firmware measures them (encoder counts over the last tick).
  [[nodiscard]] const WheelArray<double>& measured_speeds_mps() const noexcept { return measured_; }
  [[nodiscard]] const WheelStates& active_setpoints() const noexcept { return active_; }
  [[nodiscard]] double scrub_rms_mps() const noexcept { return scrub_; }
  [[nodiscard]] const WheelArray<TyreState>& tyres() const noexcept { return tyre_; }

 private:
  void step(double dt);
  void steer(std::size_t i, double dt);
  void set_active(const WheelStates& setpoints);
  // Tyre forces for the present state (fills tyre_); returns the
  // generalised force (Fx, Fy, Mz) on the body and the damping matrix of
  // its linear range (for the semi-implicit step).
  void tyre_forces();
  void body_step(double dt);

  VehicleProfile p_;
  SimOptions o_;
  ForwardKinematics fk_;
  std::mt19937_64 rng_;
  PoseErrorProcess error_;
  double t_ = 0.0;
  Pose2 pose_;
  Twist2 nu_{};
  Vec2 specific_force_{};                             // body frame, low-passed: drives the load transfer
  std::deque<std::pair<double, WheelStates>> queue_;  // (apply at, setpoints)
  WheelStates active_{};
  WheelStates actual_{};
  WheelArray<double> motor_angle_{};  // steering, motor side of the backlash
  WheelArray<double> motor_rate_{};
  WheelArray<double> target_rate_{};  // the setpoints' rate, as the planner estimates it
  WheelArray<double> target_at_{};    // when the active setpoint arrived
  double last_arrival_ = -1.0;
  double arrival_gap_ = 0.0;
  WheelArray<double> integral_{};
  WheelArray<double> last_reference_{};
  WheelArray<double> last_error_{};
  WheelArray<double> duty_{};
  WheelArray<double> wheel_turn_rad_{};  // integrated wheel rotation, for the encoder
  WheelArray<long long> counts_{};
  WheelArray<double> measured_{};
  WheelArray<TyreState> tyre_{};
  WheelArray<Vec2> r_{};
  double next_tick_ = 0.0;
  double counts_per_rad_ = 0.0;
  double scrub_ = 0.0;
};

}  // namespace rowpilot::tracker
