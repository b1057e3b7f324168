#pragma once
// Subcommands of the rowpilot executable. Each registers its options on the
// CLI11 app and returns the function that runs it after parsing; the function
// returns the process exit code or throws rowpilot::Error.

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "rowpilot/maps/field_io.hpp"

namespace rowpilot::cli {

using Run = std::function<int()>;

// The names of a table of choices (core/named.hpp), for CLI::IsMember.
template <class Table>
std::vector<std::string> choices(const Table& table) {
  std::vector<std::string> out;
  out.reserve(table.size());
  for (const auto& n : table) out.emplace_back(n.name);
  return out;
}

// How the commands that read field files read them: the top-level
// --role-attribute and --role-map options. `add` registers them before
// parsing; `options` gives what they say after (bad_input for a bad map).
struct FieldLoadFlags {
  std::string role_attribute = "role";
  std::string role_map;
  void add(CLI::App& app);
  [[nodiscard]] maps::FieldLoadOptions options() const;
};

Run add_eds_command(CLI::App& app);
Run add_vehicle_command(CLI::App& app);
Run add_map_command(CLI::App& app, const FieldLoadFlags& load);
Run add_emulate_command(CLI::App& app);
Run add_stream_command(CLI::App& app);
Run add_plan_command(CLI::App& app, const FieldLoadFlags& load);
Run add_smooth_command(CLI::App& app, const FieldLoadFlags& load);
Run add_track_command(CLI::App& app);
Run add_bench_command(CLI::App& app);
Run add_controllers_command(CLI::App& app);

}  // namespace rowpilot::cli
