#include "rowpilot/pipeline/bench_suite.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <sstream>
#include <thread>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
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
          {"limited_steps", m.limited_steps},
          {"non_rigid_steps", m.non_rigid_steps},
          {"stopped_steps", m.stopped_steps},
          {"peak_steer_rate_deg_s", rad_to_deg(m.peak_steer_rate_radps)},
          {"peak_steer_accel_deg_s2", rad_to_deg(m.peak_steer_accel_radps2)},
          {"peak_wheel_accel_mps2", m.peak_wheel_accel_mps2},
          {"steer_travel_deg", rad_to_deg(m.steer_travel_rad)},
          {"finished", m.finished}};
}

nlohmann::json seed_stats_json(const SeedStats& s) {
  return {{"median", s.median}, {"ci95", {s.ci_lo, s.ci_hi}}, {"p95", s.p95}, {"max", s.max}};
}

nlohmann::json condition_json(const BenchCondition& c) {
  const tracker::SimOptions& o = c.sim;
  return {{"name", c.name},
          {"speed_mps", c.speed_mps},
          {"body", o.body == tracker::BodyModel::tyres ? "tyres" : "kinematic"},
          {"mu", o.mu},
          {"side_slope_deg", rad_to_deg(o.side_slope_rad)},
          {"grade_deg", rad_to_deg(o.grade_rad)},
          {"pose_error", o.pose_error == tracker::PoseErrorKind::white ? "white" : "rtk"},
          {"pose_noise_m", o.pose_noise_m},
          {"heading_noise_deg", rad_to_deg(o.heading_noise_rad)},
          {"fix_losses_per_hour", o.fix_losses_per_hour ? nlohmann::json(*o.fix_losses_per_hour) : nlohmann::json()},
          {"latency_s", o.latency_s},
          {"perfect_actuators", o.perfect_actuators}};
}

namespace {

constexpr const char* kWheels[] = {"fl", "fr", "rl", "rr"};

// P(X <= k) for X ~ Binomial(n, 1/2).
double binomial_half_cdf(int n, int k) {
  double sum = 0.0, term = std::pow(0.5, n);  // C(n, 0) / 2^n
  for (int i = 0; i <= k; ++i) {
    sum += term;
    term *= static_cast<double>(n - i) / static_cast<double>(i + 1);
  }
  return sum;
}

}  // namespace

SeedStats seed_stats(std::vector<double> v) {
  SeedStats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  s.median = n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  s.max = v.back();
  s.p95 = v[static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(n))) - 1];  // nearest rank
  // [x_(j), x_(n-j+1)] covers the median with 1 - 2 P(X <= j - 1): the largest j keeping that >= 95 %.
  std::size_t j = 0;
  while (j + 1 <= n / 2 && 2.0 * binomial_half_cdf(static_cast<int>(n), static_cast<int>(j)) <= 0.05) ++j;
  s.ci_lo = j == 0 ? v.front() : v[j - 1];
  s.ci_hi = j == 0 ? v.back() : v[n - j];
  return s;
}

std::vector<RunLogColumn> run_log_columns() {
  std::vector<RunLogColumn> c = {{"t_s", 3},          {"x_m", 4},     {"y_m", 4},     {"heading_rad", 5},   {"measured_x_m", 4},
                                 {"measured_y_m", 4}, {"ref_x_m", 4}, {"ref_y_m", 4}, {"cross_track_m", 4}, {"heading_error_rad", 5},
                                 {"phase", -1},       {"segment", 0}};
  for (const char* w : kWheels) c.push_back({std::string("sp_angle_deg_") + w, 3}), c.push_back({std::string("sp_speed_mps_") + w, 4});
  for (const char* w : kWheels) c.push_back({std::string("angle_deg_") + w, 3}), c.push_back({std::string("speed_mps_") + w, 4});
  c.push_back({"rtk_fixed", 0});
  return c;
}

