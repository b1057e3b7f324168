// rowpilot plan: plan a whole field with the 4WIS motion model.

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>

#include "atomic_write.hpp"
#include "commands.hpp"
#include "plan_output.hpp"
#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/pipeline/field_plan.hpp"
#include "rowpilot/pipeline/progress.hpp"
#include "rowpilot/planner/trajectory_io.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"

namespace rowpilot::cli {
namespace {

// What plan and smooth share: the field and vehicle, the lanes, the speeds and the grid.
struct FieldMotionOptions {
  std::string field_path, vehicle_path;
  std::string lanes = "auto";
  double lane_speed_mps = 1.0;
  double transition_speed_mps = planner::MotionLimits{}.transition_speed_mps;
  std::optional<double> transit_speed_mps;  // none: no cap of its own
  double lateral_accel_mps2 = 1.0;
  double grid_resolution_m = 0.1;
  maps::FieldLoadOptions load;  // the top-level --role-attribute and --role-map

  void add_to(CLI::App* cmd, const char* field_help) {
    cmd->add_option("--field", field_path, field_help)->required();
    cmd->add_option("--vehicle", vehicle_path, "Vehicle profile YAML")->required();
    cmd->add_option("--lanes", lanes, "Lane placement: " + described(maps::kLanePlacements))
        ->check(CLI::IsMember(choices(maps::kLanePlacements)))
        ->capture_default_str();
    cmd->add_option("--lane-speed", lane_speed_mps, "Cruise speed in lanes, m/s (capped by the counter-phase limit)")
        ->capture_default_str();
    cmd->add_option("--transition-speed", transition_speed_mps,
                    "Top speed of the transitions between lanes, m/s; below it the mode's limit, the lateral acceleration on arcs and the "
                    "steering rate set it")
        ->capture_default_str();
    cmd->add_option("--transit-speed", transit_speed_mps,
                    "Top speed of the transits (from the start, to the end, between regions), m/s; by default none of its own: the mode's "
                    "limit, the lateral acceleration on arcs and the steering rate set it");
    cmd->add_option("--lateral-accel", lateral_accel_mps2, "Lateral acceleration limit on arcs, m/s^2")->capture_default_str();
    cmd->add_option("--grid-resolution", grid_resolution_m, "Collision grid resolution, m")->capture_default_str();
  }
  planner::MotionLimits limits() const {
    planner::MotionLimits l;
    l.transition_speed_mps = transition_speed_mps;
    l.transit_speed_mps = transit_speed_mps;
    l.max_lateral_accel_mps2 = lateral_accel_mps2;
    return l;
  }
  maps::LaneOptions lane_options() const {
    maps::LaneOptions lo;
    lo.placement = maps::parse_lane_placement(lanes).value_or(maps::LanePlacement::automatic);
    lo.grid_resolution_m = grid_resolution_m;
    return lo;
  }
};

// The flag that sets a library option, by the option's key (Error::options):
// the library checks every value and names it by its key, plan and smooth
// name it as the user set it.
std::string flag_of(std::string_view key) {
  static const std::map<std::string_view, std::string_view> flags = {
      {"lane_speed_mps", "--lane-speed"},
      {"transition_speed_mps", "--transition-speed"},
      {"transit_speed_mps", "--transit-speed"},
      {"max_lateral_accel_mps2", "--lateral-accel"},
      {"grid_resolution_m", "--grid-resolution"},
      {"sample_spacing_m", "--spacing"},
      {"ompl_collision_checks", "--ompl-budget"},
      {"ompl_retry_collision_checks", "--ompl-retry-budget"},
      {"transit_collision_checks", "--transit-budget"},
      {"time_limit_s", "--time-limit"},
      {"allow_partial", "--allow-partial"},
      {"start", "--start"},
      {"end", "--end"},
      {"lanes", "--resume"},
  };
  const auto it = flags.find(option_member(key));
  return it == flags.end() ? std::string() : std::string(it->second);
}

// Runs a command with the library's option keys in its errors named by their flags.
template <class Command>
int naming_flags(Command&& command) {
  try {
    return command();
  } catch (const Error& e) {
    throw e.respelled(flag_of);
  }
}

pipeline::PreparedField load(const FieldMotionOptions& o, const VehicleProfile& vehicle) {
  return pipeline::prepare_field(o.field_path, vehicle, o.lane_options(), o.load);
}

struct PlanCliOptions {
  FieldMotionOptions common;
  std::string pattern = "snake";
  std::string headland_mode = "auto";
  std::string start, end;
  double spacing_m = 0.1;
  std::size_t ompl_budget = planner::TransitionOptions{}.ompl_collision_checks;
  std::size_t ompl_retry_budget = planner::PlanOptions{}.ompl_retry_collision_checks;
  std::size_t transit_budget = planner::PlanOptions{}.transit_collision_checks;
  double time_limit_s = planner::PlanOptions{}.time_limit_s;
  std::uint64_t seed = 1;
  bool allow_partial = false;
  std::string reverse;                  // empty: the vehicle profile's
  std::optional<double> max_reverse_m;  // implies --reverse transitions when that is not given
  std::string out_path, csv_path, geojson_path, svg_path;
  std::string resume_path;  // a progress file: plan the lanes it has not done
  bool explain = false;
  bool quiet = false;
  bool no_smooth = false;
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

// The profile's reverse policy with --reverse and --max-reverse-m over it.
DrivingPolicy driving_policy(const PlanCliOptions& o, const VehicleProfile& vehicle) {
  return with_reverse_options(vehicle.driving, o.reverse.empty() ? std::nullopt : std::optional<std::string>(o.reverse), o.max_reverse_m);
}

int run_plan(const PlanCliOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  planner::PlanOptions po;
  po.pattern = planner::pattern_named(o.pattern, "--pattern");
  po.transition.mode = planner::headland_mode_named(o.headland_mode, "--headland-mode");
  po.limits = o.common.limits();
  po.sample_spacing_m = o.spacing_m;
  po.lane_speed_mps = o.common.lane_speed_mps;
  po.transition.ompl_collision_checks = o.ompl_budget;
  po.ompl_retry_collision_checks = o.ompl_retry_budget;
  po.transit_collision_checks = o.transit_budget;
  po.time_limit_s = o.time_limit_s;
  po.allow_partial = o.allow_partial;
  po.seed = o.seed;
  if (!o.start.empty()) po.start = parse_pose(o.start, "--start");
  if (!o.end.empty()) po.end = parse_pose(o.end, "--end");
  po.validate();  // before the field is loaded
  o.common.lane_options().validate();

  const VehicleProfile vehicle = load_vehicle_profile(o.common.vehicle_path);
  po.driving = driving_policy(o, vehicle);
  const pipeline::PreparedField loaded = load(o.common, vehicle);
  const maps::Field& field = loaded.field;
  const maps::FieldLayout& layout = loaded.layout;

  const bool tty = ::isatty(STDERR_FILENO) != 0;
  if (!o.quiet) {
    std::cerr << "planning " << layout.lanes.size() << " lanes of '" << field.name << "' (" << planner::to_string(po.pattern)
              << ", headland " << o.headland_mode << ", reversing " << describe_with_origin(*po.driving) << ")\n";
    po.progress = [tty, last = std::size_t{0}](std::size_t done, std::size_t total) mutable {
      if (tty) {
        std::cerr << "\r  lane " << done << " / " << total << std::flush;
        if (done == total) std::cerr << "\n";
      } else if (done == total || done >= last + 100) {
        std::cerr << "  lane " << done << " / " << total << "\n";
        last = done;
      }
    };
  }
  pipeline::PlanJob job;
  job.plan = std::move(po);
  if (o.no_smooth) job.smooth.reset();
  if (!o.resume_path.empty()) {
    const pipeline::FieldProgress progress = pipeline::load_progress(o.resume_path);
    job = pipeline::rest_of_field(loaded, progress, std::move(job), o.resume_path);
    if (!o.quiet) {
      std::cerr << "resuming: " << progress.done.size() << " of " << progress.lanes.size() << " lanes done, planning the other "
                << job.plan.lanes->size() << " from (" << fixed(job.plan.start->x_m, 2) << ", " << fixed(job.plan.start->y_m, 2) << ")\n";
    }
  }
  const pipeline::FieldPlan result = pipeline::plan_field(loaded, job);
  const planner::Plan& plan = result.plan;
  const std::string smoothing = result.smoothing ? pipeline::smoothing_report(*result.smoothing, o.explain) : "";
  const double planning_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  write_file_atomically(o.out_path, planner::trajectory_to_json(plan.trajectory));
  if (!o.csv_path.empty()) write_file_atomically(o.csv_path, planner::trajectory_to_csv(plan.trajectory));
  if (!o.geojson_path.empty()) write_file_atomically(o.geojson_path, plan_to_geojson(plan, field));
  if (!o.svg_path.empty()) draw_plan(o.svg_path, plan, field, layout);
  if (o.explain) std::cout << pipeline::explain(plan);
  std::cout << smoothing << pipeline::summary(plan, layout, planner::MotionModel(loaded.vehicle, job.plan.limits), planning_s);
  return 0;
}

}  // namespace

Run add_plan_command(CLI::App& app, const FieldLoadFlags& load) {
  auto o = std::make_shared<PlanCliOptions>();
  CLI::App* cmd = app.add_subcommand("plan", "Plan every lane of a field and its headland transitions (docs/planner.md)");
  o->common.add_to(cmd, "Field file (GeoJSON, WKT, fiboa, ISO 11783 TASKDATA.XML)");
  cmd->add_option("--pattern", o->pattern, "Lane order: snake, skip:K or optimal")->capture_default_str();
  cmd->add_option("--headland-mode", o->headland_mode,
                  "Transitions allowed between lanes of one region: " + described(planner::kHeadlandModes) + " (transits use any)")
      ->capture_default_str();
  cmd->add_option("--start", o->start, "Start pose X,Y,YAW (m, m, deg CCW from east); default: the free pose nearest the field's entrance");
  cmd->add_option("--end", o->end, "End pose X,Y,YAW; default: the start");
  cmd->add_option("--spacing", o->spacing_m, "Trajectory sample spacing, m")->capture_default_str();
  cmd->add_option("--ompl-budget", o->ompl_budget,
                  "OMPL search budget per transition, in collision checks (not time: plans are the same on any machine)")
      ->capture_default_str();
  cmd->add_option("--ompl-retry-budget", o->ompl_retry_budget,
                  "Budget of the second search, through the whole field, for a lane the first cannot reach, in collision checks")
      ->capture_default_str();
  cmd->add_option("--transit-budget", o->transit_budget,
                  "Budget of the RRT* search that shortens a transit (start, end, between regions) when the first way reverses or wanders, "
                  "in collision checks; 0: none")
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of every OMPL search (the same inputs and seed give the same plan)")->capture_default_str();
  cmd->add_option("--time-limit", o->time_limit_s, "Outer safety limit, s of wall-clock time: beyond it planning fails (exit 3); 0: none")
      ->capture_default_str();
  cmd->add_flag("--allow-partial", o->allow_partial,
                "Plan every lane that can be reached, list the others in the report and the trajectory file, exit 0");
  cmd->add_option("--reverse", o->reverse,
                  "Where the robot may drive backwards: " + described(kReverseUses) +
                      "; default: the vehicle profile's driving.reverse (transitions when it has none)");
  cmd->add_option("--max-reverse-m", o->max_reverse_m,
                  "Longest stretch a transition may reverse in one go, m (implies --reverse transitions); default: the profile's "
                  "driving.max_reverse_m, 3");
  cmd->add_option("--resume", o->resume_path,
                  "A progress file of a stream that stopped (docs/formats.md, \"Progress file\"): plan only the lanes it has not done, "
                  "from its last pose (or --start) to the first plan's end (or --end)");
  cmd->add_option("--out", o->out_path, "Trajectory JSON (docs/formats.md)")->required();
  cmd->add_option("--csv", o->csv_path, "Also the trajectory as CSV");
  cmd->add_option("--geojson", o->geojson_path, "Also the path as GeoJSON (WGS84 when the field is)");
  cmd->add_option("--svg", o->svg_path, "Also a drawing: plan.svg or plan.png");
  cmd->add_flag("--no-smooth", o->no_smooth, "Keep the planned path: stop to re-steer at every joint (no Ceres smoothing)");
  cmd->add_flag("--explain", o->explain, "Print every transition's candidates and why the winner won");
  cmd->add_flag("--quiet", o->quiet, "No progress on stderr");
  cmd->footer(
      "Exit codes: 0 ok, 2 bad input, 3 infeasible: a lane cannot be reached (the message names each such lane,\n"
      "the candidates tried and why; --allow-partial plans the others), the start is not free, no lane fits the\n"
      "vehicle, or the --time-limit ran out.");
  return [o, &load] {
    o->common.load = load.options();
    return naming_flags([&] { return run_plan(*o); });
  };
}

namespace {

struct SmoothCliOptions {
  FieldMotionOptions common;
  std::string plan_path, out_path, csv_path, svg_path;
};

int run_smooth(const SmoothCliOptions& o) {
  const planner::Trajectory planned = planner::load_trajectory(o.plan_path);
  const VehicleProfile vehicle = load_vehicle_profile(o.common.vehicle_path);
  const planner::MotionLimits limits = o.common.limits();
  planner::SmootherOptions so;
  so.lane_speed_mps = o.common.lane_speed_mps;
  limits.validate();  // before the field is loaded
  so.validate();
  o.common.lane_options().validate();
  const pipeline::PreparedField loaded = load(o.common, vehicle);
  const maps::Field& field = loaded.field;
  const maps::FieldLayout& layout = loaded.layout;
  const planner::SmoothResult r = pipeline::smooth(loaded, planned, limits, so);
  write_file_atomically(o.out_path, planner::trajectory_to_json(r.trajectory));
  if (!o.csv_path.empty()) write_file_atomically(o.csv_path, planner::trajectory_to_csv(r.trajectory));
  if (!o.svg_path.empty()) {
    planner::Plan shown;
    shown.trajectory = r.trajectory;
    shown.start = r.trajectory.samples.front().pose();
    draw_plan(o.svg_path, shown, field, layout);
  }
  std::cout << pipeline::smoothing_report(r, true);
  return 0;
}

}  // namespace

Run add_smooth_command(CLI::App& app, const FieldLoadFlags& load) {
  auto o = std::make_shared<SmoothCliOptions>();
  CLI::App* cmd = app.add_subcommand("smooth", "Smooth a planned trajectory with Ceres and re-time it (docs/smoother.md)");
  cmd->add_option("--plan", o->plan_path, "Trajectory JSON from rowpilot plan --no-smooth (or any trajectory)")->required();
  o->common.add_to(cmd, "The field it was planned on (clearance and lane corridors)");
  cmd->add_option("--out", o->out_path, "Smoothed trajectory JSON")->required();
  cmd->add_option("--csv", o->csv_path, "Also as CSV");
  cmd->add_option("--svg", o->svg_path, "Also a drawing: .svg or .png");
  cmd->footer("Exit codes: 0 ok, 2 bad input (the plan, field or profile).");
  return [o, &load] {
    o->common.load = load.options();
    return naming_flags([&] { return run_smooth(*o); });
  };
}

}  // namespace rowpilot::cli
