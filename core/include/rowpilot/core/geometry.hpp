#pragma once
// Planar value types. Body frame: x forward, y left, z up; angles and yaw rates
// are counter-clockwise positive. Field frame: local east-north-up metres.

#include <cmath>

#include "rowpilot/core/angles.hpp"

namespace rowpilot {

struct Vec2 {
  double x = 0.0;
  double y = 0.0;

  [[nodiscard]] constexpr Vec2 operator+(Vec2 o) const noexcept { return {x + o.x, y + o.y}; }
  [[nodiscard]] constexpr Vec2 operator-(Vec2 o) const noexcept { return {x - o.x, y - o.y}; }
  [[nodiscard]] constexpr Vec2 operator*(double s) const noexcept { return {x * s, y * s}; }
  [[nodiscard]] constexpr double dot(Vec2 o) const noexcept { return x * o.x + y * o.y; }
  // z component of the 3-D cross product (this x o).
  [[nodiscard]] constexpr double cross(Vec2 o) const noexcept { return x * o.y - y * o.x; }
  [[nodiscard]] double norm() const noexcept { return std::sqrt(x * x + y * y); }
  [[nodiscard]] constexpr bool operator==(const Vec2&) const noexcept = default;
};

// A pose of the body in the field frame: field_T_body.
struct Pose2 {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;  // CCW from field +x (east)
};

// A rigid-body velocity expressed in the body frame at the body origin (the
// geometric centre between the four wheel contact points).
struct Twist2 {
  double vx_mps = 0.0;       // forward is +
  double vy_mps = 0.0;       // left is +
  double omega_radps = 0.0;  // CCW is +

  [[nodiscard]] constexpr Twist2 scaled(double s) const noexcept { return {vx_mps * s, vy_mps * s, omega_radps * s}; }
  [[nodiscard]] bool is_finite() const noexcept {
    return std::isfinite(vx_mps) && std::isfinite(vy_mps) && std::isfinite(omega_radps);
  }
  // v + omega x r: the velocity of the body point at r (body frame).
  [[nodiscard]] constexpr Vec2 velocity_at(Vec2 r_m) const noexcept {
    return {vx_mps - omega_radps * r_m.y, vy_mps + omega_radps * r_m.x};
  }
};

// The pose after moving with body twist `t` for dt seconds (midpoint rule:
// the body-frame velocity turned by the heading halfway through).
[[nodiscard]] inline Pose2 integrate(const Pose2& p, const Twist2& t, double dt) noexcept {
  const double mid = p.yaw_rad + 0.5 * t.omega_radps * dt;
  const double c = std::cos(mid), s = std::sin(mid);
  return {p.x_m + (t.vx_mps * c - t.vy_mps * s) * dt, p.y_m + (t.vx_mps * s + t.vy_mps * c) * dt,
          wrap_to_pi(p.yaw_rad + t.omega_radps * dt)};
}

}  // namespace rowpilot
