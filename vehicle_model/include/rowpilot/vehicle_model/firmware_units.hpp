#pragma once
// Conversions between SI and the units the Mega firmware works in:
//  - steering angle <-> stepper (micro)steps from the straight-ahead position,
//    through the worm gear: steps_per_rev * microsteps * gear_ratio steps per
//    wheel-module turn;
//  - wheel speed <-> encoder counts per control tick: ppr * quadrature *
//    encoder gear_ratio counts per wheel turn, control.tick_hz ticks per second.
//    Speeds travel as fixed point with kCountsPerTickFractionBits fractional
//    bits (1/16 count per tick), so their rounding error is 1/32 count per tick;
//    on the wire (docs/protocol.md) they and the step counts are int16.
// Rounding is to nearest, and the bounds below are what the tests check.

#include <cstdint>

#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot {

inline constexpr int kCountsPerTickFractionBits = 4;

class FirmwareUnits {
 public:
  explicit FirmwareUnits(const VehicleProfile& profile) noexcept;

  [[nodiscard]] double steps_per_rad() const noexcept { return steps_per_rad_; }
  [[nodiscard]] double counts_per_wheel_rev() const noexcept { return counts_per_rev_; }
  [[nodiscard]] double tick_hz() const noexcept { return tick_hz_; }

  // Nearest step; saturates at the int32 range (far beyond any steering range).
  [[nodiscard]] std::int32_t angle_to_steps(double angle_rad) const noexcept;
  [[nodiscard]] double steps_to_angle_rad(std::int32_t steps) const noexcept;
  // |steps_to_angle_rad(angle_to_steps(a)) - a| <= this: half a step.
  [[nodiscard]] double max_angle_error_rad() const noexcept { return 0.5 / steps_per_rad_; }

  // Exact (unrounded) encoder counts per tick for a signed rim speed.
  [[nodiscard]] double speed_to_counts_per_tick(double speed_mps) const noexcept;
  [[nodiscard]] double counts_per_tick_to_speed_mps(double counts_per_tick) const noexcept;
  // Fixed-point counts per tick (value * 2^4), nearest; saturates at int32.
  [[nodiscard]] std::int32_t speed_to_counts_per_tick_fixed(double speed_mps) const noexcept;
  [[nodiscard]] double counts_per_tick_fixed_to_speed_mps(std::int32_t fixed_value) const noexcept;
  // The counts per tick the firmware receives for this speed: the fixed-point value as a number.
  [[nodiscard]] double quantized_counts_per_tick(double speed_mps) const noexcept;
  // |counts_per_tick_fixed_to_speed_mps(speed_to_counts_per_tick_fixed(v)) - v| <= this.
  [[nodiscard]] double max_speed_error_mps() const noexcept;
  // Rim speed of one whole encoder count per tick: what the firmware resolves
  // when it measures speed by counting edges over one tick.
  [[nodiscard]] double speed_per_count_per_tick_mps() const noexcept { return counts_per_tick_to_speed_mps(1.0); }

 private:
  double steps_per_rad_;
  double counts_per_rev_;
  double tick_hz_;
  double wheel_radius_m_;
};

}  // namespace rowpilot
