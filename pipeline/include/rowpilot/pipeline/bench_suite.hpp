#pragma once
// The path-following benchmark: every scenario of the default suite
// (tracker/scenarios.hpp) followed by every controller on the closed-loop
// simulator under one set of conditions, and the same over several seeds for
// OMPL's benchmark log format. `rowpilot bench` formats what these return.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <iterator>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "rowpilot/tracker/run.hpp"
#include "rowpilot/tracker/scenarios.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::pipeline {

// The controllers every suite compares, in the order it reports them.
inline constexpr tracker::ControllerKind kBenchControllers[] = {tracker::ControllerKind::four_ws, tracker::ControllerKind::pure_pursuit,
                                                                 tracker::ControllerKind::stanley};

// The suite's conditions: RTK-grade pose noise (2 cm), 50 ms latency, 5 %
// longitudinal slip; the rest as SimOptions has it.
[[nodiscard]] tracker::SimOptions default_bench_conditions(std::uint64_t seed);

struct BenchRun {
  std::size_t scenario = 0;  // index into BenchSuite::scenarios
  tracker::ControllerKind controller = tracker::ControllerKind::four_ws;
  tracker::RunResult result;
};

struct BenchSuite {
  std::vector<tracker::Scenario> scenarios;
  std::vector<BenchRun> runs;  // scenario by scenario, the controllers' order within each
};

// What a suite runs besides its conditions: the controllers (a gain sweep
// may run one), their gains and the control loop's options (its rate).
struct BenchSetup {
  std::vector<tracker::ControllerKind> controllers{std::begin(kBenchControllers), std::end(kBenchControllers)};
  tracker::TrackerGains gains;
  tracker::RunOptions run;
};

// Runs the suite; `on_run` (if given) sees each run as it ends, with the
// runs done and in all, for progress and streaming output.
[[nodiscard]] BenchSuite run_bench_suite(const VehicleProfile& vehicle, const tracker::SimOptions& conditions,
                                         const std::function<void(const BenchSuite&, const BenchRun&, std::size_t done, std::size_t total)>& on_run = {},
                                         const BenchSetup& setup = {});

// A run's metrics as the JSON reports of `rowpilot bench --out` give them
// (docs/tracker.md): SI, but the heading and steering rate in degrees.
[[nodiscard]] nlohmann::json metrics_json(const tracker::RunMetrics& m);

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

// One scenario followed by each controller over `seeds` seeds (conditions'
// seed, +1, ...): per controller, the metrics of each seed's run.
struct SeededRuns {
  tracker::ControllerKind controller = tracker::ControllerKind::four_ws;
  std::vector<tracker::RunMetrics> metrics;
};
[[nodiscard]] std::vector<SeededRuns> run_seeds(const tracker::Scenario& scenario, const VehicleProfile& vehicle,
                                                const tracker::SimOptions& conditions, int seeds);

}  // namespace rowpilot::pipeline
