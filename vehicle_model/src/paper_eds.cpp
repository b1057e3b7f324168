#include "rowpilot/vehicle_model/paper_eds.hpp"

#include <cmath>
#include <limits>

#include "rowpilot/core/angles.hpp"

namespace rowpilot {

std::optional<PaperEdsResult> paper_eds(const Geometry& geometry, double V_mps, double delta_front_rad, double delta_rear_rad) noexcept {
  const double L = geometry.wheelbase_m;
  const double W = geometry.track_m;
  const auto axle_ok = [](double a) { return std::isfinite(a) && std::abs(a) < 0.5 * kPi - 1e-9; };
  if (!std::isfinite(V_mps) || !axle_ok(delta_front_rad) || !axle_ok(delta_rear_rad)) return std::nullopt;

  PaperEdsResult out;
  if (delta_front_rad == 0.0 && delta_rear_rad == 0.0) {
    // Straight: eq. (1) gives R1 = infinity and eq. (4) tends to 1 for every wheel.
    for (WheelState& w : out.wheels) w = {0.0, V_mps};
    out.C1_m = out.C2_m = 0.5 * L;
    out.R1_m = std::numeric_limits<double>::infinity();
    return out;
  }
  const double tan_rear = std::tan(delta_rear_rad);
  // delta_rear = 0 makes c infinite; delta_front = 0 makes R1 = C1 / tan(0) = 0 / 0.
  if (tan_rear == 0.0 || delta_front_rad == 0.0) return std::nullopt;
  // Eq. (1).
  const double c = std::tan(delta_front_rad) / tan_rear;
  if (std::abs(1.0 + c) < 1e-12) return std::nullopt;
  const double C1 = L * c / (1.0 + c);
  const double C2 = L - C1;
  const double R1 = C1 / std::tan(delta_front_rad);
  // Eq. (2): the upper sign of -/+ belongs to the left wheel.
  const double delta_fl = std::atan(C1 / (R1 - 0.5 * W));
  const double delta_fr = std::atan(C1 / (R1 + 0.5 * W));
  const double delta_rl = -std::atan(C2 / (R1 - 0.5 * W));
  const double delta_rr = -std::atan(C2 / (R1 + 0.5 * W));
  // Eq. (3).
  const double R_front = C1 / std::sin(delta_front_rad);
  const double R_rear = C2 / std::sin(delta_rear_rad);
  const auto R_front_wheel = [&](double delta_i) { return C1 / std::sin(delta_i); };
  const auto R_rear_wheel = [&](double delta_i) { return C2 / std::sin(delta_i); };
  // Eq. (4), with the body speed V standing for the paper's omega.
  const auto front_speed = [&](double delta_i) { return V_mps * (R_front_wheel(delta_i) * delta_i) / (R_front * delta_front_rad); };
  const auto rear_speed = [&](double delta_i) { return V_mps * (R_rear_wheel(delta_i) * delta_i) / (R_rear * delta_rear_rad); };
  out.wheels[index(Wheel::fl)] = {delta_fl, front_speed(delta_fl)};
  out.wheels[index(Wheel::fr)] = {delta_fr, front_speed(delta_fr)};
  out.wheels[index(Wheel::rl)] = {delta_rl, rear_speed(delta_rl)};
  out.wheels[index(Wheel::rr)] = {delta_rr, rear_speed(delta_rr)};
  out.C1_m = C1;
  out.C2_m = C2;
  out.R1_m = R1;
  return out;
}

}  // namespace rowpilot
