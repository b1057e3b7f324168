// The rowpilot command-line tool. Exit codes (docs/cli.md):
//   0 ok, 2 bad input, 3 infeasible or planning failed, 4 link or device error.

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "commands.hpp"
#include "rowpilot/core/error.hpp"

#ifndef ROWPILOT_VERSION
#error "ROWPILOT_VERSION must be defined by the build"
#endif

int main(int argc, char** argv) {
  CLI::App app{"rowpilot: trajectory planning and tracking for 4WIS/4WID crop-row robots"};
  app.set_version_flag("--version", std::string("rowpilot ") + ROWPILOT_VERSION + "\nbuilt with " + ROWPILOT_DEPENDENCIES);
  app.require_subcommand(1);
  rowpilot::cli::FieldLoadFlags field_flags;
  field_flags.add(app);
  app.footer(
      "Exit codes: 0 ok, 2 bad input, 3 infeasible or planning failed, 4 link or device error.\n"
      "Run 'rowpilot SUBCOMMAND --help' for the options of each subcommand. --role-attribute and --role-map\n"
      "go before the subcommand: rowpilot --role-map Parcel=boundary map info parcels.shp");

  const rowpilot::cli::Run eds = rowpilot::cli::add_eds_command(app);
  const rowpilot::cli::Run vehicle_check = rowpilot::cli::add_vehicle_command(app);
  const rowpilot::cli::Run map = rowpilot::cli::add_map_command(app, field_flags);
  const rowpilot::cli::Run emulate = rowpilot::cli::add_emulate_command(app);
  const rowpilot::cli::Run stream = rowpilot::cli::add_stream_command(app);
  const rowpilot::cli::Run plan = rowpilot::cli::add_plan_command(app, field_flags);
  const rowpilot::cli::Run smooth = rowpilot::cli::add_smooth_command(app, field_flags);
  const rowpilot::cli::Run track = rowpilot::cli::add_track_command(app);
  const rowpilot::cli::Run bench = rowpilot::cli::add_bench_command(app);
  const rowpilot::cli::Run controllers = rowpilot::cli::add_controllers_command(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version are "errors" with exit code 0 in CLI11.
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  try {
    if (app.got_subcommand("eds")) return eds();
    if (app.got_subcommand("vehicle")) return vehicle_check();
    if (app.got_subcommand("map")) return map();
    if (app.got_subcommand("emulate")) return emulate();
    if (app.got_subcommand("stream")) return stream();
    if (app.got_subcommand("plan")) return plan();
    if (app.got_subcommand("smooth")) return smooth();
    if (app.got_subcommand("track")) return track();
    if (app.got_subcommand("bench")) return bench();
    if (app.got_subcommand("controllers")) return controllers();
    std::cerr << "rowpilot: no subcommand\n";
    return 2;
  } catch (const rowpilot::Error& e) {
    std::cerr << "rowpilot: " << e.what() << "\n";
    return rowpilot::exit_code(e.kind());
  } catch (const std::exception& e) {
    std::cerr << "rowpilot: internal error: " << e.what() << "\n";
    return 1;
  }
}