std::vector<double> run_log_numbers(const tracker::RunLogRow& x) {
  std::vector<double> v = {x.t_s,
                           x.pose.x_m,
                           x.pose.y_m,
                           x.pose.yaw_rad,
                           x.measured.x_m,
                           x.measured.y_m,
                           x.reference.point.x,
                           x.reference.point.y,
                           x.cross_track_m,
                           x.heading_error_rad,
                           static_cast<double>(x.segment)};
  for (const WheelState& w : x.setpoints) v.push_back(rad_to_deg(w.angle_rad)), v.push_back(w.speed_mps);
  for (const WheelState& w : x.actual) v.push_back(rad_to_deg(w.angle_rad)), v.push_back(w.speed_mps);
  v.push_back(x.rtk_fixed ? 1.0 : 0.0);
  return v;
}

std::string_view run_log_phase(const tracker::RunLogRow& x) { return tracker::to_string(x.phase); }

std::string run_log_csv(const tracker::RunResult& r) {
  const std::vector<RunLogColumn> columns = run_log_columns();
  std::ostringstream o;
  for (std::size_t i = 0; i < columns.size(); ++i) o << (i ? "," : "") << columns[i].name;
  o << "\n";
  for (const tracker::RunLogRow& x : r.log) {
    const std::vector<double> v = run_log_numbers(x);
    for (std::size_t i = 0, k = 0; i < columns.size(); ++i) {
      o << (i ? "," : "");
      if (columns[i].decimals < 0)
        o << run_log_phase(x);
      else
        o << fixed(v[k++], columns[i].decimals);
    }
    o << "\n";
  }
  return o.str();
}

BenchCondition base_condition() {
  BenchCondition c;
  c.name = "base";
  c.speed_mps = 1.0;
  c.sim.pose_noise_m = 0.02;
  c.sim.latency_s = 0.05;
  return c;
}

std::vector<BenchCondition> bench_conditions(std::string_view set) {
  const BenchCondition base = base_condition();
  if (set == "base") return {base};
  if (set != "sweep") throw_bad_input("conditions: '" + std::string(set) + "' is not " + kConditionSets);
  std::vector<BenchCondition> out{base};
  const auto vary = [&](std::string name, auto&& change) {
    BenchCondition c = base;
    c.name = std::move(name);
    change(c);
    out.push_back(c);
  };
  for (const double v : {0.5, 2.0, 2.778}) vary(fixed(v, v == 2.778 ? 3 : 1) + " m/s", [v](BenchCondition& c) { c.speed_mps = v; });
  for (const double deg : {5.0, 10.0})
    vary(fixed(deg, 0) + " deg side slope", [deg](BenchCondition& c) { c.sim.side_slope_rad = deg_to_rad(deg); });
  vary("wet (mu 0.4)", [](BenchCondition& c) { c.sim.mu = 0.4; });
  vary("rtk error", [](BenchCondition& c) { c.sim.pose_error = tracker::PoseErrorKind::rtk, c.sim.pose_noise_m = 0.0; });
  vary("rtk, fix lost 60/h", [](BenchCondition& c) {
    c.sim.pose_error = tracker::PoseErrorKind::rtk, c.sim.pose_noise_m = 0.0, c.sim.fix_losses_per_hour = 60.0;
  });
  vary("latency 0 ms", [](BenchCondition& c) { c.sim.latency_s = 0.0; });
  vary("latency 100 ms", [](BenchCondition& c) { c.sim.latency_s = 0.1; });
  vary("hard field", [](BenchCondition& c) {
    c.speed_mps = 2.778, c.sim.pose_error = tracker::PoseErrorKind::rtk, c.sim.pose_noise_m = 0.0;
    c.sim.side_slope_rad = deg_to_rad(5.0), c.sim.mu = 0.4;
  });
  return out;
}

