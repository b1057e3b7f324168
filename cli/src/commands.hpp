#pragma once
// Subcommands of the rowpilot executable. Each registers its options on the
// CLI11 app and returns the function that runs it after parsing; the function
// returns the process exit code or throws rowpilot::Error.

#include <CLI/CLI.hpp>
#include <functional>

#include "rowpilot/maps/field_io.hpp"

namespace rowpilot::cli {

using Run = std::function<int()>;

// How every command reads field files (the top-level --role-attribute and
// --role-map options).
maps::FieldLoadOptions& field_load_options();
// Registers those options on the top-level app; call before parsing, and
// `apply` after.
struct FieldLoadFlags {
  std::string role_attribute = "role";
  std::string role_map;
  void add(CLI::App& app);
  void apply() const;
};

Run add_eds_command(CLI::App& app);
Run add_vehicle_command(CLI::App& app);
Run add_map_command(CLI::App& app);
Run add_emulate_command(CLI::App& app);
Run add_stream_command(CLI::App& app);
Run add_plan_command(CLI::App& app);
Run add_smooth_command(CLI::App& app);
Run add_track_command(CLI::App& app);
Run add_bench_command(CLI::App& app);

}  // namespace rowpilot::cli
