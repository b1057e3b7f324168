#pragma once
// Independent checks of a run's setpoints against the vehicle's actuators,
// from the log alone (not from the envelope that made them): every wheel's
// steering angle in range, its rate and its change of rate per step within
// the steering's limits, its rim speed within the drive's limit and its
// change per step within the drive's acceleration (or braking) limit.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "rowpilot/tracker/run.hpp"

namespace rowpilot::tracker::checks {

// A relative tolerance for round-off only.
inline constexpr double kActuatorTol = 1e-9;

inline testing::AssertionResult SetpointsWithinActuators(const RunResult& r, const VehicleProfile& p, double dt_s) {
  const SteeringLimits& s = p.steering;
  const double speed_step = std::max(p.drive.max_accel_mps2, p.drive.brake_decel_mps2) * dt_s;
  WheelStates last{};         // the tracker starts from the wheels at rest, straight
  WheelArray<double> rate{};  // and not turning
  for (std::size_t k = 0; k < r.log.size(); ++k) {
    const WheelStates& sp = r.log[k].setpoints;
    for (std::size_t i = 0; i < 4; ++i) {
      const double a = sp[i].angle_rad, v = sp[i].speed_mps;
      const double q = (a - last[i].angle_rad) / dt_s;
      const auto fail = [&](const char* what, double value, double limit) {
        return testing::AssertionFailure() << "step " << k << " (t " << r.log[k].t_s << " s, " << to_string(r.log[k].phase) << ") wheel "
                                           << i << ": " << what << " " << value << " beyond " << limit;
      };
      if (a < s.angle_min_rad - kActuatorTol || a > s.angle_max_rad + kActuatorTol) return fail("angle", a, s.angle_max_rad);
      if (std::abs(q) > s.rate_max_radps * (1 + kActuatorTol) + kActuatorTol) return fail("steering rate", q, s.rate_max_radps);
      if (std::abs(q - rate[i]) / dt_s > s.accel_max_radps2 * (1 + 1e-6) + 1e-6)
        return fail("steering acceleration", (q - rate[i]) / dt_s, s.accel_max_radps2);
      if (std::abs(v) > p.drive.max_speed_mps * (1 + kActuatorTol)) return fail("wheel speed", v, p.drive.max_speed_mps);
      if (std::abs(v - last[i].speed_mps) > speed_step * (1 + 1e-6) + 1e-9)
        return fail("wheel speed change", v - last[i].speed_mps, speed_step);
      rate[i] = q;
    }
    last = sp;
  }
  return testing::AssertionSuccess();
}

}  // namespace rowpilot::tracker::checks