namespace {

std::vector<std::string> controllers_of(const BenchSetup& setup) {
  std::vector<std::string> names = setup.controllers;
  if (names.empty()) {
    for (const tracker::ControllerInfo* c : tracker::controllers()) names.emplace_back(c->name);
  }
  std::vector<const tracker::ControllerInfo*> infos;
  for (const std::string& n : names) infos.push_back(&tracker::controller_named(n, "controllers"));
  tracker::check_gains(setup.gains, infos);
  if (!(setup.seeds >= 1 && setup.seeds <= 10000)) throw_bad_input("seeds must be in [1, 10000]");
  if (!(setup.jobs >= 1 && setup.jobs <= 256)) throw_bad_input("jobs must be in [1, 256]");
  return names;
}

tracker::TrackerConfig config_for(const BenchSetup& setup, const std::string& controller, const tracker::SimOptions& sim,
                                  std::uint64_t seed) {
  tracker::TrackerConfig t;
  t.controller = controller;
  // Each controller takes the gains that are its own or the tracker's.
  const tracker::ControllerInfo& info = tracker::controller_named(controller, "controllers");
  for (const auto& [name, value] : setup.gains) {
    bool mine = false;
    for (const tracker::GainSpec& g : info.gains) mine = mine || g.name == name;
    for (const tracker::GainSpec& g : tracker::tracker_gain_specs()) mine = mine || g.name == name;
    if (mine) t.gains.emplace(name, value);
  }
  t.latency_s = sim.latency_s;
  t.seed = seed;
  return t;
}

// Runs `jobs` of work on `threads` threads, reporting on the calling thread;
// the first exception (a worker's or the reporter's) is rethrown after all have stopped.
void run_parallel(std::size_t total, int threads, const std::function<void(std::size_t)>& work,
                  const std::function<void(std::size_t, std::size_t)>& progress) {
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  std::mutex mutex;
  std::condition_variable cv;
  std::size_t done = 0;
  std::exception_ptr failure;
  const auto worker = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= total || stop) break;
      try {
        work(i);
      } catch (...) {
        std::lock_guard lock(mutex);
        if (!failure) failure = std::current_exception();
        stop = true;
      }
      {
        std::lock_guard lock(mutex);
        ++done;
      }
      cv.notify_one();
    }
  };
  std::vector<std::thread> pool;
  for (int k = 0; k < threads; ++k) pool.emplace_back(worker);
  std::size_t reported = 0;
  for (;;) {
    std::unique_lock lock(mutex);
    cv.wait(lock, [&] { return done > reported || done == total || stop; });
    const std::size_t now = done;
    const bool end = now == total || stop;
    lock.unlock();
    if (progress && now > reported && !stop) {
      try {
        progress(now, total);
      } catch (...) {
        std::lock_guard guard(mutex);
        if (!failure) failure = std::current_exception();
        stop = true;
      }
    }
    reported = now;
    if (end) break;
  }
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace

BenchSuite run_bench_suite(const VehicleProfile& vehicle, const std::vector<BenchCondition>& conditions, const BenchSetup& setup,
                           const std::function<void(std::size_t, std::size_t)>& progress) {
  BenchSuite suite;
  suite.controllers = controllers_of(setup);
  suite.conditions = conditions;
  suite.seeds = setup.seeds;
  // Every cell, and every run of a cell that can be driven.
  struct Job {
    std::size_t cell;
    int seed_index;
  };
  std::vector<Job> jobs;
  for (std::size_t c = 0; c < conditions.size(); ++c) {
    std::vector<tracker::Scenario> scenarios = tracker::default_scenarios(vehicle, conditions[c].speed_mps);
    scenarios.insert(scenarios.end(), setup.extra.begin(), setup.extra.end());
    for (std::size_t s = 0; s < scenarios.size(); ++s) {
      for (const std::string& name : suite.controllers) {
        BenchCell cell;
        cell.condition = c;
        cell.scenario = s;
        cell.controller = name;
        cell.not_driveable =
            tracker::why_not_driveable(tracker::controller_named(name, "controllers"), scenarios[s].plan, vehicle).value_or("");
        if (cell.not_driveable.empty()) {
          cell.runs.resize(static_cast<std::size_t>(setup.seeds));
          for (int k = 0; k < setup.seeds; ++k) jobs.push_back({suite.cells.size(), k});
        }
        suite.cells.push_back(std::move(cell));
      }
    }
    suite.scenarios.push_back(std::move(scenarios));
  }
  run_parallel(
      jobs.size(), setup.jobs,
      [&](std::size_t j) {
        BenchCell& cell = suite.cells[jobs[j].cell];
        const BenchCondition& condition = suite.conditions[cell.condition];
        tracker::SimOptions sim = condition.sim;
        sim.seed = setup.seed + static_cast<std::uint64_t>(jobs[j].seed_index);
        tracker::RunResult r = tracker::run_closed_loop(suite.scenarios[cell.condition][cell.scenario].plan, vehicle,
                                                        config_for(setup, cell.controller, sim, sim.seed), sim, setup.run);
        cell.runs[static_cast<std::size_t>(jobs[j].seed_index)] = r.metrics;
        if (setup.keep_logs && jobs[j].seed_index == 0) cell.first = std::move(r);
      },
      progress);
  for (BenchCell& cell : suite.cells) {
    std::vector<double> rms, p95, max;
    for (const tracker::RunMetrics& m : cell.runs) {
      rms.push_back(m.cross_track_rms_m), p95.push_back(m.cross_track_p95_m), max.push_back(m.cross_track_max_m);
      cell.finished += m.finished ? 1 : 0;
      cell.peak_steer_rate_radps = std::max(cell.peak_steer_rate_radps, m.peak_steer_rate_radps);
      cell.peak_steer_accel_radps2 = std::max(cell.peak_steer_accel_radps2, m.peak_steer_accel_radps2);
    }
    cell.rms = seed_stats(rms), cell.p95 = seed_stats(p95), cell.max = seed_stats(max);
  }
  return suite;
}

