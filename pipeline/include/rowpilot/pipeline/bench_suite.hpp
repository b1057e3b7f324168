#pragma once
// The path-following benchmark (docs/tracker.md, "The benchmark"): every
// scenario of the suite (tracker/scenarios.hpp, and any plans given) followed
// by every controller on the closed-loop simulator, under each condition of
// a set, over many seeds, with each cell's statistics over the seeds.
// `rowpilot bench` and Python's rowpilot.bench format what these return.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "rowpilot/tracker/run.hpp"
#include "rowpilot/tracker/scenarios.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::pipeline {

// One set of conditions.
struct BenchCondition {
  std::string name;         // "base", "2.778 m/s", "10 deg side slope", ...
  double speed_mps = 1.0;   // the scenarios' top speed
  tracker::SimOptions sim;  // ground, pose error, latency (its seed is replaced per run)
};

// The base: 1 m/s, flat dry ground (mu 0.8), 2 cm white pose noise, 50 ms
// latency, the tyre model.
[[nodiscard]] BenchCondition base_condition();
// "base" (the base alone), or "sweep": the base and each factor varied on
// its own (speed 0.5, 2 and 2.778 m/s; 5 and 10 deg side slope; wet ground,
// mu 0.4; RTK pose error, and with loss of fix; latency 0 and 100 ms), and a
// hard field (2.778 m/s, RTK, 5 deg side slope, wet). Throws rowpilot::Error
// (bad_input) for another name.
[[nodiscard]] std::vector<BenchCondition> bench_conditions(std::string_view set);
inline constexpr const char* kConditionSets = "base or sweep";

struct BenchSetup {
  std::vector<std::string> controllers;  // empty: every controller of the table
  tracker::Gains gains;                  // by name, each taken by the controllers that have it
  tracker::RunOptions run;               // the control rate
  int seeds = 20;                        // runs per cell: seed, seed + 1, ...
  std::uint64_t seed = 1;
  std::vector<tracker::Scenario> extra;  // plans of the user's (rowpilot bench --plan), at their own speed
  int jobs = 1;                          // threads
  bool keep_logs = false;                // keep the first seed's log of every cell (plots)
};

// The statistics of one metric over a cell's seeds: the median with a
// distribution-free 95 % confidence interval (order statistics of the
// binomial: for 20 seeds the 6th and 15th values), the 95th percentile, the
// worst.
struct SeedStats {
  double median = 0.0, ci_lo = 0.0, ci_hi = 0.0, p95 = 0.0, max = 0.0;
};
[[nodiscard]] SeedStats seed_stats(std::vector<double> values);

// One scenario, one controller, one condition: its runs over the seeds.
struct BenchCell {
  std::size_t condition = 0;  // into BenchSuite::conditions
  std::size_t scenario = 0;   // into BenchSuite::scenarios[condition]
  std::string controller;
  std::string not_driveable;                // why the controller was not run on the scenario (empty: it was)
  std::vector<tracker::RunMetrics> runs;    // per seed
  std::optional<tracker::RunResult> first;  // the first seed's run with its log (BenchSetup::keep_logs)
  SeedStats rms, p95, max;                  // of the runs' cross-track RMS, p95 and max, m
  int finished = 0;
  double peak_steer_rate_radps = 0.0, peak_steer_accel_radps2 = 0.0;  // over the runs
};

struct BenchSuite {
  std::vector<BenchCondition> conditions;
  std::vector<std::vector<tracker::Scenario>> scenarios;  // per condition (timed at its speed)
  std::vector<BenchCell> cells;                           // condition by condition, scenario by scenario, the controllers' order within
  std::vector<std::string> controllers;
  int seeds = 0;
};

// Runs the suite; `progress` (if given) is called on the calling thread with
// the runs done and in all. Throws rowpilot::Error (bad_input) for an unknown
// controller or gain, or a gain out of range.
[[nodiscard]] BenchSuite run_bench_suite(const VehicleProfile& vehicle, const std::vector<BenchCondition>& conditions,
                                         const BenchSetup& setup,
                                         const std::function<void(std::size_t done, std::size_t total)>& progress = {});

// How much of the pose error reaches the true path: per controller and pose
// error (white 2 cm at the control rate; the profile's RTK model), on the
// straight lane at 1 m/s with no latency, over the seeds: the lateral RMS of
// the error the controller sees, the true cross-track RMS with that error
// and with none, and the share of the error that passes,
// sqrt(max(0, rms_with^2 - rms_without^2)) / rms_seen.
struct NoiseFloor {
  std::string controller;
  std::string pose_error;  // "white 2 cm" or "rtk"
  double seen_rms_m = 0.0, with_rms_m = 0.0, without_rms_m = 0.0, passed = 0.0;
};
[[nodiscard]] std::vector<NoiseFloor> noise_floor(const VehicleProfile& vehicle, const BenchSetup& setup);

// A run's metrics as the JSON reports of `rowpilot bench --out` give them
// (docs/tracker.md): SI, but the heading and steering in degrees.
[[nodiscard]] nlohmann::json metrics_json(const tracker::RunMetrics& m);
[[nodiscard]] nlohmann::json seed_stats_json(const SeedStats& s);
[[nodiscard]] nlohmann::json condition_json(const BenchCondition& c);

// The tracking log (docs/formats.md, "Tracking log"): its columns in order,
// each with the decimals the CSV prints (-1: the phase, a word); a row's
// numbers in that order without the phase; the row's phase; the CSV.
struct RunLogColumn {
  std::string name;
  int decimals = 0;
};
[[nodiscard]] std::vector<RunLogColumn> run_log_columns();
[[nodiscard]] std::vector<double> run_log_numbers(const tracker::RunLogRow& row);
[[nodiscard]] std::string_view run_log_phase(const tracker::RunLogRow& row);
[[nodiscard]] std::string run_log_csv(const tracker::RunResult& run);

}  // namespace rowpilot::pipeline
