// rowpilot._rowpilot, path following: track (one closed-loop run) and bench
// (the scenario suite, the paper's bench), metrics as the CLI's JSON gives
// them and logs as arrays.

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "module.hpp"
#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/pipeline/bench_suite.hpp"
#include "rowpilot/tracker/run.hpp"
#include "rowpilot/tracker/scenarios.hpp"

namespace py = pybind11;
using namespace rowpilot;

namespace {

// The simulated conditions from keyword arguments (SI: metres, seconds,
// radians, fractions), with the CLI's ranges. `given`: whether any was.
tracker::SimOptions conditions(const py::kwargs& kw, const char* call, std::uint64_t seed, bool& given) {
  tracker::SimOptions o;
  o.seed = seed;
  given = false;
  const auto take = [&](const char* key, double lo, double hi, const char* unit, double& out) {
    if (!kw.contains(key) || kw[key].is_none()) return;
    out = number_in(kw[key], std::string(call) + ": " + key, lo, hi, unit);
    given = true;
  };
  take("noise", 0.0, 10.0, "m", o.pose_noise_m);
  take("heading_noise", 0.0, deg_to_rad(45.0), "rad", o.heading_noise_rad);
  take("slip", 0.0, 0.9, "", o.slip_longitudinal);
  take("lateral_slip", -0.5, 0.5, "", o.slip_lateral);
  take("latency", 0.0, 2.0, "s", o.latency_s);
  if (kw.contains("perfect_actuators") && !kw["perfect_actuators"].is_none()) {
    o.perfect_actuators = flag_of(kw["perfect_actuators"], std::string(call) + ": perfect_actuators");
    given = true;
  }
  return o;
}

std::uint64_t seed_of(const py::object& seed, const char* call) {
  return static_cast<std::uint64_t>(integer_of(seed, std::string(call) + ": seed", 0, std::numeric_limits<long long>::max()));
}

// The controllers' gains: TrackerGains' fields by name, each finite and > 0.
tracker::TrackerGains gains_of(const py::object& d) {
  tracker::TrackerGains g;
  if (d.is_none()) return g;
  const std::pair<const char*, double*> fields[] = {{"k_lateral_1pm", &g.k_lateral_1pm},       {"k_heading_1pm", &g.k_heading_1pm},
                                                    {"lookahead_s", &g.lookahead_s},           {"lookahead_min_m", &g.lookahead_min_m},
                                                    {"k_stanley", &g.k_stanley},               {"min_speed_mps", &g.min_speed_mps},
                                                    {"end_tolerance_m", &g.end_tolerance_m},   {"resteer_tolerance_rad", &g.resteer_tolerance_rad},
                                                    {"pivot_tolerance_rad", &g.pivot_tolerance_rad}};
  for (const auto& [key_handle, value] : value_of<py::dict>(d, "gains")) {
    const std::string key = py::str(key_handle);
    double* target = nullptr;
    for (const auto& [name, field] : fields) {
      if (key == name) target = field;
    }
    if (target == nullptr) throw Error(ErrorKind::bad_input, "gains: unknown gain '" + key + "' (docs/tracker.md, \"Gains\")");
    *target = value_of<double>(value, "gains: " + key);
    if (!(std::isfinite(*target) && *target > 0.0 && *target <= 1000.0)) throw Error(ErrorKind::bad_input, "gains: " + key + " must be in (0, 1000]");
  }
  return g;
}

tracker::ControllerKind controller_of(const py::handle& value) {
  const std::string name = value_of<std::string>(value, "controller");
  const auto k = tracker::parse_controller(name);
  if (!k) throw Error(ErrorKind::bad_input, "controller: '" + name + "' is not 4ws, pure-pursuit or stanley");
  return *k;
}

constexpr const char* kSimKeys[] = {"noise", "heading_noise", "slip", "lateral_slip", "latency", "perfect_actuators"};

void only(const py::kwargs& kw, std::initializer_list<const char*> also, const char* call) {
  for (const auto& [k, v] : kw) {
    const std::string key = py::str(k);
    bool known = false;
    for (const char* s : kSimKeys) known = known || key == s;
    for (const char* s : also) known = known || key == s;
    if (!known) throw Error(ErrorKind::bad_input, std::string(call) + ": unknown option '" + key + "'");
  }
}

// The log as columns: names, a float array of the numeric columns and the phases.
py::dict log_arrays(const tracker::RunResult& r) {
  const std::vector<pipeline::RunLogColumn> columns = pipeline::run_log_columns();
  const auto n = static_cast<py::ssize_t>(r.log.size());
  const auto k = static_cast<py::ssize_t>(columns.size() - 1);
  py::array_t<double> values({n, k});
  auto v = values.mutable_unchecked<2>();
  py::list phases;
  for (py::ssize_t i = 0; i < n; ++i) {
    const tracker::RunLogRow& row = r.log[static_cast<std::size_t>(i)];
    const std::vector<double> x = pipeline::run_log_numbers(row);
    for (py::ssize_t j = 0; j < k; ++j) v(i, j) = x[static_cast<std::size_t>(j)];
    phases.append(std::string(pipeline::run_log_phase(row)));
  }
  py::list names;
  for (const pipeline::RunLogColumn& c : columns) names.append(c.name);
  py::dict out;
  out["columns"] = names;
  out["values"] = values;
  out["phase"] = phases;
  return out;
}

py::dict track(const planner::Trajectory& plan, const VehicleProfile& vehicle, const py::object& controller, const py::object& seed,
               const py::object& rate_hz, const py::object& gains, const py::object& time_limit_factor, const py::kwargs& kw) {
  only(kw, {}, "track");
  if (plan.samples.size() < 2) throw Error(ErrorKind::bad_input, "track: the trajectory has fewer than 2 samples");
  bool given = false;
  const tracker::SimOptions so = conditions(kw, "track", seed_of(seed, "track"), given);
  tracker::RunOptions ro;
  ro.control_hz = number_in(rate_hz, "track: rate_hz", 1.0, 1000.0, "Hz");
  ro.time_limit_factor = number_in(time_limit_factor, "track: time_limit_factor", 1.0, 100.0);
  const tracker::TrackerGains g = gains_of(gains);
  const tracker::ControllerKind kind = controller_of(controller);
  tracker::RunResult r;
  {
    py::gil_scoped_release release;
    r = tracker::run_closed_loop(plan, vehicle, kind, so, ro, g);
  }
  py::dict out;
  out["metrics"] = json_value(pipeline::metrics_json(r.metrics));
  out["log"] = log_arrays(r);
  return out;
}

py::dict bench_default(const VehicleProfile& vehicle, const py::object& controllers, const py::object& seed_value, const py::object& rate_hz,
                       const py::object& gains, const py::object& progress, const py::object& logs_value, const py::kwargs& kw) {
  only(kw, {}, "bench");
  bool given = false;
  const std::uint64_t seed = seed_of(seed_value, "bench");
  const tracker::SimOptions sim = conditions(kw, "bench", seed, given);
  const tracker::SimOptions so = given ? sim : pipeline::default_bench_conditions(seed);
  const bool logs = flag_of(logs_value, "bench: logs");
  pipeline::BenchSetup setup;
  setup.run.control_hz = number_in(rate_hz, "bench: rate_hz", 1.0, 1000.0, "Hz");
  setup.gains = gains_of(gains);
  if (!controllers.is_none()) {
    setup.controllers.clear();
    if (py::isinstance<py::str>(controllers)) throw Error(ErrorKind::bad_input, "bench: controllers must be a list of names, not a str");
    for (const py::object& c : value_of<std::vector<py::object>>(value_of<py::sequence>(controllers, "bench: controllers"), "bench: controllers")) {
      setup.controllers.push_back(controller_of(c));
    }
    if (setup.controllers.empty()) throw Error(ErrorKind::bad_input, "bench: controllers is empty (None: all three)");
  }
  if (!progress.is_none() && !PyCallable_Check(progress.ptr())) throw Error(ErrorKind::bad_input, "bench: progress must be callable(done, total) or None");
  std::function<void(const pipeline::BenchSuite&, const pipeline::BenchRun&, std::size_t, std::size_t)> hook;
  if (!progress.is_none()) {
    // A bare pointer, as plan's progress (plan.cpp): the caller's argument keeps it alive.
    hook = [callable = progress.ptr()](const pipeline::BenchSuite&, const pipeline::BenchRun&, std::size_t done, std::size_t total) {
      py::gil_scoped_acquire gil;
      py::handle{callable}(done, total);
    };
  }
  pipeline::BenchSuite suite;
  {
    py::gil_scoped_release release;
    suite = pipeline::run_bench_suite(vehicle, so, hook, setup);
  }
  py::list runs;
  for (const pipeline::BenchRun& r : suite.runs) {
    py::dict d;
    d["scenario"] = suite.scenarios[r.scenario].name;
    d["controller"] = std::string(to_string(r.controller));
    d["metrics"] = json_value(pipeline::metrics_json(r.result.metrics));
    if (logs) d["log"] = log_arrays(r.result);
    runs.append(d);
  }
  py::dict c;
  c["pose_noise_m"] = so.pose_noise_m, c["heading_noise_rad"] = so.heading_noise_rad, c["latency_s"] = so.latency_s;
  c["slip"] = so.slip_longitudinal, c["lateral_slip"] = so.slip_lateral, c["perfect_actuators"] = so.perfect_actuators, c["seed"] = so.seed;
  py::dict out;
  out["suite"] = "default";
  out["conditions"] = c;
  out["runs"] = runs;
  return out;
}

// The paper's bench (wheels off the ground): each Table 2 sample, both mappings.
py::dict bench_paper(const VehicleProfile& vehicle, const py::object& seed_value) {
  const std::uint64_t seed = seed_of(seed_value, "bench");
  tracker::PaperBench b;
  {
    py::gil_scoped_release release;
    b = tracker::paper_bench(vehicle, seed);
  }
  py::list rows;
  for (const tracker::PaperBenchRow& r : b.rows) {
    py::dict d;
    d["case"] = std::string(to_string(r.c));
    d["t_s"] = r.t_s;
    d["delta_deg"] = r.delta_deg;
    d["mapping"] = r.mapping == tracker::EdsMapping::exact ? "exact" : "paper eq. 4";
    d["reference_mps"] = r.reference_mps;
    d["simulated_mps"] = r.simulated_mps;
    d["max_error_pct"] = r.max_error_pct;
    py::list table;
    if (r.mapping == tracker::EdsMapping::paper) {
      for (const PaperTableRow& t : paper_table2(r.c)) {
        if (t.t_s != r.t_s) continue;
        py::dict p;
        p["sim_mps"] = std::vector<double>(std::begin(t.sim_mps), std::end(t.sim_mps));
        p["exp_mps"] = std::vector<double>(std::begin(t.exp_mps), std::end(t.exp_mps));
        table.append(p);
      }
    }
    d["table2"] = table;
    rows.append(d);
  }
  py::dict out;
  out["suite"] = "paper";
  out["rows"] = rows;
  return out;
}

}  // namespace

void bind_tracking(py::module_& m) {
  m.def("_track", &track, py::arg("trajectory"), py::arg("vehicle"), py::arg("controller") = "4ws", py::arg("seed") = 1,
        py::arg("rate_hz") = 50.0, py::arg("gains") = py::none(), py::arg("time_limit_factor") = 3.0);
  m.def("_bench_default", &bench_default, py::arg("vehicle"), py::arg("controllers") = py::none(), py::arg("seed") = 1,
        py::arg("rate_hz") = 50.0, py::arg("gains") = py::none(), py::arg("progress") = py::none(), py::arg("logs") = false);
  m.def("_bench_paper", &bench_paper, py::arg("vehicle"), py::arg("seed") = 1);
}
