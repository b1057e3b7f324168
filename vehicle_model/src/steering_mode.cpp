#include "rowpilot/vehicle_model/steering_mode.hpp"

#include <array>
#include <cmath>
#include <utility>

#include "rowpilot/core/angles.hpp"

namespace rowpilot {
namespace {

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

bool axle_angle_ok(double angle_rad) { return std::isfinite(angle_rad) && std::abs(angle_rad) < 0.5 * kPi - 1e-9; }

// Twist from the two axle-centre CCW angles alpha_f, alpha_r and the body-origin
// speed. The axle centres move with (vx, vy + omega L/2) and (vx, vy - omega L/2),
// so tan(alpha_f) = (vy + omega L/2)/vx and tan(alpha_r) = (vy - omega L/2)/vx:
//   vy = vx (tan alpha_f + tan alpha_r) / 2,   omega = vx (tan alpha_f - tan alpha_r) / L,
// and vx follows from |(vx, vy)| = |speed|, with the sign of the speed.
std::optional<Twist2> from_axle_angles(double speed_mps, double alpha_f, double alpha_r, double wheelbase_m) {
  if (!std::isfinite(speed_mps) || !axle_angle_ok(alpha_f) || !axle_angle_ok(alpha_r)) return std::nullopt;
  const double tf = std::tan(alpha_f);
  const double tr = std::tan(alpha_r);
  const double lateral_per_vx = 0.5 * (tf + tr);
  const double vx = speed_mps / std::sqrt(1.0 + lateral_per_vx * lateral_per_vx);
  return Twist2{vx, vx * lateral_per_vx, vx * (tf - tr) / wheelbase_m};
}

}  // namespace

std::string_view to_string(SteeringMode mode) noexcept { return name_of(kSteeringModes, mode); }

std::optional<SteeringMode> parse_steering_mode(std::string_view name) noexcept { return value_of(kSteeringModes, name); }

// NOLINTNEXTLINE(bugprone-exception-escape)
SteeringMode mode_of(const ModeCommand& command) noexcept {
  return std::visit(Overloaded{
                        [](const CounterPhase&) { return SteeringMode::counter_phase; },
                        [](const Crab&) { return SteeringMode::crab; },
                        [](const General4ws&) { return SteeringMode::general_4ws; },
                        [](const Pivot&) { return SteeringMode::pivot; },
                        [](const FrontAckermann&) { return SteeringMode::front_ackermann; },
                        [](const BodyTwist&) { return SteeringMode::twist; },
                    },
                    command);
}

// NOLINTNEXTLINE(bugprone-exception-escape)
std::optional<Twist2> to_twist(const ModeCommand& command, const Geometry& geometry) noexcept {
  const double L = geometry.wheelbase_m;
  return std::visit(Overloaded{
                        [&](const CounterPhase& c) { return from_axle_angles(c.speed_mps, c.delta_front_rad, -c.delta_front_rad, L); },
                        [&](const General4ws& c) { return from_axle_angles(c.speed_mps, c.delta_front_rad, -c.delta_rear_rad, L); },
                        [&](const FrontAckermann& c) { return from_axle_angles(c.speed_mps, c.delta_front_rad, 0.0, L); },
                        [](const Crab& c) -> std::optional<Twist2> {
                          if (!std::isfinite(c.speed_mps) || !std::isfinite(c.crab_rad)) return std::nullopt;
                          return Twist2{c.speed_mps * std::cos(c.crab_rad), c.speed_mps * std::sin(c.crab_rad), 0.0};
                        },
                        [](const Pivot& c) -> std::optional<Twist2> {
                          if (!std::isfinite(c.yaw_rate_radps)) return std::nullopt;
                          return Twist2{0.0, 0.0, c.yaw_rate_radps};
                        },
                        [](const BodyTwist& c) -> std::optional<Twist2> {
                          if (!c.twist.is_finite()) return std::nullopt;
                          return c.twist;
                        },
                    },
                    command);
}

std::optional<Vec2> icr(const Twist2& twist) noexcept {
  if (twist.omega_radps == 0.0 || !twist.is_finite()) return std::nullopt;
  return Vec2{-twist.vy_mps / twist.omega_radps, twist.vx_mps / twist.omega_radps};
}

}  // namespace rowpilot
