#pragma once
// What a profile can do, derived through the exact kinematics rather than read
// from the file: the tightest counter-phase and Ackermann turns the steering
// range allows, the widest crab angle, whether it can pivot, and how long the
// steering takes to move. The planner uses these for its motion model.

#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot {

struct Capabilities {
  double max_delta_front_counter_phase_rad = 0.0;  // largest |delta_front| feasible both ways
  double min_radius_counter_phase_m = 0.0;         // of the body origin at that angle
  double max_delta_front_ackermann_rad = 0.0;
  double min_radius_ackermann_m = 0.0;  // of the body origin
  double max_crab_rad = 0.0;            // largest |crab angle| reachable continuously from 0, both ways
  bool can_pivot = false;               // every wheel can take its tangent direction about the body origin
};

[[nodiscard]] Capabilities capabilities(const VehicleProfile& profile);

// Shortest time to turn a wheel by |delta_rad| from rest to rest under the
// steering rate and acceleration limits (trapezoidal or triangular profile).
// Backlash is not included.
// The yaw acceleration of a pivot: the drive's acceleration limit at the
// wheel farthest from the body origin, rad/s^2. Planner, smoother and tracker
// time every turn on the spot with it.
[[nodiscard]] double pivot_yaw_accel_radps2(const VehicleProfile& profile) noexcept;

[[nodiscard]] double steering_move_time_s(const SteeringLimits& limits, double delta_rad) noexcept;

}  // namespace rowpilot
