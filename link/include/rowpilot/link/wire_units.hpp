#pragma once
// SI values <-> the fields of the wire protocol's frames, through the vehicle's
// firmware units (vehicle_model/firmware_units.hpp). Everything on the wire is
// int16/uint16: a value outside that range is reported, never wrapped.

#include <optional>
#include <string>

#include "rowpilot/link/protocol/messages.hpp"
#include "rowpilot/vehicle_model/firmware_units.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/profile.hpp"
#include "rowpilot/vehicle_model/steering_mode.hpp"

namespace rowpilot::link {

[[nodiscard]] protocol::WireMode to_wire(SteeringMode mode) noexcept;

// nullopt when an angle or speed does not fit the int16 fields (or is not finite).
[[nodiscard]] std::optional<protocol::Setpoint> to_wire_setpoint(SteeringMode mode, const WheelStates& wheels, const FirmwareUnits& units,
                                                                 std::uint16_t valid_ms) noexcept;

// Wheel angles and speeds a SETPOINT or TELEMETRY carries, back in SI.
[[nodiscard]] WheelStates wheels_of(const protocol::Setpoint& s, const FirmwareUnits& units) noexcept;
[[nodiscard]] WheelStates wheels_of(const protocol::Telemetry& t, const FirmwareUnits& units) noexcept;

// The profile's firmware units as the wire uses them. Throws rowpilot::Error
// (bad_input) when its control.tick_hz is not the firmware's fixed tick
// (protocol::kControlTickHz): speeds would go out in counts per another tick;
// or when its top speed reaches the rate the firmware takes for an encoder
// fault (protocol::kMaxPlausibleCountsPerTick).
[[nodiscard]] FirmwareUnits wire_units(const VehicleProfile& profile);

// The CONFIG that carries a profile's PID gains, output limit and steering
// limits in firmware units. The gains become duty per (count per tick) of
// speed error in Q0.16: kp_wire = kp [duty per m/s] * (m/s of one count per tick) * 65536.
// Throws rowpilot::Error (bad_input) naming the profile field that does not fit.
[[nodiscard]] protocol::Config to_wire_config(const VehicleProfile& profile, std::uint16_t watchdog_ms);

}  // namespace rowpilot::link
