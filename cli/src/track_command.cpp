// rowpilot track and rowpilot bench: closed-loop path following on the simulator.

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "atomic_write.hpp"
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

namespace rowpilot::cli {
namespace {

using namespace tracker;

struct SimCli {
  double noise_m = 0.0, heading_noise_deg = 0.0, slip = 0.0, lateral_slip = 0.0, latency_ms = 0.0;
  bool perfect = false;
  std::uint64_t seed = 1;
  double rate_hz = 50.0;
  void add_to(CLI::App* c) {
    c->add_option("--noise", noise_m, "Pose noise sigma, m (RTK-GNSS: 0.02)")->capture_default_str();
    c->add_option("--heading-noise", heading_noise_deg, "Heading noise sigma, deg")->capture_default_str();
    c->add_option("--slip", slip, "Longitudinal slip, fraction of wheel speed lost (0.05 = 5 %)")->capture_default_str();
    c->add_option("--lateral-slip", lateral_slip, "Sideways drift per unit forward speed")->capture_default_str();
    c->add_option("--latency", latency_ms, "Control latency, ms")->capture_default_str();
    c->add_flag("--perfect-actuators", perfect, "Wheels take their setpoints at once (no PID, no encoder)");
    c->add_option("--seed", seed, "Random seed (runs are reproducible)")->capture_default_str();
    c->add_option("--rate", rate_hz, "Control rate, Hz")->capture_default_str();
  }
  SimOptions options() const {
    const auto in = [](double v, double lo, double hi, const char* name) {
      if (!(v >= lo && v <= hi)) throw_bad_input(std::string(name) + " must be in [" + fixed(lo, 2) + ", " + fixed(hi, 2) + "]");
    };
    in(noise_m, 0.0, 10.0, "--noise");
    in(heading_noise_deg, 0.0, 45.0, "--heading-noise");
    in(slip, 0.0, 0.9, "--slip");
    in(lateral_slip, -0.5, 0.5, "--lateral-slip");
    in(latency_ms, 0.0, 2000.0, "--latency");
    in(rate_hz, 1.0, 1000.0, "--rate");
    SimOptions o;
    o.pose_noise_m = noise_m;
    o.heading_noise_rad = deg_to_rad(heading_noise_deg);
    o.slip_longitudinal = slip;
    o.slip_lateral = lateral_slip;
    o.latency_s = latency_ms / 1000.0;
    o.perfect_actuators = perfect;
    o.seed = seed;
    return o;
  }
};

std::string metrics_line(const std::string& name, const std::string& controller, const RunMetrics& m) {
  return pad(name, 16) + pad(controller, 13) + pad(fixed(100 * m.cross_track_rms_m, 1), 9) + pad(fixed(100 * m.cross_track_p95_m, 1), 9) +
         pad(fixed(100 * m.cross_track_max_m, 1), 9) + pad(fixed(rad_to_deg(m.heading_rms_rad), 2), 10) + pad(fixed(m.time_s, 1), 9) +
         pad(m.finished ? "yes" : "NO", 9) + "\n";
}

const std::string kMetricsHeader = pad("scenario", 16) + pad("controller", 13) + pad("xt_rms", 9) + pad("xt_p95", 9) + pad("xt_max", 9) +
                                   pad("head_deg", 10) + pad("time_s", 9) + pad("finished", 9) + "\n" +
                                   pad("", 16) + pad("", 13) + pad("cm", 9) + pad("cm", 9) + pad("cm", 9) + "\n";

// The planned path and each run's actual path.
void draw_runs(const std::string& path, const planner::Trajectory& plan, const std::vector<std::pair<std::string, const RunResult*>>& runs) {
  std::vector<std::pair<std::string, std::vector<Vec2>>> driven;
  for (const auto& [name, run] : runs) {
    std::vector<Vec2> actual;
    for (const RunLogRow& r : run->log) actual.push_back({r.pose.x_m, r.pose.y_m});
    driven.emplace_back(name, std::move(actual));
  }
  draw_driven_paths(path, plan, driven, "planned (grey) and driven paths");
}

// One scenario's runs in OMPL's benchmark log format (ompl::tools::Benchmark::
// saveResultsToStream), the controllers as its "planners" and the seeds as its
// runs, so that ompl_benchmark_statistics.py and Planner Arena compare them.
std::string ompl_log(const Scenario& sc, const VehicleProfile& vehicle, const SimOptions& base, int seeds) {
  const std::vector<pipeline::SeededRuns> controllers = pipeline::run_seeds(sc, vehicle, base, seeds);
  std::ostringstream o;
  o << "OMPL version 1.5\nExperiment rowpilot tracking: " << sc.name << "\n0 experiment properties\nRunning on rowpilot\n"
    << "Starting at 1970-01-01 00:00:00\n<<<|\nrowpilot closed-loop simulator: pose noise " << base.pose_noise_m << " m, latency "
    << base.latency_s << " s, slip " << base.slip_longitudinal << "\n|>>>\n<<<|\n|>>>\n"
    << base.seed << " is the random seed\n" << 3.0 * sc.plan.duration_s() + 30.0 << " seconds per run\n0 MB per run\n"
    << seeds << " runs per planner\n0 seconds spent to collect the data\n0 enum types\n3 planners\n";
  for (const pipeline::SeededRuns& runs : controllers) {
    o << "tracker_" << to_string(runs.controller) << "\n0 common properties\n8 properties for each run\n"
      << "time REAL\nsolved BOOLEAN\ncross track rms REAL\ncross track max REAL\nheading rms REAL\n"
      << "peak steering rate REAL\nsaturation count INTEGER\ndistance REAL\n" << seeds << " runs\n";
    for (const RunMetrics& m : runs.metrics) {
      o << m.time_s << "; " << (m.finished ? 1 : 0) << "; " << m.cross_track_rms_m << "; " << m.cross_track_max_m << "; "
        << m.heading_rms_rad << "; " << m.peak_steer_rate_radps << "; " << m.feedback_reduced_steps + m.stopped_steps << "; "
        << m.distance_m << "; \n";
    }
    o << ".\n";
  }
  return o.str();
}

// Cross-track error over time for each run (a time plot: x is seconds, y is centimetres).
void draw_errors(const std::string& path, const std::vector<std::pair<std::string, const RunResult*>>& runs) {
  double t_max = 1.0, e_max = 1.0;
  for (const auto& [name, run] : runs) {
    for (const RunLogRow& r : run->log) t_max = std::max(t_max, r.t_s), e_max = std::max(e_max, 100.0 * std::abs(r.cross_track_m));
  }
  // Scale the time axis so that the plot is about 3:1.
  const double sx = 3.0 * 2.0 * e_max / t_max;
  Canvas c(path, {0.0, -e_max}, {t_max * sx, e_max}, 1200);
  c.polyline({{0.0, 0.0}, {t_max * sx, 0.0}}, {0.6, 0.6, 0.6}, 1.0);
  const Colour colours[] = {{0.1, 0.35, 0.85}, {0.85, 0.25, 0.2}, {0.1, 0.6, 0.2}};
  std::size_t k = 0;
  for (const auto& [name, run] : runs) {
    std::vector<Vec2> pts;
    for (const RunLogRow& r : run->log) pts.push_back({r.t_s * sx, 100.0 * r.cross_track_m});
    c.polyline(pts, colours[k % 3], 1.2);
    c.text_px(40, 40 + 16.0 * static_cast<double>(k), name, 12, colours[k % 3]);
    ++k;
  }
  c.text_px(40, 24, "cross-track error (cm, +- " + fixed(e_max, 1) + ") over " + fixed(t_max, 1) + " s", 13, {0, 0, 0});
  c.finish();
}

// One case of the paper's bench over time, as its Fig. 8-10 draw it: each
// wheel's speed (m/s) from the exact kinematics (solid), what the simulated
// loops' encoders measured (dashed), and the paper's eq. (4) (faint).
void draw_wheel_speeds(const std::string& path, const PaperBenchTrace& exact, const PaperBenchTrace& paper) {
  double lo = 1e9, hi = -1e9;
  for (const PaperBenchTrace* tr : {&exact, &paper}) {
    for (const auto& v : tr->reference_mps) {
      for (double x : v) lo = std::min(lo, x), hi = std::max(hi, x);
    }
  }
  const double pad = std::max(0.05, 0.15 * (hi - lo));
  lo -= pad, hi += pad;
  const double t_max = exact.t_s.back();
  const double sx = 3.0 * (hi - lo) / t_max;  // about 3:1
  Canvas c(path, {0.0, lo}, {t_max * sx, hi}, 1200);
  const Colour grid{0.85, 0.85, 0.85}, ink{0.0, 0.0, 0.0};
  // Grid: a round speed step giving 4 to 10 lines, and every 2 s.
  double step = 0.01;
  for (double cand : {0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0}) {
    step = cand;
    if ((hi - lo) / cand <= 10.0) break;
  }
  for (double y = std::ceil(lo / step) * step; y <= hi; y += step) {
    c.polyline({{0.0, y}, {t_max * sx, y}}, grid, 0.8);
    c.text({0.0, y}, fixed(y, step < 0.1 ? 2 : 1), 10, {0.4, 0.4, 0.4});
  }
  for (double t = 0.0; t <= t_max + 1e-9; t += 2.0) {
    c.polyline({{t * sx, lo}, {t * sx, hi}}, grid, 0.8);
    c.text({t * sx, lo}, fixed(t, 0) + " s", 10, {0.4, 0.4, 0.4});
  }
  const Colour wheel[4] = {{0.1, 0.35, 0.85}, {0.85, 0.25, 0.2}, {0.1, 0.6, 0.2}, {0.9, 0.55, 0.0}};
  const char* names[4] = {"fl", "fr", "rl", "rr"};
  const auto curve = [&](const PaperBenchTrace& tr, bool measured, std::size_t i) {
    std::vector<Vec2> pts;
    const auto& v = measured ? tr.measured_mps : tr.reference_mps;
    for (std::size_t k = 0; k < tr.t_s.size(); ++k) pts.push_back({tr.t_s[k] * sx, std::clamp(v[k][i], lo, hi)});
    return pts;
  };
  for (std::size_t i = 0; i < 4; ++i) {
    Colour faint = wheel[i];
    faint.a = 0.4;
    c.polyline(curve(paper, false, i), faint, 0.8);
    c.polyline(curve(exact, false, i), wheel[i], 1.4);
    c.polyline(curve(exact, true, i), wheel[i], 1.2, true);
    c.text_px(40 + 36.0 * static_cast<double>(i), 42, names[i], 12, wheel[i]);
  }
  c.text_px(40, 24, std::string(to_string(exact.c)) + ": wheel speeds (m/s) over " + fixed(t_max, 0) +
                        " s. Solid: exact kinematics (fl = rl, fr = rr in counter-phase); dashed: the simulated loops' encoders; faint: the paper's eq. (4)", 13, ink);
  c.finish();
}

struct TrackCli {
  std::string plan_path, vehicle_path, controller = "4ws", log_path, svg_path;
  SimCli sim;
};

int run_track(const TrackCli& o) {
  const auto kind = parse_controller(o.controller);
  if (!kind) throw_bad_input("--controller: '" + o.controller + "' is not 4ws, pure-pursuit or stanley");
  const SimOptions so = o.sim.options();
  const planner::Trajectory plan = planner::load_trajectory(o.plan_path);
  const VehicleProfile vehicle = load_vehicle_profile(o.vehicle_path);
  RunOptions ro;
  ro.control_hz = o.sim.rate_hz;
  const RunResult r = run_closed_loop(plan, vehicle, *kind, so, ro);
  if (!o.log_path.empty()) write_file_atomically(o.log_path, pipeline::run_log_csv(r));
  if (!o.svg_path.empty()) draw_runs(o.svg_path, plan, {{o.controller, &r}});
  const RunMetrics& m = r.metrics;
  std::cout << "track: " << o.plan_path << " with " << o.controller << (m.finished ? ", finished" : ", NOT finished (time limit)") << "\n"
            << "  cross-track  rms " << fixed(100 * m.cross_track_rms_m, 2) << " cm, p95 " << fixed(100 * m.cross_track_p95_m, 2) << " cm, max "
            << fixed(100 * m.cross_track_max_m, 2) << " cm\n"
            << "  heading      rms " << fixed(rad_to_deg(m.heading_rms_rad), 2) << " deg\n"
            << "  wheel speed  error " << fixed(m.wheel_speed_error_pct[0], 2) << " / " << fixed(m.wheel_speed_error_pct[1], 2) << " / "
            << fixed(m.wheel_speed_error_pct[2], 2) << " / " << fixed(m.wheel_speed_error_pct[3], 2) << " % (fl/fr/rl/rr)\n"
            << "  scrub        " << fixed(m.scrub_rms_mps, 4) << " m/s rms (forward-kinematics residual)\n"
            << "  time " << fixed(m.time_s, 1) << " s (planned " << fixed(plan.duration_s(), 1) << " s), distance " << fixed(m.distance_m, 1)
            << " m, lanes " << m.lanes_completed << " of " << m.lanes_total << "\n"
            << "  correction reduced in " << m.feedback_reduced_steps << " steps, safe stops " << m.stopped_steps << "\n";
  return m.finished ? 0 : 3;
}

struct BenchCli {
  std::string vehicle_path, suite = "default", out_path, plots_dir, ompl_logs_dir;
  int ompl_runs = 5;
  SimCli sim;
  bool sim_given = false;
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
      std::cout << pad(std::string(to_string(r.c)), 12) << pad(fixed(r.t_s, 0), 6) << pad(fixed(r.delta_deg, 0), 7) << "  " << pad(source, 16);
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
    report["rows"].push_back({{"case", to_string(r.c)}, {"t_s", r.t_s}, {"delta_deg", r.delta_deg}, {"mapping", mapping},
                              {"reference_mps", r.reference_mps}, {"simulated_mps", r.simulated_mps}, {"max_error_pct", r.max_error_pct}});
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

// Each scenario's OMPL benchmark log and drawings, as asked for.
void write_scenario_files(const BenchCli& o, const VehicleProfile& vehicle, const SimOptions& so, const pipeline::BenchSuite& suite) {
  for (std::size_t i = 0; i < suite.scenarios.size(); ++i) {
    const Scenario& sc = suite.scenarios[i];
    const std::string file = file_stem(sc.name);
    if (!o.ompl_logs_dir.empty()) {
      std::filesystem::create_directories(o.ompl_logs_dir);
      write_file_atomically(std::filesystem::path(o.ompl_logs_dir) / (file + ".log"), ompl_log(sc, vehicle, so, o.ompl_runs));
    }
    if (!o.plots_dir.empty()) {
      std::filesystem::create_directories(o.plots_dir);
      std::vector<std::pair<std::string, const RunResult*>> named;
      for (const pipeline::BenchRun& r : suite.runs) {
        if (r.scenario == i) named.emplace_back(std::string(to_string(r.controller)), &r.result);
      }
      draw_runs((std::filesystem::path(o.plots_dir) / (file + ".svg")).string(), sc.plan, named);
      draw_errors((std::filesystem::path(o.plots_dir) / (file + "_cross_track.svg")).string(), named);
    }
  }
}

void run_default_suite(const BenchCli& o, const VehicleProfile& vehicle, nlohmann::json& report) {
  const SimOptions so = o.sim_given ? o.sim.options() : pipeline::default_bench_conditions(o.sim.seed);
  report["suite"] = "default";
  report["conditions"] = {{"pose_noise_m", so.pose_noise_m}, {"latency_s", so.latency_s}, {"slip", so.slip_longitudinal}, {"seed", so.seed}};
  std::cout << "path following: pose noise " << fixed(100 * so.pose_noise_m, 1) << " cm, latency " << fixed(1000 * so.latency_s, 0)
            << " ms, slip " << fixed(100 * so.slip_longitudinal, 0) << " %, 1 m/s\n"
            << kMetricsHeader;
  if (!(o.sim.rate_hz >= 1.0 && o.sim.rate_hz <= 1000.0)) throw_bad_input("--rate must be in [1.00, 1000.00]");
  pipeline::BenchSetup setup;
  setup.run.control_hz = o.sim.rate_hz;
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  const pipeline::BenchSuite suite =
      pipeline::run_bench_suite(vehicle, so, [&](const pipeline::BenchSuite& s, const pipeline::BenchRun& run, std::size_t done, std::size_t total) {
        if (tty) std::cerr << "\r  [" << std::string(done * 30 / total, '#') << std::string(30 - done * 30 / total, '.') << "] " << done << "/" << total << std::flush;
        const std::string& name = s.scenarios[run.scenario].name;
        const RunMetrics& m = run.result.metrics;
        std::cout << (tty ? "\r" : "") << metrics_line(name, std::string(to_string(run.controller)), m);
        report["runs"].push_back({{"scenario", name}, {"controller", to_string(run.controller)}, {"metrics", pipeline::metrics_json(m)}});
      }, setup);
  write_scenario_files(o, vehicle, so, suite);
  if (tty) std::cerr << "\n";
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

}  // namespace

Run add_track_command(CLI::App& app) {
  auto o = std::make_shared<TrackCli>();
  CLI::App* cmd = app.add_subcommand("track", "Follow a trajectory in the closed-loop simulator (docs/tracker.md)");
  cmd->add_option("--plan", o->plan_path, "Trajectory JSON (rowpilot plan --out)")->required();
  cmd->add_option("--vehicle", o->vehicle_path, "Vehicle profile YAML")->required();
  cmd->add_option("--controller", o->controller, "4ws, pure-pursuit or stanley")->capture_default_str();
  o->sim.add_to(cmd);
  cmd->add_option("--log", o->log_path, "CSV of every control step (docs/formats.md, \"Tracking log\")");
  cmd->add_option("--svg", o->svg_path, "Planned and driven path: .svg or .png");
  cmd->footer("Exit codes: 0 finished, 2 bad input, 3 the plan was not finished within the time limit.");
  return [o] { return run_track(*o); };
}

Run add_bench_command(CLI::App& app) {
  auto o = std::make_shared<BenchCli>();
  CLI::App* cmd = app.add_subcommand("bench", "Path-following scenario suite, or the paper's bench experiment (docs/tracker.md)");
  cmd->add_option("--vehicle", o->vehicle_path, "Vehicle profile YAML")->required();
  cmd->add_option("--suite", o->suite, "default (scenarios x controllers) or paper (Table 2)")->capture_default_str();
  cmd->add_option("--out", o->out_path, "JSON report");
  cmd->add_option("--plots", o->plots_dir, "Directory for the plots: per scenario the paths and the cross-track error; for --suite paper each case's wheel speeds over time");
  cmd->add_option("--ompl-logs", o->ompl_logs_dir, "Directory for one OMPL benchmark log per scenario (Planner Arena)");
  cmd->add_option("--ompl-runs", o->ompl_runs, "Seeds per controller in those logs")->check(CLI::Range(1, 100))->capture_default_str();
  o->sim.add_to(cmd);
  cmd->callback([o, cmd] {
    for (const char* opt : {"--noise", "--heading-noise", "--slip", "--lateral-slip", "--latency", "--perfect-actuators"}) {
      if (cmd->count(opt) > 0) o->sim_given = true;
    }
  });
  cmd->footer("Exit codes: 0 ok, 2 bad input.");
  return [o] { return run_bench(*o); };
}

}  // namespace rowpilot::cli
