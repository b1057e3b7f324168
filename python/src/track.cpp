// rowpilot._rowpilot, path following: track (one closed-loop run) and bench
// (the scenario suite, the paper's bench), metrics as the CLI's JSON gives
// them and logs as arrays.

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "module.hpp"
#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/inputs/obstacle_input.hpp"
#include "rowpilot/pipeline/bench_suite.hpp"
#include "rowpilot/tracker/controller.hpp"
#include "rowpilot/tracker/run.hpp"
#include "rowpilot/tracker/scenarios.hpp"

namespace py = pybind11;
using namespace rowpilot;

namespace {

// The simulated conditions from keyword arguments (SI: metres, seconds,
// radians), with the CLI's ranges. `given`: whether any was.
tracker::SimOptions conditions(const py::kwargs& kw, const char* call, std::uint64_t seed, bool& given) {
  tracker::SimOptions o;
  o.seed = seed;
  given = false;
  const auto has = [&](const char* key) { return kw.contains(key) && !kw[key].is_none(); };
  const auto take = [&](const char* key, double lo, double hi, const char* unit, double& out) {
    if (!has(key)) return;
    out = number_in(kw[key], std::string(call) + ": " + key, lo, hi, unit);
    given = true;
  };
  take("noise", 0.0, 10.0, "m", o.pose_noise_m);
  take("heading_noise", 0.0, deg_to_rad(45.0), "rad", o.heading_noise_rad);
  take("latency", 0.0, 2.0, "s", o.latency_s);
  take("mu", 0.05, 2.0, "", o.mu);
  take("side_slope", -deg_to_rad(30.0), deg_to_rad(30.0), "rad", o.side_slope_rad);
  take("grade", -deg_to_rad(30.0), deg_to_rad(30.0), "rad", o.grade_rad);
  if (has("pose_error")) {
    const std::string e = value_of<std::string>(kw["pose_error"], std::string(call) + ": pose_error");
    if (e == "white")
      o.pose_error = tracker::PoseErrorKind::white;
    else if (e == "rtk")
      o.pose_error = tracker::PoseErrorKind::rtk;
    else
      throw Error(ErrorKind::bad_input, std::string(call) + ": pose_error: '" + e + "' is not white or rtk");
    given = true;
  }
  if (has("fix_losses_per_hour")) {
    if (o.pose_error != tracker::PoseErrorKind::rtk)
      throw Error(ErrorKind::bad_input, std::string(call) + ": fix_losses_per_hour applies to pose_error='rtk'");
    o.fix_losses_per_hour = number_in(kw["fix_losses_per_hour"], std::string(call) + ": fix_losses_per_hour", 0.0, 3600.0, "per hour");
    given = true;
  }
  if (has("body")) {
    const std::string b = value_of<std::string>(kw["body"], std::string(call) + ": body");
    if (b == "tyres")
      o.body = tracker::BodyModel::tyres;
    else if (b == "kinematic")
      o.body = tracker::BodyModel::kinematic;
    else
      throw Error(ErrorKind::bad_input, std::string(call) + ": body: '" + b + "' is not tyres or kinematic");
    given = true;
  }
  if (has("perfect_actuators")) {
    o.perfect_actuators = flag_of(kw["perfect_actuators"], std::string(call) + ": perfect_actuators");
    given = true;
  }
  return o;
}

std::uint64_t seed_of(const py::object& seed, const char* call) {
  return static_cast<std::uint64_t>(integer_of(seed, std::string(call) + ": seed", 0, std::numeric_limits<long long>::max()));
}

// Gains by name (the controller table checks names and ranges).
tracker::Gains gains_of(const py::object& d) {
  tracker::Gains g;
  if (d.is_none()) return g;
  for (const auto& [key_handle, value] : value_of<py::dict>(d, "gains")) {
    const std::string key = value_of<std::string>(key_handle, "gains: a name");
    g[key] = value_of<double>(value, "gains: " + key);
  }
  return g;
}

std::string controller_of(const py::handle& value) {
  const std::string name = value_of<std::string>(value, "controller");
  return std::string(tracker::controller_named(name, "controller").name);
}

constexpr const char* kSimKeys[] = {
    "noise", "heading_noise", "latency", "mu", "side_slope", "grade", "pose_error", "fix_losses_per_hour", "body", "perfect_actuators"};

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

// track(obstacles=[(t_s, "disc dog 12.5 3.25 0.4 life=5"), ...]): each
// datagram of the obstacle format (docs/formats.md) taken at its time.
struct TimedReports {
  std::vector<std::pair<double, maps::ObstacleReport>> reports;  // by time, stable
  std::size_t next = 0;
};

TimedReports obstacles_of(const py::object& given) {
  TimedReports out;
  if (given.is_none()) return out;
  if (!py::isinstance<py::sequence>(given) || py::isinstance<py::str>(given))
    throw Error(ErrorKind::bad_input, "track: obstacles must be a list of (t_s, datagram text) pairs");
  std::size_t k = 0;
  for (const py::handle item : given) {
    const std::string where = "track: obstacles[" + std::to_string(k++) + "]";
    if (!py::isinstance<py::sequence>(item) || py::isinstance<py::str>(item) || py::len(item) != 2)
      throw Error(ErrorKind::bad_input, where + ": a (t_s, datagram text) pair");
    const py::sequence pair = py::reinterpret_borrow<py::sequence>(item);
    const double t = number_in(pair[0], where + ": t_s", 0.0, 1e6, "s");
    const inputs::ObstacleDatagram d = inputs::parse_obstacle_datagram(value_of<std::string>(pair[1], where + ": datagram"));
    if (d.error) throw Error(ErrorKind::bad_input, where + ": " + *d.error);
    for (const maps::ObstacleReport& r : d.reports) out.reports.emplace_back(t, r);
  }
  std::stable_sort(out.reports.begin(), out.reports.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return out;
}

py::dict obstacle_report_dict(const tracker::ObstacleRunReport& o) {
  py::dict d;
  d["reported"] = o.counts.reported;
  d["refused"] = o.counts.refused;
  d["holds"] = o.counts.holds;
  d["too_close"] = o.counts.too_close;
  d["dodges"] = o.counts.dodges;
  d["reconnects"] = o.counts.reconnects;
  d["not_passed"] = o.counts.not_passed;
  d["resumed"] = o.counts.resumed;
  d["held_steps"] = o.held_steps;
  d["collision_steps"] = o.collision_steps;
  d["min_clearance_m"] = o.min_clearance_m ? py::object(py::float_(*o.min_clearance_m)) : py::object(py::none());
  py::list events;
  for (const tracker::ObstacleEvent& e : o.events) events.append(py::make_tuple(e.t_s, e.text));
  d["events"] = events;
  return d;
}

py::dict track(const planner::Trajectory& plan, const VehicleProfile& vehicle, const py::object& controller, const py::object& seed,
               const py::object& rate_hz, const py::object& gains, const py::object& time_limit_factor, const py::object& obstacles,
               const py::object& field, const py::kwargs& kw) {
  only(kw, {}, "track");
  if (plan.samples.size() < 2) throw Error(ErrorKind::bad_input, "track: the trajectory has fewer than 2 samples");
  bool given = false;
  const tracker::SimOptions so = conditions(kw, "track", seed_of(seed, "track"), given);
  tracker::RunOptions ro;
  ro.control_hz = number_in(rate_hz, "track: rate_hz", 1.0, 1000.0, "Hz");
  ro.time_limit_factor = number_in(time_limit_factor, "track: time_limit_factor", 1.0, 100.0);
  const tracker::TrackerConfig config{controller_of(controller), gains_of(gains), so.latency_s, so.seed};
  if (!field.is_none()) {
    const auto f = value_of<std::shared_ptr<PyField>>(field, "track: field");
    ro.replanner = pipeline::replanner_for(f->prepared, plan, "track: field '" + f->prepared.field.name + "'");
    ro.boundary = f->prepared.field.boundary;
  }
  const bool asked = !obstacles.is_none() && py::isinstance<py::function>(obstacles);
  TimedReports timed = asked ? TimedReports{} : obstacles_of(obstacles);
  if (asked) {
    // obstacles(t_s, x_m, y_m, yaw_rad) -> datagram texts (or None), called before each control step with the true pose.
    ro.obstacles = [&obstacles](double t_s, const Pose2& pose) {
      const py::gil_scoped_acquire hold;
      const py::object got = obstacles(t_s, pose.x_m, pose.y_m, pose.yaw_rad);
      std::vector<maps::ObstacleReport> now;
      if (got.is_none()) return now;
      if (!py::isinstance<py::sequence>(got) || py::isinstance<py::str>(got))
        throw Error(ErrorKind::bad_input, "track: obstacles(t, x, y, yaw) must return a list of datagram texts or None");
      for (const py::handle text : got) {
        const inputs::ObstacleDatagram d = inputs::parse_obstacle_datagram(value_of<std::string>(text, "track: obstacles(...)"));
        if (d.error) throw Error(ErrorKind::bad_input, "track: obstacles(" + std::to_string(t_s) + ", ...): " + *d.error);
        now.insert(now.end(), d.reports.begin(), d.reports.end());
      }
      return now;
    };
  } else if (!timed.reports.empty()) {
    ro.obstacles = [&timed](double t_s, const Pose2&) {
      std::vector<maps::ObstacleReport> now;
      for (; timed.next < timed.reports.size() && timed.reports[timed.next].first <= t_s; ++timed.next) {
        now.push_back(timed.reports[timed.next].second);
      }
      return now;
    };
  }
  tracker::RunResult r;
  {
    py::gil_scoped_release release;
    r = tracker::run_closed_loop(plan, vehicle, config, so, ro);
  }
  py::dict out;
  out["metrics"] = json_value(pipeline::metrics_json(r.metrics));
  out["log"] = log_arrays(r);
  out["obstacles"] = obstacle_report_dict(r.obstacles);
  return out;
}

py::dict bench_default(const VehicleProfile& vehicle, const py::object& controllers, const py::object& seed_value,
                       const py::object& rate_hz, const py::object& gains, const py::object& progress, const py::object& logs_value,
                       const py::object& seeds, const py::object& condition_set, const py::object& speed, const py::object& plans,
                       const py::object& jobs, const py::object& noise_floor_value, const py::kwargs& kw) {
  only(kw, {}, "bench");
  bool given = false;
  const std::uint64_t seed = seed_of(seed_value, "bench");
  const tracker::SimOptions sim = conditions(kw, "bench", seed, given);
  std::vector<pipeline::BenchCondition> set = pipeline::bench_conditions(value_of<std::string>(condition_set, "bench: conditions"));
  if (given || !speed.is_none()) {
    if (set.size() != 1)
      throw Error(ErrorKind::bad_input, "bench: conditions given as keywords replace the base condition: use them with conditions='base'");
    set.front().name = "given";
    if (given) set.front().sim = sim;
    if (!speed.is_none()) set.front().speed_mps = number_in(speed, "bench: speed", 1e-3, vehicle.drive.max_speed_mps, "m/s");
  }
  const bool logs = flag_of(logs_value, "bench: logs");
  const bool floor = flag_of(noise_floor_value, "bench: noise_floor");
  pipeline::BenchSetup setup;
  setup.run.control_hz = number_in(rate_hz, "bench: rate_hz", 1.0, 1000.0, "Hz");
  setup.gains = gains_of(gains);
  setup.seeds = static_cast<int>(integer_of(seeds, "bench: seeds", 1, 10000));
  setup.seed = seed;
  setup.jobs = static_cast<int>(integer_of(jobs, "bench: jobs", 1, 256));
  setup.keep_logs = logs;
  if (!controllers.is_none()) {
    if (py::isinstance<py::str>(controllers)) throw Error(ErrorKind::bad_input, "bench: controllers must be a list of names, not a str");
    for (const py::object& c :
         value_of<std::vector<py::object>>(value_of<py::sequence>(controllers, "bench: controllers"), "bench: controllers")) {
      setup.controllers.push_back(controller_of(c));
    }
    if (setup.controllers.empty()) throw Error(ErrorKind::bad_input, "bench: controllers is empty (None: all of them)");
  }
  if (!plans.is_none()) {
    if (py::isinstance<py::str>(plans))
      throw Error(ErrorKind::bad_input, "bench: plans must be a list of (name, Trajectory) pairs, not a str");
    for (const py::object& item : value_of<std::vector<py::object>>(value_of<py::sequence>(plans, "bench: plans"), "bench: plans")) {
      const auto pair = value_of<py::tuple>(item, "bench: plans: an item");
      if (pair.size() != 2) throw Error(ErrorKind::bad_input, "bench: plans: an item must be a (name, Trajectory) pair");
      setup.extra.push_back({value_of<std::string>(pair[0], "bench: plans: a name"),
                             value_of<planner::Trajectory>(pair[1], "bench: plans: a trajectory"), true});
    }
  }
  if (!progress.is_none() && !PyCallable_Check(progress.ptr()))
    throw Error(ErrorKind::bad_input, "bench: progress must be callable(done, total) or None");
  std::function<void(std::size_t, std::size_t)> hook;
  if (!progress.is_none()) {
    // Called on this thread (run_bench_suite reports there): the GIL taken back for it.
    hook = [callable = progress.ptr()](std::size_t done, std::size_t total) {
      py::gil_scoped_acquire gil;
      py::handle{callable}(done, total);
    };
  }
  pipeline::BenchSuite suite;
  std::vector<pipeline::NoiseFloor> noise;
  {
    py::gil_scoped_release release;
    suite = pipeline::run_bench_suite(vehicle, set, setup, hook);
    if (floor) noise = pipeline::noise_floor(vehicle, setup);
  }
  py::list cells;
  for (pipeline::BenchCell& c : suite.cells) {
    py::dict d;
    d["condition"] = suite.conditions[c.condition].name;
    d["scenario"] = suite.scenarios[c.condition][c.scenario].name;
    d["controller"] = c.controller;
    d["not_driveable"] = c.not_driveable.empty() ? py::object(py::none()) : py::object(py::str(c.not_driveable));
    if (c.not_driveable.empty()) {
      d["cross_track_rms_m"] = json_value(pipeline::seed_stats_json(c.rms));
      d["cross_track_p95_m"] = json_value(pipeline::seed_stats_json(c.p95));
      d["cross_track_max_m"] = json_value(pipeline::seed_stats_json(c.max));
      d["finished"] = c.finished;
      d["peak_steer_rate_deg_s"] = rad_to_deg(c.peak_steer_rate_radps);
      d["peak_steer_accel_deg_s2"] = rad_to_deg(c.peak_steer_accel_radps2);
      py::list runs;
      for (const tracker::RunMetrics& m : c.runs) runs.append(json_value(pipeline::metrics_json(m)));
      d["runs"] = runs;
      if (logs && c.first) d["log"] = log_arrays(*c.first);
    }
    cells.append(d);
  }
  py::list conds;
  for (const pipeline::BenchCondition& c : suite.conditions) conds.append(json_value(pipeline::condition_json(c)));
  py::dict out;
  out["suite"] = "default";
  out["seeds"] = suite.seeds;
  out["conditions"] = conds;
  out["cells"] = cells;
  if (floor) {
    py::list f;
    for (const pipeline::NoiseFloor& n : noise) {
      py::dict d;
      d["controller"] = n.controller, d["pose_error"] = n.pose_error, d["seen_rms_m"] = n.seen_rms_m, d["with_rms_m"] = n.with_rms_m;
      d["without_rms_m"] = n.without_rms_m, d["passed"] = n.passed;
      f.append(d);
    }
    out["noise_floor"] = f;
  }
  return out;
}

// The controller table: names, labels, what they drive, gains with ranges.
py::dict controller_table() {
  const auto gains = [](std::span<const tracker::GainSpec> specs) {
    py::list l;
    for (const tracker::GainSpec& g : specs) {
      py::dict d;
      d["name"] = std::string(g.name), d["default"] = g.default_value, d["min"] = g.min, d["max"] = g.max, d["help"] = std::string(g.help);
      l.append(d);
    }
    return l;
  };
  py::dict out;
  py::list all;
  for (const tracker::ControllerInfo* c : tracker::controllers()) {
    py::dict d;
    d["name"] = std::string(c->name), d["label"] = std::string(c->label), d["summary"] = std::string(c->summary);
    d["steers_rear"] = c->can.steers_rear, d["gains"] = gains(c->gains);
    all.append(d);
  }
  out["controllers"] = all;
  out["tracker_gains"] = gains(tracker::tracker_gain_specs());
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
  m.def("_track", &track, py::arg("trajectory"), py::arg("vehicle"), py::arg("controller") = "mpc", py::arg("seed") = 1,
        py::arg("rate_hz") = 50.0, py::arg("gains") = py::none(), py::arg("time_limit_factor") = 3.0, py::arg("obstacles") = py::none(),
        py::arg("field") = py::none());
  m.def("_bench_default", &bench_default, py::arg("vehicle"), py::arg("controllers") = py::none(), py::arg("seed") = 1,
        py::arg("rate_hz") = 50.0, py::arg("gains") = py::none(), py::arg("progress") = py::none(), py::arg("logs") = false,
        py::arg("seeds") = 20, py::arg("conditions") = "base", py::arg("speed") = py::none(), py::arg("plans") = py::none(),
        py::arg("jobs") = 1, py::arg("noise_floor") = false);
  m.def("_controllers", &controller_table);
  m.def("_bench_paper", &bench_paper, py::arg("vehicle"), py::arg("seed") = 1);
}
