#include "rowpilot/pipeline/bench_suite.hpp"

#include <sstream>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot::pipeline {

nlohmann::json metrics_json(const tracker::RunMetrics& m) {
  return {{"cross_track_rms_m", m.cross_track_rms_m},
          {"cross_track_p95_m", m.cross_track_p95_m},
          {"cross_track_max_m", m.cross_track_max_m},
          {"heading_rms_deg", rad_to_deg(m.heading_rms_rad)},
          {"wheel_speed_error_pct", m.wheel_speed_error_pct},
          {"scrub_rms_mps", m.scrub_rms_mps},
          {"time_s", m.time_s},
          {"distance_m", m.distance_m},
          {"lanes_completed", m.lanes_completed},
          {"lanes_total", m.lanes_total},
          {"feedback_reduced_steps", m.feedback_reduced_steps},
          {"stopped_steps", m.stopped_steps},
          {"peak_steer_rate_deg_s", rad_to_deg(m.peak_steer_rate_radps)},
          {"finished", m.finished}};
}

namespace {

constexpr const char* kPhase[] = {"resteer", "drive", "pivot", "done"};
constexpr const char* kWheels[] = {"fl", "fr", "rl", "rr"};

}  // namespace

std::vector<RunLogColumn> run_log_columns() {
  std::vector<RunLogColumn> c = {{"t_s", 3},          {"x_m", 4},          {"y_m", 4},     {"heading_rad", 5},
                                 {"measured_x_m", 4}, {"measured_y_m", 4}, {"ref_x_m", 4}, {"ref_y_m", 4},
                                 {"cross_track_m", 4}, {"heading_error_rad", 5}, {"phase", -1}, {"segment", 0}};
  for (const char* w : kWheels) c.push_back({std::string("sp_angle_deg_") + w, 3}), c.push_back({std::string("sp_speed_mps_") + w, 4});
  for (const char* w : kWheels) c.push_back({std::string("angle_deg_") + w, 3}), c.push_back({std::string("speed_mps_") + w, 4});
  return c;
}

std::vector<double> run_log_numbers(const tracker::RunLogRow& x) {
  std::vector<double> v = {x.t_s,          x.pose.x_m,          x.pose.y_m,          x.pose.yaw_rad,
                           x.measured.x_m, x.measured.y_m,      x.reference.point.x, x.reference.point.y,
                           x.cross_track_m, x.heading_error_rad, static_cast<double>(x.segment)};
  for (const WheelState& w : x.setpoints) v.push_back(rad_to_deg(w.angle_rad)), v.push_back(w.speed_mps);
  for (const WheelState& w : x.actual) v.push_back(rad_to_deg(w.angle_rad)), v.push_back(w.speed_mps);
  return v;
}

std::string_view run_log_phase(const tracker::RunLogRow& x) { return kPhase[static_cast<int>(x.phase)]; }

std::string run_log_csv(const tracker::RunResult& r) {
  const std::vector<RunLogColumn> columns = run_log_columns();
  std::ostringstream o;
  for (std::size_t i = 0; i < columns.size(); ++i) o << (i ? "," : "") << columns[i].name;
  o << "\n";
  for (const tracker::RunLogRow& x : r.log) {
    const std::vector<double> v = run_log_numbers(x);
    for (std::size_t i = 0, k = 0; i < columns.size(); ++i) {
      o << (i ? "," : "");
      if (columns[i].decimals < 0) o << run_log_phase(x);
      else o << fixed(v[k++], columns[i].decimals);
    }
    o << "\n";
  }
  return o.str();
}

tracker::SimOptions default_bench_conditions(std::uint64_t seed) {
  tracker::SimOptions so;
  so.pose_noise_m = 0.02;
  so.latency_s = 0.05;
  so.slip_longitudinal = 0.05;
  so.seed = seed;
  return so;
}

BenchSuite run_bench_suite(const VehicleProfile& vehicle, const tracker::SimOptions& conditions,
                           const std::function<void(const BenchSuite&, const BenchRun&, std::size_t, std::size_t)>& on_run,
                           const BenchSetup& setup) {
  BenchSuite suite;
  suite.scenarios = tracker::default_scenarios(vehicle);
  const std::size_t total = suite.scenarios.size() * setup.controllers.size();
  for (std::size_t s = 0; s < suite.scenarios.size(); ++s) {
    for (const tracker::ControllerKind k : setup.controllers) {
      suite.runs.push_back({s, k, tracker::run_closed_loop(suite.scenarios[s].plan, vehicle, k, conditions, setup.run, setup.gains)});
      if (on_run) on_run(suite, suite.runs.back(), suite.runs.size(), total);
    }
  }
  return suite;
}

std::vector<SeededRuns> run_seeds(const tracker::Scenario& scenario, const VehicleProfile& vehicle, const tracker::SimOptions& conditions,
                                  int seeds) {
  std::vector<SeededRuns> out;
  for (const tracker::ControllerKind k : kBenchControllers) {
    SeededRuns r{k, {}};
    for (int i = 0; i < seeds; ++i) {
      tracker::SimOptions so = conditions;
      so.seed = conditions.seed + static_cast<std::uint64_t>(i);
      r.metrics.push_back(tracker::run_closed_loop(scenario.plan, vehicle, k, so).metrics);
    }
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace rowpilot::pipeline
