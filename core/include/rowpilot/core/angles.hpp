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
  if (angle_rad > -kPi && angle_rad <= kPi) return angle_rad;  // the common case, without a division
  double wrapped = std::remainder(angle_rad, 2.0 * kPi);       // in [-pi, pi]
  if (wrapped <= -kPi) wrapped += 2.0 * kPi;
  return wrapped;
}

// The direction opposite to angle_rad (angle + pi), wrapped to (-pi, pi].
[[nodiscard]] inline double opposite_direction(double angle_rad) noexcept {
  const double a = wrap_to_pi(angle_rad);
  return a > 0.0 ? a - kPi : a + kPi;
}

// atan2 for finite input, returning (-pi, pi] (so (-0, x < 0) gives +pi) and
// atan2(0, 0) = 0. glibc's atan2 takes twice as long as its atan, and the
// inverse kinematics call it four times per control step, so this reduces to
// the first octant and calls atan once; the result is within a few ulp of
// std::atan2 (tests/core/angles_test.cpp checks 1e-15).
[[nodiscard]] inline double direction_of(double y, double x) noexcept {
  const double ax = std::abs(x);
  const double ay = std::abs(y);
  if (ax == 0.0 && ay == 0.0) return 0.0;
  double a = ay <= ax ? std::atan(ay / ax) : 0.5 * kPi - std::atan(ax / ay);
  if (x < 0.0) a = kPi - a;
  return y < 0.0 ? -a : a;
}

// Signed smallest rotation that takes `from_rad` to `to_rad`, in (-pi, pi].
[[nodiscard]] inline double angle_diff(double to_rad, double from_rad) noexcept { return wrap_to_pi(to_rad - from_rad); }

}  // namespace rowpilot
