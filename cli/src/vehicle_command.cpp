// rowpilot vehicle check: validate a profile and print what it implies.

#include <memory>
#include <string>

#include "commands.hpp"
#include "output.hpp"
#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/link/wire_units.hpp"
#include "rowpilot/vehicle_model/capabilities.hpp"
#include "rowpilot/vehicle_model/firmware_units.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"

namespace rowpilot::cli {
namespace {

struct VehicleOptions {
  std::string vehicle_path;
  std::string out_path;
};

std::string line(const std::string& label, const std::string& value) { return "  " + label + ": " + value + "\n"; }

int run_check(const VehicleOptions& o) {
  const VehicleProfile p = load_vehicle_profile(o.vehicle_path);
  const Capabilities c = capabilities(p);
  const FirmwareUnits u(p);
  std::string out = o.vehicle_path + ": valid vehicle profile '" + p.name + "'\n";
  out += "geometry\n";
  out += line("wheelbase x track", fixed(p.geometry.wheelbase_m, 3) + " m x " + fixed(p.geometry.track_m, 3) + " m");
  out += line("wheel radius", fixed(p.geometry.wheel_radius_m, 3) + " m");
  out += "steering (derived through the exact kinematics)\n";
  out += line("wheel angle range",
              "[" + fixed(rad_to_deg(p.steering.angle_min_rad), 1) + ", " + fixed(rad_to_deg(p.steering.angle_max_rad), 1) + "] deg");
  out += line("counter-phase", "max delta_front " + fixed(rad_to_deg(c.max_delta_front_counter_phase_rad), 2) + " deg, min radius " +
                                   fixed(c.min_radius_counter_phase_m, 3) + " m (body origin)");
  out += line("front-only ackermann", "max delta_front " + fixed(rad_to_deg(c.max_delta_front_ackermann_rad), 2) + " deg, min radius " +
                                          fixed(c.min_radius_ackermann_m, 3) + " m (body origin)");
  out += line("crab", "up to +-" + fixed(rad_to_deg(c.max_crab_rad), 2) + " deg");
  out += line("pivot", c.can_pivot ? "yes" : "no (a wheel cannot point along its tangent)");
  out += line("rate", fixed(rad_to_deg(p.steering.rate_max_radps), 1) + " deg/s; straight to full lock in " +
                          fixed(steering_move_time_s(p.steering, p.steering.angle_max_rad), 3) + " s");
  out += "driving\n";
  out += line("reverse", describe_with_origin(p.driving) + (p.driving.lanes_forwards() ? "; lanes forwards" : "; lanes either way") +
                             "; plan --reverse, --max-reverse-m override it");
  out += "firmware units\n";
  out += line("stepper", fixed(u.steps_per_rad() * kPi / 180.0, 3) + " steps/deg, resolution " +
                             fixed(rad_to_deg(2.0 * u.max_angle_error_rad()), 4) + " deg");
  out += line("encoder", fixed(u.counts_per_wheel_rev(), 0) + " counts per wheel turn; 1 count per tick at " + fixed(u.tick_hz(), 0) +
                             " Hz = " + fixed(u.speed_per_count_per_tick_mps(), 4) + " m/s");
  out += line("top speed", fixed(p.drive.max_speed_mps, 3) + " m/s = " + fixed(u.speed_to_counts_per_tick(p.drive.max_speed_mps), 1) +
                               " counts per tick, " + fixed(u.speed_to_counts_per_tick(p.drive.max_speed_mps) * u.tick_hz() / 1000.0, 1) +
                               " k edges/s per wheel");
  // What the firmware will be told, and that it fits (exit 2 naming the field if not).
  const link::protocol::Config cfg = link::to_wire_config(p, 200);
  out += line("CONFIG", "steering " + std::to_string(cfg.angle_min_steps[0]) + " .. " + std::to_string(cfg.angle_max_steps[0]) +
                            " steps at up to " + std::to_string(cfg.steer_rate_steps_s) + " steps/s, braking " +
                            std::to_string(cfg.brake_decel_x16) + "/16 counts per tick per tick (" + fixed(p.drive.brake_decel_mps2, 2) +
                            " m/s^2)" + (p.drive.driver_brake ? ", driver brake" : "") + "; top speed below the firmware's " +
                            std::to_string(link::protocol::kMaxPlausibleCountsPerTick) + " counts per tick");
  emit(o.out_path, out);
  return 0;
}

}  // namespace

Run add_vehicle_command(CLI::App& app) {
  auto o = std::make_shared<VehicleOptions>();
  CLI::App* cmd = app.add_subcommand("vehicle", "Vehicle profiles");
  cmd->require_subcommand(1);
  CLI::App* check =
      cmd->add_subcommand("check", "Validate a vehicle profile and print what it implies (turning radii, crab range, firmware resolution)");
  check->footer("Exit codes: 0 valid, 2 invalid (the message names the file and the field).");
  check->add_option("--vehicle", o->vehicle_path, "Vehicle profile (YAML)")->required();
  check->add_option("--out", o->out_path, "Write to this file (atomically) instead of stdout");
  return [o] { return run_check(*o); };
}

}  // namespace rowpilot::cli
