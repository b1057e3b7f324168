#include "rowpilot/vehicle_model/firmware_units.hpp"

#include <cmath>
#include <limits>

#include "rowpilot/core/angles.hpp"

namespace rowpilot {
namespace {

constexpr double kFixedScale = static_cast<double>(1 << kCountsPerTickFractionBits);

std::int32_t round_saturated(double x) noexcept {
  constexpr double lo = std::numeric_limits<std::int32_t>::min();
  constexpr double hi = std::numeric_limits<std::int32_t>::max();
  if (std::isnan(x)) return 0;
  if (x <= lo) return std::numeric_limits<std::int32_t>::min();
  if (x >= hi) return std::numeric_limits<std::int32_t>::max();
  return static_cast<std::int32_t>(std::lround(x));
}

}  // namespace

FirmwareUnits::FirmwareUnits(const VehicleProfile& p) noexcept
    : steps_per_rad_(p.stepper.steps_per_rev * p.stepper.microsteps * p.stepper.gear_ratio / (2.0 * kPi)),
      counts_per_rev_(p.encoder.ppr * p.encoder.quadrature * p.encoder.gear_ratio),
      tick_hz_(p.control.tick_hz),
      wheel_radius_m_(p.geometry.wheel_radius_m) {}

std::int32_t FirmwareUnits::angle_to_steps(double angle_rad) const noexcept { return round_saturated(angle_rad * steps_per_rad_); }

double FirmwareUnits::steps_to_angle_rad(std::int32_t steps) const noexcept { return steps / steps_per_rad_; }

// counts/tick = (v / R_w) [rad/s] / (2 pi) [rev/rad] * counts_per_rev / tick_hz.
double FirmwareUnits::speed_to_counts_per_tick(double speed_mps) const noexcept {
  return speed_mps / wheel_radius_m_ / (2.0 * kPi) * counts_per_rev_ / tick_hz_;
}

double FirmwareUnits::counts_per_tick_to_speed_mps(double counts_per_tick) const noexcept {
  return counts_per_tick * tick_hz_ / counts_per_rev_ * (2.0 * kPi) * wheel_radius_m_;
}

std::int32_t FirmwareUnits::speed_to_counts_per_tick_fixed(double speed_mps) const noexcept {
  return round_saturated(speed_to_counts_per_tick(speed_mps) * kFixedScale);
}

double FirmwareUnits::counts_per_tick_fixed_to_speed_mps(std::int32_t fixed_value) const noexcept {
  return counts_per_tick_to_speed_mps(fixed_value / kFixedScale);
}

double FirmwareUnits::quantized_counts_per_tick(double speed_mps) const noexcept {
  return speed_to_counts_per_tick_fixed(speed_mps) / kFixedScale;
}

double FirmwareUnits::max_speed_error_mps() const noexcept { return counts_per_tick_to_speed_mps(0.5 / kFixedScale); }

}  // namespace rowpilot
