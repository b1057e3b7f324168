#pragma once
// Steering modes as constraints on the body twist (docs/kinematics.md).
// Every speed is the speed of the body origin (the geometric centre); a negative
// speed drives in reverse. Axle-centre angles are those of the paper's eq. (1):
// delta_front is CCW-positive (left is +); delta_rear follows the paper's sign,
// positive when the rear axle turns opposite to a positive front (counter-phase),
// so the rear axle's CCW angle is -delta_rear.

#include <array>
#include <optional>
#include <string_view>
#include <variant>

#include "rowpilot/core/geometry.hpp"
#include "rowpilot/core/named.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot {

enum class SteeringMode { counter_phase, crab, general_4ws, pivot, front_ackermann, twist };
inline constexpr std::array<Named<SteeringMode>, 6> kSteeringModes{{
    {"counter-phase", SteeringMode::counter_phase, "the rear wheels steer opposite to the front"},
    {"crab", SteeringMode::crab, "every wheel at one angle: sideways without turning"},
    {"general", SteeringMode::general_4ws, "front and rear axle angles of their own"},
    {"pivot", SteeringMode::pivot, "turns on the spot"},
    {"ackermann", SteeringMode::front_ackermann, "front wheels only"},
    {"twist", SteeringMode::twist, "any body twist: vx, vy and yaw rate"},
}};

[[nodiscard]] std::string_view to_string(SteeringMode mode) noexcept;
[[nodiscard]] std::optional<SteeringMode> parse_steering_mode(std::string_view name) noexcept;

// vy = 0: rear axle steers opposite to the front, ICR on the mid-axle line.
struct CounterPhase {
  double speed_mps = 0.0;
  double delta_front_rad = 0.0;
};
// omega = 0: all wheels parallel; crab_rad is the direction of travel relative to the heading.
struct Crab {
  double speed_mps = 0.0;
  double crab_rad = 0.0;
};
// Any ICR from the two axle-centre angles, as in the paper's eq. (1).
struct General4ws {
  double speed_mps = 0.0;
  double delta_front_rad = 0.0;
  double delta_rear_rad = 0.0;  // paper sign: + is counter-phase
};
// v = 0: turning on the spot about the body origin.
struct Pivot {
  double yaw_rate_radps = 0.0;
};
// Rear wheels straight: the conventional tractor, ICR on the rear axle line.
struct FrontAckermann {
  double speed_mps = 0.0;
  double delta_front_rad = 0.0;
};
// A raw body twist.
struct BodyTwist {
  Twist2 twist;
};

using ModeCommand = std::variant<CounterPhase, Crab, General4ws, Pivot, FrontAckermann, BodyTwist>;

// (std::visit throws only for a variant left valueless by an exception,
// which a ModeCommand, whose alternatives copy without throwing, never is.)
// NOLINTNEXTLINE(bugprone-exception-escape)
[[nodiscard]] SteeringMode mode_of(const ModeCommand& command) noexcept;

// The body twist a mode command asks for. nullopt when an input is not finite
// or an axle-centre angle is at +-90 degrees or beyond (the axle would move
// sideways only, which the front/rear parametrisation cannot express: use crab).
// (std::visit: as mode_of.)
// NOLINTNEXTLINE(bugprone-exception-escape)
[[nodiscard]] std::optional<Twist2> to_twist(const ModeCommand& command, const Geometry& geometry) noexcept;

// The instantaneous centre of rotation of a twist in the body frame, where
// v + omega x r = 0; nullopt for a pure translation.
[[nodiscard]] std::optional<Vec2> icr(const Twist2& twist) noexcept;

}  // namespace rowpilot
