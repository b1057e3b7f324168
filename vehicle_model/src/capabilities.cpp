#include "rowpilot/vehicle_model/capabilities.hpp"

#include <algorithm>
#include <cmath>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/steering_mode.hpp"

namespace rowpilot {
namespace {

// End of the feasible interval that starts at 0: feasible holds on [0, x*] and
// fails just above it. Feasibility need not be monotone further out (a
// counter-phase turn whose ICR falls between the wheels is feasible again with
// flipped wheels), so a coarse scan finds the first failure and bisection
// refines it. Returns 0 when feasible(0) already fails, hi when nothing fails.
template <typename Feasible>
double feasible_limit(double hi, Feasible feasible) {
  if (!feasible(0.0)) return 0.0;
  constexpr int kScanSteps = 2000;
  double lo = 0.0;
  for (int k = 1; k <= kScanSteps; ++k) {
    const double x = hi * k / kScanSteps;
    if (!feasible(x)) {
      double bad = x;
      for (int i = 0; i < 50; ++i) {
        const double mid = 0.5 * (lo + bad);
        (feasible(mid) ? lo : bad) = mid;
      }
      return lo;
    }
    lo = x;
  }
  return hi;
}

}  // namespace

Capabilities capabilities(const VehicleProfile& profile) {
  const InverseKinematics ik(profile);
  const Geometry& g = profile.geometry;
  const WheelAngles straight{};
  // A slow probe speed keeps the wheel-speed limit out of the question.
  constexpr double kProbeSpeedMps = 1e-3;
  const auto feasible = [&](const ModeCommand& command) {
    const auto twist = to_twist(command, g);
    return twist && ik.solve(*twist, straight).ok();
  };
  const double almost_right_angle = 0.5 * kPi - 1e-6;

  Capabilities c;
  c.max_delta_front_counter_phase_rad = feasible_limit(almost_right_angle, [&](double d) {
    return feasible(CounterPhase{kProbeSpeedMps, d}) && feasible(CounterPhase{kProbeSpeedMps, -d});
  });
  c.min_radius_counter_phase_m = 0.5 * g.wheelbase_m / std::tan(c.max_delta_front_counter_phase_rad);

  c.max_delta_front_ackermann_rad = feasible_limit(almost_right_angle, [&](double d) {
    return feasible(FrontAckermann{kProbeSpeedMps, d}) && feasible(FrontAckermann{kProbeSpeedMps, -d});
  });
  const double icr_lateral = g.wheelbase_m / std::tan(c.max_delta_front_ackermann_rad);
  c.min_radius_ackermann_m = std::hypot(0.5 * g.wheelbase_m, icr_lateral);

  c.max_crab_rad = feasible_limit(kPi, [&](double b) { return feasible(Crab{kProbeSpeedMps, b}) && feasible(Crab{kProbeSpeedMps, -b}); });
  c.can_pivot = feasible(Pivot{kProbeSpeedMps}) && feasible(Pivot{-kProbeSpeedMps});
  return c;
}

double steering_move_time_s(const SteeringLimits& limits, double delta_rad) noexcept {
  const double d = std::abs(delta_rad);
  const double r = limits.rate_max_radps;
  const double a = limits.accel_max_radps2;
  // Accelerating to the rate limit and back takes r^2 / a of angle.
  if (d >= r * r / a) return d / r + r / a;
  return 2.0 * std::sqrt(d / a);
}

double pivot_yaw_accel_radps2(const VehicleProfile& profile) noexcept {
  double reach = 0.0;
  for (Wheel w : kWheels) reach = std::max(reach, profile.geometry.wheel_position(w).norm());
  return profile.drive.max_accel_mps2 / reach;
}

}  // namespace rowpilot
