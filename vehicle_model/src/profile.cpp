#include "rowpilot/vehicle_model/profile.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot {

const char* wheel_name(Wheel w) noexcept {
  switch (w) {
    case Wheel::fl:
      return "fl";
    case Wheel::fr:
      return "fr";
    case Wheel::rl:
      return "rl";
    case Wheel::rr:
      return "rr";
  }
  return "?";
}

const char* to_string(ReverseUse use) noexcept { return name_of(kReverseUses, use).data(); }

std::optional<ReverseUse> parse_reverse_use(std::string_view name) noexcept { return value_of(kReverseUses, name); }

ReverseUse reverse_use_named(std::string_view name, std::string_view what) { return value_named(kReverseUses, name, what); }

DrivingPolicy with_reverse_options(DrivingPolicy d, const std::optional<std::string>& reverse, std::optional<double> max_reverse_m,
                                   const ReverseOptionNames& names) {
  if (reverse) {
    d.reverse = reverse_use_named(*reverse, names.reverse);
    d.origin = "--reverse";
  }
  if (max_reverse_m) {
    if (!(*max_reverse_m >= 0.0 && *max_reverse_m <= 1000.0)) throw_bad_input(names.max_reverse_m + " must be in [0, 1000] m");
    if (!reverse) d.reverse = ReverseUse::transitions;
    if (d.reverse != ReverseUse::transitions) throw_bad_input(names.max_reverse_m + " goes with " + names.transitions);
    d.max_reverse_m = *max_reverse_m;
    d.origin = reverse ? "--reverse, --max-reverse-m" : "--max-reverse-m";
  }
  return d;
}

std::string describe(const DrivingPolicy& d) {
  if (d.reverse == ReverseUse::transitions) return "in transitions, at most " + fixed(d.max_reverse_m, 1) + " m at a time";
  return to_string(d.reverse);
}

std::string describe_with_origin(const DrivingPolicy& d) {
  std::string out = describe(d);
  if (d.reverse != ReverseUse::never) out += ", " + fixed(d.reverse_cost_s_per_m, 2) + " s per metre reversed";
  return out + " (" +
         (d.origin == "default"   ? "the default: the profile has no driving section"
          : d.origin == "profile" ? "the profile's driving section"
                                  : d.origin) +
         ")";
}

void validate(const VehicleProfile& p) {
  const Geometry& g = p.geometry;
  if (g.footprint_length_m < g.wheelbase_m + 2.0 * g.wheel_radius_m) {
    throw_bad_input("geometry.footprint_length_m: " + fixed(g.footprint_length_m, 3) +
                    " m is shorter than wheelbase_m + 2 * wheel_radius_m (" + fixed(g.wheelbase_m + 2.0 * g.wheel_radius_m, 3) +
                    " m); the footprint must cover the wheels");
  }
  if (g.footprint_width_m < g.track_m + g.wheel_width_m) {
    throw_bad_input("geometry.footprint_width_m: " + fixed(g.footprint_width_m, 3) + " m is narrower than track_m + wheel_width_m (" +
                    fixed(g.track_m + g.wheel_width_m, 3) + " m); the footprint must cover the wheels");
  }
  // The centre of gravity over the wheels, or the static loads are not all positive.
  if (std::abs(p.dynamics.cog_x_m) >= 0.5 * g.wheelbase_m || std::abs(p.dynamics.cog_y_m) >= 0.5 * g.track_m) {
    throw_bad_input(
        "dynamics.cog_x_m/cog_y_m: the centre of gravity must lie inside the wheels' rectangle (|x| < wheelbase_m / 2, |y| < track_m / 2)");
  }
  const SteeringLimits& s = p.steering;
  if (s.angle_max_rad - s.angle_min_rad < deg_to_rad(10.0)) {
    throw_bad_input("steering.angle_min_deg/angle_max_deg: the range must span at least 10 degrees");
  }
  // The steering rate at the wheel cannot exceed what the stepper can step.
  const double steps_per_wheel_rad = p.stepper.steps_per_rev * p.stepper.microsteps * p.stepper.gear_ratio / (2.0 * std::numbers::pi);
  const double reachable_rate_radps = p.stepper.max_step_rate_hz / steps_per_wheel_rad;
  if (s.rate_max_radps > reachable_rate_radps * (1.0 + 1e-9)) {
    throw_bad_input("steering.rate_max_deg_s: " + fixed(rad_to_deg(s.rate_max_radps), 2) +
                    " deg/s needs more than stepper.max_step_rate_hz allows (" + fixed(rad_to_deg(reachable_rate_radps), 2) +
                    " deg/s at the wheel through the gear)");
  }
  // The wire format (docs/protocol.md) carries steps and speeds as int16.
  const double max_steps = steps_per_wheel_rad * std::max(-s.angle_min_rad, s.angle_max_rad);
  if (max_steps > 32767.0) {
    throw_bad_input("steering.angle_min_deg/angle_max_deg: " + fixed(max_steps, 0) +
                    " steps from straight ahead exceed the wire format's int16 (32767); reduce microsteps");
  }
  const double counts_per_rev = p.encoder.ppr * p.encoder.quadrature * p.encoder.gear_ratio;
  const double max_fixed =
      p.drive.max_speed_mps / p.geometry.wheel_radius_m / (2.0 * std::numbers::pi) * counts_per_rev / p.control.tick_hz * 16.0;
  if (max_fixed > 32767.0) {
    throw_bad_input("drive.max_speed_mps: " + fixed(max_fixed / 16.0, 0) +
                    " encoder counts per tick exceed the wire format's 2047; raise control.tick_hz");
  }
  const ModeSpeedLimits& m = p.mode_limits;
  const double vmax = p.drive.max_speed_mps;
  const std::pair<const char*, double> mode_speeds[] = {{"counter_phase_mps", m.counter_phase_mps},
                                                        {"crab_mps", m.crab_mps},
                                                        {"general_4ws_mps", m.general_4ws_mps},
                                                        {"front_ackermann_mps", m.front_ackermann_mps}};
  for (const auto& [name, speed] : mode_speeds) {
    if (speed > vmax) {
      throw_bad_input(std::string("mode_speed_limits.") + name + ": " + fixed(speed, 3) + " m/s exceeds drive.max_speed_mps (" +
                      fixed(vmax, 3) + " m/s)");
    }
  }
}

}  // namespace rowpilot
