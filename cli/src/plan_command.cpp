// rowpilot plan: plan a whole field with the 4WIS motion model.

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "atomic_write.hpp"
#include "commands.hpp"
#include "plan_output.hpp"
#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/maps/field_io.hpp"
#include "rowpilot/maps/grid.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/planner/plan.hpp"
#include "rowpilot/planner/trajectory_io.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"

namespace rowpilot::cli {
namespace {

struct PlanCliOptions {
  std::string field_path, vehicle_path;
  std::string pattern = "snake";
  std::string headland_mode = "auto";
  std::string lanes = "auto";
  std::string start, end;
  double spacing_m = 0.1;
  double lane_speed_mps = 1.0;
  double transition_speed_mps = 1.0;
  double lateral_accel_mps2 = 1.0;
  double grid_resolution_m = 0.1;
  double ompl_time_s = 0.5;
  unsigned seed = 1;
  std::string out_path, csv_path, geojson_path, svg_path;
  bool explain = false;
  bool quiet = false;
};

Pose2 parse_pose(const std::string& text, const char* option) {
  std::stringstream in(text);
  double x = 0, y = 0, yaw_deg = 0;
  char c1 = 0, c2 = 0;
  if (!(in >> x >> c1 >> y >> c2 >> yaw_deg) || c1 != ',' || c2 != ',' || !std::isfinite(x) || !std::isfinite(y) ||
      !std::isfinite(yaw_deg)) {
    throw_bad_input(std::string(option) + ": '" + text + "' is not X,Y,YAW (metres in the field frame, degrees CCW from east)");
  }
  return {x, y, wrap_to_pi(deg_to_rad(yaw_deg))};
}

maps::LanePlacement placement(const std::string& s) {
  if (s == "between") return maps::LanePlacement::between;
  if (s == "straddle") return maps::LanePlacement::straddle;
  return maps::LanePlacement::automatic;
}

int run_plan(const PlanCliOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  planner::PlanOptions po;
  const auto pattern = planner::parse_pattern(o.pattern);
  if (!pattern) throw_bad_input("--pattern: '" + o.pattern + "' is not snake, skip:K (K >= 1) or optimal");
  po.pattern = *pattern;
  const auto mode = planner::parse_headland_mode(o.headland_mode);
  if (!mode) throw_bad_input("--headland-mode: '" + o.headland_mode + "' is not auto, uturn, crab or pivot");
  po.transition.mode = *mode;
  const auto positive = [](double v, const char* name, double hi) {
    if (!(v > 0.0 && v <= hi)) throw_bad_input(std::string(name) + " must be in (0, " + fixed(hi, 1) + "]");
  };
  positive(o.spacing_m, "--spacing", 5.0);
  positive(o.lane_speed_mps, "--lane-speed", 20.0);
  positive(o.transition_speed_mps, "--transition-speed", 20.0);
  positive(o.lateral_accel_mps2, "--lateral-accel", 20.0);
  positive(o.grid_resolution_m, "--grid-resolution", 2.0);
  positive(o.ompl_time_s, "--ompl-time", 600.0);
  po.sample_spacing_m = o.spacing_m;
  po.lane_speed_mps = o.lane_speed_mps;
  po.limits.transition_speed_mps = o.transition_speed_mps;
  po.limits.max_lateral_accel_mps2 = o.lateral_accel_mps2;
  po.transition.ompl_time_limit_s = o.ompl_time_s;
  po.seed = o.seed;
  if (!o.start.empty()) po.start = parse_pose(o.start, "--start");
  if (!o.end.empty()) po.end = parse_pose(o.end, "--end");

  const VehicleProfile vehicle = load_vehicle_profile(o.vehicle_path);
  const maps::Field field = maps::load_field(o.field_path);
  maps::LaneOptions lo;
  lo.placement = placement(o.lanes);
  const maps::FieldLayout layout = maps::derive_layout(field, vehicle, lo);
  maps::RasterOptions ro;
  ro.resolution_m = o.grid_resolution_m;
  ro.rows_block = true;
  const maps::DistanceField distance(maps::rasterize(field, ro));

  const bool tty = ::isatty(STDERR_FILENO) != 0;
  if (!o.quiet) {
    std::cerr << "planning " << layout.lanes.size() << " lanes of '" << field.name << "' (" << planner::to_string(po.pattern)
              << ", headland " << o.headland_mode << ")\n";
    po.progress = [tty, last = std::size_t{0}](std::size_t done, std::size_t total) mutable {
      if (tty) {
        std::cerr << "\r  transition " << done << " / " << total << std::flush;
        if (done == total) std::cerr << "\n";
      } else if (done == total || done >= last + 100) {
        std::cerr << "  transition " << done << " / " << total << "\n";
        last = done;
      }
    };
  }
  const planner::Plan plan = planner::plan_field(field, layout, distance, vehicle, po);
  const double planning_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  write_file_atomically(o.out_path, trajectory_to_json(plan.trajectory));
  if (!o.csv_path.empty()) write_file_atomically(o.csv_path, trajectory_to_csv(plan.trajectory));
  if (!o.geojson_path.empty()) write_file_atomically(o.geojson_path, plan_to_geojson(plan, field));
  if (!o.svg_path.empty()) draw_plan(o.svg_path, plan, field, layout);
  if (o.explain) std::cout << explain(plan);
  std::cout << summary(plan, layout, planning_s);
  return 0;
}

}  // namespace

Run add_plan_command(CLI::App& app) {
  auto o = std::make_shared<PlanCliOptions>();
  CLI::App* cmd = app.add_subcommand("plan", "Plan every lane of a field and its headland transitions (docs/planner.md)");
  cmd->add_option("--field", o->field_path, "Field file (GeoJSON, WKT, fiboa, ISO 11783 TASKDATA.XML)")->required();
  cmd->add_option("--vehicle", o->vehicle_path, "Vehicle profile YAML")->required();
  cmd->add_option("--pattern", o->pattern, "Lane order: snake, skip:K or optimal")->capture_default_str();
  cmd->add_option("--headland-mode", o->headland_mode, "Transitions allowed: auto (all), uturn, crab or pivot")->capture_default_str();
  cmd->add_option("--lanes", o->lanes, "Lane placement: auto, between or straddle")
      ->check(CLI::IsMember({"auto", "between", "straddle"}))
      ->capture_default_str();
  cmd->add_option("--start", o->start, "Start pose X,Y,YAW (m, m, deg CCW from east); default: the field's entrance");
  cmd->add_option("--end", o->end, "End pose X,Y,YAW; default: the start");
  cmd->add_option("--spacing", o->spacing_m, "Trajectory sample spacing, m")->capture_default_str();
  cmd->add_option("--lane-speed", o->lane_speed_mps, "Cruise speed in lanes, m/s (capped by the counter-phase limit)")->capture_default_str();
  cmd->add_option("--transition-speed", o->transition_speed_mps, "Top speed in the headland, m/s (capped per mode)")->capture_default_str();
  cmd->add_option("--lateral-accel", o->lateral_accel_mps2, "Lateral acceleration limit on arcs, m/s^2")->capture_default_str();
  cmd->add_option("--grid-resolution", o->grid_resolution_m, "Collision grid resolution, m")->capture_default_str();
  cmd->add_option("--ompl-time", o->ompl_time_s, "OMPL time limit per transition, s")->capture_default_str();
  cmd->add_option("--seed", o->seed, "OMPL random seed (plans are reproducible)")->capture_default_str();
  cmd->add_option("--out", o->out_path, "Trajectory JSON (docs/formats.md)")->required();
  cmd->add_option("--csv", o->csv_path, "Also the trajectory as CSV");
  cmd->add_option("--geojson", o->geojson_path, "Also the path as GeoJSON (WGS84 when the field is)");
  cmd->add_option("--svg", o->svg_path, "Also a drawing: plan.svg or plan.png");
  cmd->add_flag("--explain", o->explain, "Print every transition's candidates and why the winner won");
  cmd->add_flag("--quiet", o->quiet, "No progress on stderr");
  cmd->footer("Exit codes: 0 ok, 2 bad input, 3 a transition or the start cannot be planned (the message names the lanes,\n"
              "the candidates tried and why).");
  return [o] { return run_plan(*o); };
}

}  // namespace rowpilot::cli
