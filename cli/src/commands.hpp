#pragma once
// Subcommands of the rowpilot executable. Each registers its options on the
// CLI11 app and returns the function that runs it after parsing; the function
// returns the process exit code or throws rowpilot::Error.

#include <CLI/CLI.hpp>
#include <functional>

namespace rowpilot::cli {

using Run = std::function<int()>;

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
