#pragma once
// The one angle policy of rowpilot: radians inside, wrapped to (-pi, pi] by
// wrap_to_pi, headings compared by their wrapped difference. Degrees exist only
// at I/O boundaries (deg_to_rad / rad_to_deg).

#include <cmath>
#include <numbers>

namespace rowpilot {

inline constexpr double kPi = std::numbers::pi;

[[nodiscard]] constexpr double deg_to_rad(double angle_deg) noexcept { return angle_deg * (kPi / 180.0); }
[[nodiscard]] constexpr double rad_to_deg(double angle_rad) noexcept { return angle_rad * (180.0 / kPi); }

// Wraps to (-pi, pi]: -pi maps to +pi so that every direction has one name.
[[nodiscard]] inline double wrap_to_pi(double angle_rad) noexcept {
  double wrapped = std::remainder(angle_rad, 2.0 * kPi);  // in [-pi, pi]
  if (wrapped <= -kPi) wrapped += 2.0 * kPi;
  return wrapped;
}

// Signed smallest rotation that takes `from_rad` to `to_rad`, in (-pi, pi].
[[nodiscard]] inline double angle_diff(double to_rad, double from_rad) noexcept {
  return wrap_to_pi(to_rad - from_rad);
}

}  // namespace rowpilot
