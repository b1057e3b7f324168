#include "rowpilot/link/wire_units.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot::link {
namespace {

constexpr double kFixed = static_cast<double>(1 << kCountsPerTickFractionBits);

bool fits_i16(std::int32_t v) noexcept {
  return v >= std::numeric_limits<std::int16_t>::min() && v <= std::numeric_limits<std::int16_t>::max();
}

std::uint16_t to_u16(double value, const std::string& field) {
  const double r = std::round(value);
  if (!(r >= 0.0 && r <= 65535.0)) {
    throw_bad_input(field + ": " + std::to_string(value) + " in firmware units does not fit the CONFIG field (0 .. 65535)");
  }
  return static_cast<std::uint16_t>(r);
}

}  // namespace

FirmwareUnits wire_units(const VehicleProfile& p) {
  if (p.control.tick_hz != protocol::kControlTickHz) {
    throw_bad_input("control.tick_hz: " + fixed(p.control.tick_hz, 1) + " Hz, but the firmware of protocol version " +
                    std::to_string(protocol::kVersion) + " runs its wheel loop at " + std::to_string(protocol::kControlTickHz) +
                    " Hz and wheel speeds on the wire are counts per its tick (docs/protocol.md)");
  }
  const FirmwareUnits units(p);
  const double top = units.speed_to_counts_per_tick(p.drive.max_speed_mps);
  if (top >= protocol::kMaxPlausibleCountsPerTick) {
    throw_bad_input("drive.max_speed_mps: " + fixed(p.drive.max_speed_mps, 2) + " m/s is " + fixed(top, 0) +
                    " encoder counts per tick, and the firmware takes a rate over " + std::to_string(protocol::kMaxPlausibleCountsPerTick) +
                    " for an encoder fault (docs/protocol.md, Units)");
  }
  return units;
}

protocol::WireMode to_wire(SteeringMode mode) noexcept {
  switch (mode) {
    case SteeringMode::counter_phase:
      return protocol::WireMode::counter_phase;
    case SteeringMode::crab:
      return protocol::WireMode::crab;
    case SteeringMode::general_4ws:
      return protocol::WireMode::general;
    case SteeringMode::pivot:
      return protocol::WireMode::pivot;
    case SteeringMode::front_ackermann:
      return protocol::WireMode::ackermann;
    case SteeringMode::twist:
      return protocol::WireMode::twist;
  }
  return protocol::WireMode::twist;
}

std::optional<protocol::Setpoint> to_wire_setpoint(SteeringMode mode, const WheelStates& wheels, const FirmwareUnits& units,
                                                   std::uint16_t valid_ms) noexcept {
  protocol::Setpoint s;
  s.mode = to_wire(mode);
  s.valid_ms = valid_ms;
  for (std::size_t i = 0; i < 4; ++i) {
    if (!std::isfinite(wheels[i].angle_rad) || !std::isfinite(wheels[i].speed_mps)) return std::nullopt;
    const std::int32_t steps = units.angle_to_steps(wheels[i].angle_rad);
    const std::int32_t speed = units.speed_to_counts_per_tick_fixed(wheels[i].speed_mps);
    if (!fits_i16(steps) || !fits_i16(speed)) return std::nullopt;
    s.angle_steps[i] = static_cast<std::int16_t>(steps);
    s.speed_counts_x16[i] = static_cast<std::int16_t>(speed);
  }
  return s;
}

namespace {
template <typename Frame>
WheelStates wheels_from(const Frame& f, const FirmwareUnits& units) noexcept {
  WheelStates w{};
  for (std::size_t i = 0; i < 4; ++i) {
    w[i].angle_rad = units.steps_to_angle_rad(f.angle_steps[i]);
    w[i].speed_mps = units.counts_per_tick_fixed_to_speed_mps(f.speed_counts_x16[i]);
  }
  return w;
}
}  // namespace

WheelStates wheels_of(const protocol::Setpoint& s, const FirmwareUnits& units) noexcept { return wheels_from(s, units); }
WheelStates wheels_of(const protocol::Telemetry& t, const FirmwareUnits& units) noexcept { return wheels_from(t, units); }

protocol::Config to_wire_config(const VehicleProfile& p, std::uint16_t watchdog_ms) {
  const FirmwareUnits units = wire_units(p);
  const double per_count = units.speed_per_count_per_tick_mps();  // m/s of one count per tick
  protocol::Config c;
  c.kp_q16 = to_u16(p.control.pid.kp * per_count * protocol::kGainQ16Scale, "control.pid_kp");
  c.ki_q16 = to_u16(p.control.pid.ki * per_count * protocol::kGainQ16Scale, "control.pid_ki");
  c.kd_q16 = to_u16(p.control.pid.kd * per_count * protocol::kGainQ16Scale, "control.pid_kd");
  c.output_limit_pct = static_cast<std::uint8_t>(std::lround(std::clamp(p.control.pid.output_limit, 0.0, 1.0) * 100.0));
  if (c.output_limit_pct < 1) throw_bad_input("control.pid_output_limit: under the firmware's 1 %");
  c.watchdog_ms = watchdog_ms;
  c.steer_rate_steps_s = to_u16(p.steering.rate_max_radps * units.steps_per_rad(), "steering.rate_max_deg_s");
  c.steer_accel_steps_s2 = to_u16(p.steering.accel_max_radps2 * units.steps_per_rad(), "steering.accel_max_deg_s2");
  if (c.steer_rate_steps_s < 1 || c.steer_rate_steps_s > protocol::kMaxSteerRateStepsS) {
    throw_bad_input("steering.rate_max_deg_s: " + std::to_string(c.steer_rate_steps_s) +
                    " steps/s is outside what the firmware generates (1 .. " + std::to_string(protocol::kMaxSteerRateStepsS) + ")");
  }
  if (c.steer_accel_steps_s2 < 1) throw_bad_input("steering.accel_max_deg_s2: under one step/s^2");
  if (watchdog_ms < protocol::kMinWatchdogMs || watchdog_ms > protocol::kMaxWatchdogMs) {
    throw_bad_input("the watchdog time " + std::to_string(watchdog_ms) + " ms is outside " + std::to_string(protocol::kMinWatchdogMs) +
                    " .. " + std::to_string(protocol::kMaxWatchdogMs) + " ms");
  }
  c.control_tick_hz = protocol::kControlTickHz;
  const std::int32_t lo = units.angle_to_steps(p.steering.angle_min_rad), hi = units.angle_to_steps(p.steering.angle_max_rad);
  if (!fits_i16(lo) || !fits_i16(hi) || lo >= hi)
    throw_bad_input("steering.angle_min_deg, angle_max_deg: the range does not fit the wire's steps");
  for (std::size_t i = 0; i < 4; ++i) {
    const std::int32_t home = units.angle_to_steps(p.steering.home_offset_rad[i]);
    if (!fits_i16(home)) throw_bad_input("steering.home_offset_deg[" + std::to_string(i) + "]: does not fit the wire's steps");
    c.angle_min_steps[i] = static_cast<std::int16_t>(lo);
    c.angle_max_steps[i] = static_cast<std::int16_t>(hi);
    c.home_offset_steps[i] = static_cast<std::int16_t>(home);
  }
  // The deceleration per control tick, in counts per tick x 16.
  const double decel = p.drive.brake_decel_mps2 / units.tick_hz() / per_count * kFixed;
  c.brake_decel_x16 = to_u16(std::max(1.0, decel), "drive.brake_decel_mps2");
  c.flags = p.drive.driver_brake ? protocol::kConfigDriverBrake : 0;
  return c;
}

}  // namespace rowpilot::link