std::vector<NoiseFloor> noise_floor(const VehicleProfile& vehicle, const BenchSetup& setup) {
  const std::vector<std::string> names = controllers_of(setup);
  const tracker::Scenario lane = tracker::default_scenarios(vehicle, 1.0).front();
  struct Case {
    std::string name;
    tracker::SimOptions sim;
  };
  std::vector<Case> cases(3);
  cases[0].name = "none";
  cases[1].name = "white 2 cm", cases[1].sim.pose_noise_m = 0.02;
  cases[2].name = "rtk", cases[2].sim.pose_error = tracker::PoseErrorKind::rtk;
  // The lateral error the controller sees, per case and seed: the measured pose against the true one, across the lane (y).
  struct Result {
    double seen_sq = 0.0, true_sq = 0.0;
    std::size_t n = 0, runs = 0;
  };
  std::vector<Result> results(names.size() * cases.size());
  const std::size_t per = cases.size() * static_cast<std::size_t>(setup.seeds);
  std::mutex mutex;
  run_parallel(names.size() * per, setup.jobs,
               [&](std::size_t j) {
                 const std::size_t k = j / per, c = (j % per) / static_cast<std::size_t>(setup.seeds);
                 tracker::SimOptions sim = cases[c].sim;
                 sim.seed = setup.seed + j % static_cast<std::size_t>(setup.seeds);
                 const tracker::RunResult r =
                     tracker::run_closed_loop(lane.plan, vehicle, config_for(setup, names[k], sim, sim.seed), sim, setup.run);
                 double seen = 0.0;
                 std::size_t n = 0;
                 for (const tracker::RunLogRow& row : r.log) {
                   if (row.phase != tracker::TrackerPhase::drive) continue;
                   seen += (row.measured.y_m - row.pose.y_m) * (row.measured.y_m - row.pose.y_m);
                   ++n;
                 }
                 std::lock_guard lock(mutex);
                 Result& out = results[k * cases.size() + c];
                 out.seen_sq += seen, out.n += n;
                 out.true_sq += r.metrics.cross_track_rms_m * r.metrics.cross_track_rms_m;
                 ++out.runs;
               },
               {});
  std::vector<NoiseFloor> out;
  for (std::size_t k = 0; k < names.size(); ++k) {
    const Result& clean = results[k * cases.size()];
    const double without = std::sqrt(clean.true_sq / static_cast<double>(std::max<std::size_t>(clean.runs, 1)));
    for (std::size_t c = 1; c < cases.size(); ++c) {
      const Result& r = results[k * cases.size() + c];
      NoiseFloor f;
      f.controller = names[k];
      f.pose_error = cases[c].name;
      f.seen_rms_m = std::sqrt(r.seen_sq / static_cast<double>(std::max<std::size_t>(r.n, 1)));
      f.with_rms_m = std::sqrt(r.true_sq / static_cast<double>(std::max<std::size_t>(r.runs, 1)));
      f.without_rms_m = without;
      f.passed = f.seen_rms_m > 0.0 ? std::sqrt(std::max(0.0, f.with_rms_m * f.with_rms_m - without * without)) / f.seen_rms_m : 0.0;
      out.push_back(f);
    }
  }
  return out;
}

}  // namespace rowpilot::pipeline
