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
  [[nodiscard]] bool is_finite() const noexcept { return std::isfinite(vx_mps) && std::isfinite(vy_mps) && std::isfinite(omega_radps); }
  // v + omega x r: the velocity of the body point at r (body frame).
  [[nodiscard]] constexpr Vec2 velocity_at(Vec2 r_m) const noexcept { return {vx_mps - omega_radps * r_m.y, vy_mps + omega_radps * r_m.x}; }
};

// The pose after moving with body twist `t` for dt seconds, exactly: the
// SE(2) exponential of a constant twist, an arc (a straight line as omega
// goes to 0, where the series of sin(th)/th and (1 - cos(th))/th take over).
[[nodiscard]] inline Pose2 integrate(const Pose2& p, const Twist2& t, double dt) noexcept {
  const double th = t.omega_radps * dt;
  const double s = std::abs(th) < 1e-6 ? 1.0 - th * th / 6.0 : std::sin(th) / th;
  const double half = std::sin(0.5 * th);  // 1 - cos(th) = 2 sin^2(th / 2), without the cancellation
  const double c = std::abs(th) < 1e-6 ? th / 2.0 - th * th * th / 24.0 : 2.0 * half * half / th;
  const double dx = (t.vx_mps * s - t.vy_mps * c) * dt;  // body frame at the start
  const double dy = (t.vx_mps * c + t.vy_mps * s) * dt;
  const double cy = std::cos(p.yaw_rad), sy = std::sin(p.yaw_rad);
  return {p.x_m + cy * dx - sy * dy, p.y_m + sy * dx + cy * dy, wrap_to_pi(p.yaw_rad + th)};
}

// Signed (Menger) curvature at b of the circle through a, b and c, 1/m: exact
// for points on an arc, 0 for points in a line (or any two the same). With a
// path's heading at b taken along c - a, the heading turns between
// neighbours by the trapezoid of this curvature over the distance, exactly
// on an arc and to second order for even spacing.
[[nodiscard]] inline double menger_curvature(Vec2 a, Vec2 b, Vec2 c) noexcept {
  const Vec2 u = b - a, v = c - b;
  const double denom = u.norm() * v.norm() * (u + v).norm();
  return denom > 1e-15 ? 2.0 * u.cross(v) / denom : 0.0;
}

// The curvature at the end sample of a sampled path with which the
// trapezoid over the end interval gives that interval's heading change
// `turn_rad` over the chord, the neighbour's curvature being `k_neighbour`:
// exactly the arc's on an arc (the interval's own curvature is
// 2 sin(turn / 2) / chord), 0 where the path leaves its end straight and
// bends after the neighbour.
[[nodiscard]] inline double end_curvature(double turn_rad, double chord_m, double k_neighbour) noexcept {
  return chord_m > 1e-12 ? 4.0 * std::sin(0.5 * turn_rad) / chord_m - k_neighbour : k_neighbour;
}

}  // namespace rowpilot
