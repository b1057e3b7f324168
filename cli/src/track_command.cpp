// rowpilot track, rowpilot bench and rowpilot controllers: closed-loop path
// following on the simulator, and the controller table.

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>

#include "atomic_write.hpp"
#include "chart.hpp"
#include "commands.hpp"
#include "field_plot.hpp"
#include "output.hpp"
#include "plot.hpp"
#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/pipeline/bench_suite.hpp"
#include "rowpilot/planner/trajectory_io.hpp"
#include "rowpilot/tracker/run.hpp"
#include "rowpilot/tracker/scenarios.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"
#include "track_options.hpp"

namespace rowpilot::cli {
namespace {

using namespace tracker;

// The planned path and each run's actual path.
void draw_runs(const std::string& path, const planner::Trajectory& plan,
               const std::vector<std::pair<std::string, const RunResult*>>& runs) {
  std::vector<std::pair<std::string, std::vector<Vec2>>> driven;
  for (const auto& [name, run] : runs) {
    std::vector<Vec2> actual;
    for (const RunLogRow& r : run->log) actual.push_back({r.pose.x_m, r.pose.y_m});
    driven.emplace_back(name, std::move(actual));
  }
  draw_driven_paths(path, plan, driven, "planned (grey) and driven paths");
}

// Cross-track error over time, one line per run, with gaps where the robot stands (re-steering, pivoting).
void draw_cross_track(const std::string& path, const std::string& title,
                      const std::vector<std::pair<std::string, const RunResult*>>& runs) {
  ChartPanel panel{"cross-track error of the true pose (cm)", {}, {{0.0, "", {0.5, 0.5, 0.5}}}};
  for (std::size_t k = 0; k < runs.size(); ++k) {
    ChartSeries s{runs[k].first, {}, series_colour(k)};
    for (const RunLogRow& r : runs[k].second->log) {
      s.points.push_back({r.t_s, r.phase == TrackerPhase::drive ? 100.0 * r.cross_track_m : std::nan("")});
    }
    panel.series.push_back(std::move(s));
  }
  draw_chart(path, title + ": cross-track error (gaps: standing to re-steer or pivot)", "time (s)", {panel});
}

// The front-left wheel's commanded steering angle against the range, and
// every run's fastest commanded steering rate against the rate limit.
void draw_steering(const std::string& path, const std::string& title, const VehicleProfile& v,
                   const std::vector<std::pair<std::string, const RunResult*>>& runs) {
  const Colour limit{0.7, 0.0, 0.0};
  ChartPanel angle{"front-left wheel angle, commanded (deg)",
                   {},
                   {{rad_to_deg(v.steering.angle_max_rad), "steering range", limit}, {rad_to_deg(v.steering.angle_min_rad), "", limit}}};
  ChartPanel rate{"fastest wheel's commanded steering rate (deg/s)",
                  {},
                  {{rad_to_deg(v.steering.rate_max_radps), "rate limit", limit}, {-rad_to_deg(v.steering.rate_max_radps), "", limit}}};
  for (std::size_t k = 0; k < runs.size(); ++k) {
    ChartSeries a{runs[k].first, {}, series_colour(k)}, r{runs[k].first, {}, series_colour(k), 1.0};
    const std::vector<RunLogRow>& log = runs[k].second->log;
    for (std::size_t i = 0; i < log.size(); ++i) {
      a.points.push_back({log[i].t_s, rad_to_deg(log[i].setpoints[0].angle_rad)});
      if (i == 0) continue;
      const double dt = log[i].t_s - log[i - 1].t_s;
      double fastest = 0.0;
      for (std::size_t w = 0; w < 4; ++w) {
        const double q = (log[i].setpoints[w].angle_rad - log[i - 1].setpoints[w].angle_rad) / dt;
        if (std::abs(q) > std::abs(fastest)) fastest = q;
      }
      r.points.push_back({log[i].t_s, rad_to_deg(fastest)});
    }
    angle.series.push_back(std::move(a));
    rate.series.push_back(std::move(r));
  }
  draw_chart(path, title + ": steering commanded against the actuators' limits", "time (s)", {angle, rate});
}

// One scenario's cells in OMPL's benchmark log format (ompl::tools::Benchmark::
// saveResultsToStream), the controllers as its "planners" and the seeds as its
// runs, so that ompl_benchmark_statistics.py and Planner Arena compare them.
std::string ompl_log(const pipeline::BenchSuite& suite, std::size_t condition, std::size_t scenario) {
  const Scenario& sc = suite.scenarios[condition][scenario];
  const tracker::SimOptions& base = suite.conditions[condition].sim;
  std::vector<const pipeline::BenchCell*> cells;
  for (const pipeline::BenchCell& c : suite.cells) {
    if (c.condition == condition && c.scenario == scenario && c.not_driveable.empty()) cells.push_back(&c);
  }
  std::ostringstream o;
  o << "OMPL version 1.5\nExperiment rowpilot tracking: " << sc.name << " (" << suite.conditions[condition].name
    << ")\n0 experiment properties\n"
    << "Running on rowpilot\nStarting at 1970-01-01 00:00:00\n<<<|\nrowpilot closed-loop simulator: pose noise " << base.pose_noise_m
    << " m, latency " << base.latency_s << " s, mu " << base.mu << "\n|>>>\n<<<|\n|>>>\n"
    << 1 << " is the random seed\n"
    << 3.0 * sc.plan.duration_s() + 30.0 << " seconds per run\n0 MB per run\n"
    << suite.seeds << " runs per planner\n0 seconds spent to collect the data\n0 enum types\n"
    << cells.size() << " planners\n";
  for (const pipeline::BenchCell* c : cells) {
    o << "tracker_" << c->controller << "\n0 common properties\n9 properties for each run\n"
      << "time REAL\nsolved BOOLEAN\ncross track rms REAL\ncross track p95 REAL\ncross track max REAL\nheading rms REAL\n"
      << "peak steering rate REAL\nlimited count INTEGER\ndistance REAL\n"
      << c->runs.size() << " runs\n";
    for (const RunMetrics& m : c->runs) {
      o << m.time_s << "; " << (m.finished ? 1 : 0) << "; " << m.cross_track_rms_m << "; " << m.cross_track_p95_m << "; "
        << m.cross_track_max_m << "; " << m.heading_rms_rad << "; " << m.peak_steer_rate_radps << "; " << m.limited_steps + m.stopped_steps
        << "; " << m.distance_m << "; \n";
    }
    o << ".\n";
  }
  return o.str();
}

// One case of the paper's bench over time, as its Fig. 8-10 draw them: each
// wheel's speed (m/s) from the exact kinematics (solid), what the simulated
// loops' encoders measured (dashed) and the paper's eq. (4) (faint).
void draw_wheel_speeds(const std::string& path, const PaperBenchTrace& exact, const PaperBenchTrace& paper) {
  const char* names[4] = {"fl", "fr", "rl", "rr"};
  ChartPanel panel{"wheel speed (m/s)", {}, {}};
  for (std::size_t i = 0; i < 4; ++i) {
    Colour faint = series_colour(i);
    faint.a = 0.4;
    ChartSeries ref{std::string(names[i]) + " exact", {}, series_colour(i), 1.4};
    ChartSeries meas{std::string(names[i]) + " simulated loop", {}, series_colour(i), 1.1, true};
    ChartSeries eq4{std::string(names[i]) + " paper eq. (4)", {}, faint, 0.8};
    for (std::size_t k = 0; k < exact.t_s.size(); ++k) {
      ref.points.push_back({exact.t_s[k], exact.reference_mps[k][i]});
      meas.points.push_back({exact.t_s[k], exact.measured_mps[k][i]});
    }
    for (std::size_t k = 0; k < paper.t_s.size(); ++k) eq4.points.push_back({paper.t_s[k], paper.reference_mps[k][i]});
    panel.series.push_back(std::move(ref));
    panel.series.push_back(std::move(meas));
    panel.series.push_back(std::move(eq4));
  }
  draw_chart(path, std::string(to_string(exact.c)) + ": wheel speeds (in counter-phase fl = rl and fr = rr)", "time (s)", {panel});
}

struct TrackCli {
  std::string plan_path, vehicle_path, controller = "mpc", log_path, svg_path;
  std::vector<std::string> gains;
  SimCli sim;
};

int run_track(const TrackCli& o) {
  const tracker::Gains gains = parse_gains(o.gains);
  const ControllerInfo& info = controller_named(o.controller, "--controller");
  const SimOptions so = o.sim.options();
  const planner::Trajectory plan = planner::load_trajectory(o.plan_path);
  const VehicleProfile vehicle = load_vehicle_profile(o.vehicle_path);
  if (const auto why = why_not_driveable(info, plan, vehicle)) throw_bad_input(o.plan_path + ": " + *why);
  RunOptions ro;
  ro.control_hz = o.sim.rate_hz;
  TrackerConfig config{o.controller, gains, so.latency_s, so.seed};
  const RunResult r = run_closed_loop(plan, vehicle, config, so, ro);
  if (!o.log_path.empty()) write_file_atomically(o.log_path, pipeline::run_log_csv(r));
  if (!o.svg_path.empty()) draw_runs(o.svg_path, plan, {{o.controller, &r}});
  const RunMetrics& m = r.metrics;
  std::cout << "track: " << o.plan_path << " with " << o.controller << (m.finished ? ", finished" : ", NOT finished (time limit)") << "\n"
            << "  cross-track  rms " << fixed(100 * m.cross_track_rms_m, 2) << " cm, p95 " << fixed(100 * m.cross_track_p95_m, 2)
            << " cm, max " << fixed(100 * m.cross_track_max_m, 2) << " cm\n"
            << "  heading      rms " << fixed(rad_to_deg(m.heading_rms_rad), 2) << " deg\n"
            << "  wheel speed  error " << fixed(m.wheel_speed_error_pct[0], 2) << " / " << fixed(m.wheel_speed_error_pct[1], 2) << " / "
            << fixed(m.wheel_speed_error_pct[2], 2) << " / " << fixed(m.wheel_speed_error_pct[3], 2) << " % (fl/fr/rl/rr)\n"
            << "  scrub        " << fixed(m.scrub_rms_mps, 4) << " m/s rms (forward-kinematics residual)\n"
            << "  steering     peak rate " << fixed(rad_to_deg(m.peak_steer_rate_radps), 1) << " deg/s (limit "
            << fixed(rad_to_deg(vehicle.steering.rate_max_radps), 1) << "), peak acceleration "
            << fixed(rad_to_deg(m.peak_steer_accel_radps2), 1) << " deg/s^2 (limit "
            << fixed(rad_to_deg(vehicle.steering.accel_max_radps2), 1) << "), travel " << fixed(rad_to_deg(m.steer_travel_rad), 0)
            << " deg per wheel\n"
            << "  time " << fixed(m.time_s, 1) << " s (planned " << fixed(plan.duration_s(), 1) << " s), distance "
            << fixed(m.distance_m, 1) << " m, lanes " << m.lanes_completed << " of " << m.lanes_total << "\n"
            << "  envelope     limited the command in " << m.limited_steps << " steps (" << m.non_rigid_steps
            << " without a rigid twist), safe stops " << m.stopped_steps << "\n";
  return m.finished ? 0 : 3;
}

struct BenchCli {
  std::string vehicle_path, suite = "default", conditions = "base", out_path, plots_dir, ompl_logs_dir;
  std::vector<std::string> controllers, gains, plans;
  double speed_mps = 1.0;
  int seeds = 20, jobs = 0;
  bool noise_floor = false;
  SimCli sim;
  bool sim_given = false, speed_given = false;
};

// A scenario's name as a file name: letters and digits, '_' for the rest.
std::string file_stem(const std::string& name) {
  std::string file = name;
  for (char& ch : file) ch = std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
  return file;
}

void run_paper_suite(const BenchCli& o, const VehicleProfile& vehicle, nlohmann::json& report) {
  const PaperBench bench = paper_bench(vehicle, o.sim.seed);
  std::cout << "the paper's bench (wheels off the ground, V = 2.778 m/s, counter-phase), simulated wheel loops\n"
            << pad("case", 12) << pad("t_s", 6) << pad("delta", 7) << "  " << pad("source", 16) << pad("V_fl", 8) << pad("V_fr", 8)
            << pad("V_rl", 8) << pad("V_rr", 8) << pad("err_%", 8) << "\n";
  report["suite"] = "paper";
  for (const PaperBenchRow& r : bench.rows) {
    const std::string mapping = r.mapping == EdsMapping::exact ? "exact" : "paper eq. 4";
    const auto line = [&](const std::string& source, const std::array<double, 4>& v, const std::string& err) {
      std::cout << pad(std::string(to_string(r.c)), 12) << pad(fixed(r.t_s, 0), 6) << pad(fixed(r.delta_deg, 0), 7) << "  "
                << pad(source, 16);
      for (double x : v) std::cout << pad(fixed(x, 3), 8);
      std::cout << pad(err, 8) << "\n";
    };
    line(mapping + " ref", r.reference_mps, "");
    line(mapping + " sim", r.simulated_mps, fixed(r.max_error_pct, 2));
    if (r.mapping == EdsMapping::paper) {
      for (const PaperTableRow& t : paper_table2(r.c)) {
        if (t.t_s != r.t_s) continue;
        line("Table 2 sim", {t.sim_mps[0], t.sim_mps[1], t.sim_mps[2], t.sim_mps[3]}, "");
        line("Table 2 exp", {t.exp_mps[0], t.exp_mps[1], t.exp_mps[2], t.exp_mps[3]}, "");
      }
    }
    report["rows"].push_back({{"case", to_string(r.c)},
                              {"t_s", r.t_s},
                              {"delta_deg", r.delta_deg},
                              {"mapping", mapping},
                              {"reference_mps", r.reference_mps},
                              {"simulated_mps", r.simulated_mps},
                              {"max_error_pct", r.max_error_pct}});
  }
  if (o.plots_dir.empty()) return;
  std::filesystem::create_directories(o.plots_dir);
  for (const PaperBenchTrace& exact : bench.traces) {
    if (exact.mapping != EdsMapping::exact) continue;
    for (const PaperBenchTrace& paper : bench.traces) {
      if (paper.c != exact.c || paper.mapping != EdsMapping::paper) continue;
      const auto file = std::filesystem::path(o.plots_dir) / (std::string(to_string(exact.c)) + "_wheel_speeds.svg");
      draw_wheel_speeds(file.string(), exact, paper);
      std::cerr << "wrote " << file.string() << "\n";
    }
  }
}

std::string describe(const pipeline::BenchCondition& c) {
  const SimOptions& s = c.sim;
  std::string pose = s.pose_error == PoseErrorKind::white ? "white " + fixed(100 * s.pose_noise_m, 1) + " cm pose noise" : "RTK pose error";
  if (s.fix_losses_per_hour) pose += " (fix lost " + compact(*s.fix_losses_per_hour) + "/h)";
  return c.name + ": " + fixed(c.speed_mps, c.speed_mps == std::round(c.speed_mps * 10) / 10 ? 1 : 3) + " m/s, " +
         (s.side_slope_rad != 0.0 ? fixed(rad_to_deg(s.side_slope_rad), 0) + " deg side slope" : "flat") +
         (s.grade_rad != 0.0 ? ", " + fixed(rad_to_deg(s.grade_rad), 0) + " deg grade" : "") + ", mu " + compact(s.mu) + ", " + pose +
         ", latency " + fixed(1000 * s.latency_s, 0) + " ms" + (s.body == BodyModel::kinematic ? ", kinematic body" : "") +
         (s.perfect_actuators ? ", perfect actuators" : "");
}

// The cells' table, one condition after another.
void print_suite(const pipeline::BenchSuite& suite, const VehicleProfile& v) {
  std::cout << "path following: " << suite.seeds << " seeds per cell; cross-track of the true pose while driving, median over the seeds"
            << " [95 % interval of the median], worst run's max; steering: the fastest rate any setpoint asked for\n";
  for (std::size_t c = 0; c < suite.conditions.size(); ++c) {
    std::cout << "\ncondition " << describe(suite.conditions[c]) << "\n"
              << pad("scenario", 16) << pad("controller", 18) << pad("xt_rms", 8) << pad("xt_p95 [95% CI]", 22) << pad("xt_max", 8)
              << pad("steer", 8) << pad("finished", 10) << "\n"
              << pad("", 16) << pad("", 18) << pad("cm", 8) << pad("cm", 22) << pad("cm", 8) << pad("deg/s", 8) << "\n";
    for (const pipeline::BenchCell& cell : suite.cells) {
      if (cell.condition != c) continue;
      const std::string& name = suite.scenarios[c][cell.scenario].name;
      if (!cell.not_driveable.empty()) {
        std::cout << pad(name, 16) << pad(cell.controller, 18) << "  not driveable: " << cell.not_driveable << "\n";
        continue;
      }
      const auto cm = [](double m, int d = 2) { return fixed(100.0 * m, d); };
      std::cout << pad(name, 16) << pad(cell.controller, 18) << pad(cm(cell.rms.median), 8)
                << pad(cm(cell.p95.median) + " [" + cm(cell.p95.ci_lo) + ", " + cm(cell.p95.ci_hi) + "]", 22) << pad(cm(cell.max.max, 1), 8)
                << pad(fixed(rad_to_deg(cell.peak_steer_rate_radps), 0), 8)
                << pad(std::to_string(cell.finished) + "/" + std::to_string(cell.runs.size()), 10) << "\n";
    }
  }
  std::cout << "\nsteering rate limit " << fixed(rad_to_deg(v.steering.rate_max_radps), 0) << " deg/s, acceleration limit "
            << fixed(rad_to_deg(v.steering.accel_max_radps2), 0) << " deg/s^2\n";
}

nlohmann::json suite_json(const pipeline::BenchSuite& suite) {
  nlohmann::json j;
  j["suite"] = "default";
  j["seeds"] = suite.seeds;
  for (const pipeline::BenchCondition& c : suite.conditions) j["conditions"].push_back(pipeline::condition_json(c));
  for (const std::string& name : suite.controllers) {
    const ControllerInfo& info = controller_named(name, "controllers");
    j["controllers"].push_back({{"name", info.name}, {"label", info.label}, {"steers_rear", info.can.steers_rear}});
  }
  j["cells"] = nlohmann::json::array();
  for (const pipeline::BenchCell& cell : suite.cells) {
    nlohmann::json x = {{"condition", suite.conditions[cell.condition].name},
                        {"scenario", suite.scenarios[cell.condition][cell.scenario].name},
                        {"controller", cell.controller}};
    if (!cell.not_driveable.empty()) {
      x["not_driveable"] = cell.not_driveable;
    } else {
      x["cross_track_rms_m"] = pipeline::seed_stats_json(cell.rms);
      x["cross_track_p95_m"] = pipeline::seed_stats_json(cell.p95);
      x["cross_track_max_m"] = pipeline::seed_stats_json(cell.max);
      x["finished"] = cell.finished;
      x["peak_steer_rate_deg_s"] = rad_to_deg(cell.peak_steer_rate_radps);
      x["peak_steer_accel_deg_s2"] = rad_to_deg(cell.peak_steer_accel_radps2);
      for (const RunMetrics& m : cell.runs) x["runs"].push_back(pipeline::metrics_json(m));
    }
    j["cells"].push_back(std::move(x));
  }
  return j;
}

// Each scenario's OMPL benchmark log and drawings (of the first condition), as asked for.
void write_scenario_files(const BenchCli& o, const VehicleProfile& vehicle, const pipeline::BenchSuite& suite) {
  for (std::size_t i = 0; i < suite.scenarios.front().size(); ++i) {
    const Scenario& sc = suite.scenarios.front()[i];
    const std::string file = file_stem(sc.name);
    if (!o.ompl_logs_dir.empty()) {
      std::filesystem::create_directories(o.ompl_logs_dir);
      write_file_atomically(std::filesystem::path(o.ompl_logs_dir) / (file + ".log"), ompl_log(suite, 0, i));
    }
    if (o.plots_dir.empty()) continue;
    std::filesystem::create_directories(o.plots_dir);
    std::vector<std::pair<std::string, const RunResult*>> named;
    for (const pipeline::BenchCell& c : suite.cells) {
      if (c.condition == 0 && c.scenario == i && c.first) named.emplace_back(c.controller, &*c.first);
    }
    const std::filesystem::path dir(o.plots_dir);
    draw_runs((dir / (file + ".svg")).string(), sc.plan, named);
    draw_cross_track((dir / (file + "_cross_track.svg")).string(), sc.name, named);
    draw_steering((dir / (file + "_steering.svg")).string(), sc.name, vehicle, named);
  }
}

// A progress bar on a terminal.
std::function<void(std::size_t, std::size_t)> progress_bar(const std::string& what) {
  if (::isatty(STDERR_FILENO) == 0) return {};
  return [what](std::size_t done, std::size_t total) {
    std::cerr << "\r  " << what << " [" << std::string(done * 30 / total, '#') << std::string(30 - done * 30 / total, '.') << "] " << done
              << "/" << total << (done == total ? "\n" : "") << std::flush;
  };
}

void run_default_suite(const BenchCli& o, const VehicleProfile& vehicle, nlohmann::json& report) {
  std::vector<pipeline::BenchCondition> conditions = pipeline::bench_conditions(o.conditions);
  if (o.sim_given || o.speed_given) {
    if (o.conditions != "base")
      throw_bad_input("the condition flags (--noise, --mu, --speed, ...) replace the base condition: use them with --conditions base");
    pipeline::BenchCondition& c = conditions.front();
    c.name = "given";
    if (o.sim_given) c.sim = o.sim.options();
    c.speed_mps = o.speed_mps;
  }
  o.sim.check_rate();
  pipeline::BenchSetup setup;
  setup.controllers = o.controllers;
  setup.gains = parse_gains(o.gains);
  setup.run.control_hz = o.sim.rate_hz;
  setup.seeds = o.seeds;
  setup.seed = o.sim.seed;
  setup.jobs = o.jobs > 0 ? o.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  setup.keep_logs = !o.plots_dir.empty();
  for (const std::string& p : o.plans) {
    planner::Trajectory t = planner::load_trajectory(p);
    setup.extra.push_back({std::filesystem::path(p).stem().string(), std::move(t), true});
  }
  const pipeline::BenchSuite suite = pipeline::run_bench_suite(vehicle, conditions, setup, progress_bar("runs"));
  print_suite(suite, vehicle);
  report = suite_json(suite);
  if (o.noise_floor) {
    const std::vector<pipeline::NoiseFloor> floor = pipeline::noise_floor(vehicle, setup);
    std::cout << "\nnoise floor (straight lane, 1 m/s, no latency, " << setup.seeds
              << " seeds): how much of the pose error reaches the true path\n"
              << pad("controller", 18) << pad("pose error", 12) << pad("seen", 8) << pad("true xt", 9) << pad("without", 9)
              << pad("passed", 8) << "\n"
              << pad("", 18) << pad("", 12) << pad("cm rms", 8) << pad("cm rms", 9) << pad("cm rms", 9) << pad("%", 8) << "\n";
    for (const pipeline::NoiseFloor& f : floor) {
      std::cout << pad(f.controller, 18) << pad(f.pose_error, 12) << pad(fixed(100 * f.seen_rms_m, 2), 8)
                << pad(fixed(100 * f.with_rms_m, 2), 9) << pad(fixed(100 * f.without_rms_m, 2), 9) << pad(fixed(100 * f.passed, 0), 8)
                << "\n";
      report["noise_floor"].push_back({{"controller", f.controller},
                                       {"pose_error", f.pose_error},
                                       {"seen_rms_m", f.seen_rms_m},
                                       {"with_rms_m", f.with_rms_m},
                                       {"without_rms_m", f.without_rms_m},
                                       {"passed", f.passed}});
    }
  }
  write_scenario_files(o, vehicle, suite);
}

int run_bench(const BenchCli& o) {
  const VehicleProfile vehicle = load_vehicle_profile(o.vehicle_path);
  nlohmann::json report;
  if (o.suite == "paper") {
    run_paper_suite(o, vehicle, report);
  } else if (o.suite == "default") {
    run_default_suite(o, vehicle, report);
  } else {
    throw_bad_input("--suite: '" + o.suite + "' is not default or paper");
  }
  if (!o.out_path.empty()) write_file_atomically(o.out_path, report.dump(1) + "\n");
  return 0;
}

struct ControllersCli {
  std::string format = "text";
};

int run_controllers(const ControllersCli& o) {
  if (o.format != "text" && o.format != "json") throw_bad_input("--format: '" + o.format + "' is not text or json");
  const auto gains_json = [](std::span<const GainSpec> specs) {
    nlohmann::json a = nlohmann::json::array();
    for (const GainSpec& g : specs)
      a.push_back({{"name", g.name}, {"default", g.default_value}, {"min", g.min}, {"max", g.max}, {"help", g.help}});
    return a;
  };
  if (o.format == "json") {
    nlohmann::json j;
    for (const ControllerInfo* c : controllers()) {
      j["controllers"].push_back({{"name", c->name},
                                  {"label", c->label},
                                  {"summary", c->summary},
                                  {"steers_rear", c->can.steers_rear},
                                  {"gains", gains_json(c->gains)}});
    }
    j["tracker_gains"] = gains_json(tracker_gain_specs());
    std::cout << j.dump(1) << "\n";
    return 0;
  }
  const auto gains_text = [](std::span<const GainSpec> specs) {
    for (const GainSpec& g : specs) {
      std::cout << "    " << g.name << " = " << compact(g.default_value) << "  [" << compact(g.min) << ", " << compact(g.max) << "]  "
                << g.help << "\n";
    }
  };
  for (const ControllerInfo* c : controllers()) {
    std::cout << c->name << ": " << c->label << (c->can.steers_rear ? "" : "; cannot crab, pivot or turn tighter than front-only steering")
              << "\n  " << c->summary << "\n";
    gains_text(c->gains);
  }
  std::cout << "every controller (the tracker's own):\n";
  gains_text(tracker_gain_specs());
  return 0;
}

}  // namespace

Run add_track_command(CLI::App& app) {
  auto o = std::make_shared<TrackCli>();
  CLI::App* cmd = app.add_subcommand("track", "Follow a trajectory in the closed-loop simulator (docs/tracker.md)");
  cmd->add_option("--plan", o->plan_path, "Trajectory JSON (rowpilot plan --out)")->required();
  cmd->add_option("--vehicle", o->vehicle_path, "Vehicle profile YAML")->required();
  cmd->add_option("--controller", o->controller, controller_help())->capture_default_str();
  cmd->add_option("--gain", o->gains, gain_help());
  o->sim.add_to(cmd);
  cmd->add_option("--log", o->log_path, "CSV of every control step (docs/formats.md, \"Tracking log\")");
  cmd->add_option("--svg", o->svg_path, "Planned and driven path: .svg or .png");
  cmd->footer(
      "Exit codes: 0 finished, 2 bad input (a controller that cannot drive the plan's modes among it), 3 the plan was not finished within "
      "the time limit.");
  return [o] { return run_track(*o); };
}

Run add_bench_command(CLI::App& app) {
  auto o = std::make_shared<BenchCli>();
  CLI::App* cmd =
      app.add_subcommand("bench", "Path-following benchmark over conditions and seeds, or the paper's bench experiment (docs/tracker.md)");
  cmd->add_option("--vehicle", o->vehicle_path, "Vehicle profile YAML")->required();
  cmd->add_option("--suite", o->suite, "default (scenarios x controllers x conditions x seeds) or paper (Table 2)")->capture_default_str();
  cmd->add_option("--conditions", o->conditions, std::string("Condition set: ") + pipeline::kConditionSets + " (docs/tracker.md)")
      ->capture_default_str();
  cmd->add_option("--seeds", o->seeds, "Seeds per scenario, controller and condition")->check(CLI::Range(1, 10000))->capture_default_str();
  cmd->add_option("--controllers", o->controllers, "Controllers to compare (default: all): " + tracker::controller_names())->delimiter(',');
  cmd->add_option("--gain", o->gains, gain_help());
  cmd->add_option("--plan", o->plans, "A trajectory to add to the scenarios (repeatable), e.g. a field's plan");
  cmd->add_option("--speed", o->speed_mps, "With the condition flags: the scenarios' top speed, m/s")->capture_default_str();
  cmd->add_option("--jobs", o->jobs, "Threads (default: the machine's cores; results do not depend on it)")->check(CLI::Range(1, 256));
  cmd->add_flag("--noise-floor", o->noise_floor, "Also measure how much of the pose error reaches the true path, per controller");
  cmd->add_option("--out", o->out_path, "JSON report");
  cmd->add_option("--plots", o->plots_dir,
                  "Directory for the plots: per scenario the paths, the cross-track error over time and the steering against its limits; "
                  "for --suite paper each case's wheel speeds over time");
  cmd->add_option("--ompl-logs", o->ompl_logs_dir, "Directory for one OMPL benchmark log per scenario (Planner Arena)");
  o->sim.add_to(cmd);
  cmd->callback([o, cmd] {
    for (const char* opt : SimCli::kConditionFlags) {
      if (cmd->count(opt) > 0) o->sim_given = true;
    }
    o->speed_given = cmd->count("--speed") > 0;
  });
  cmd->footer("Exit codes: 0 ok, 2 bad input.");
  return [o] { return run_bench(*o); };
}

Run add_controllers_command(CLI::App& app) {
  auto o = std::make_shared<ControllersCli>();
  CLI::App* cmd =
      app.add_subcommand("controllers", "The path-following controllers, what they can drive and their gains (docs/tracker.md)");
  cmd->add_option("--format", o->format, "text or json")->capture_default_str();
  cmd->footer("Exit codes: 0 ok, 2 bad input.");
  return [o] { return run_controllers(*o); };
}

}  // namespace rowpilot::cli
