#pragma once
// The path-following benchmark: every scenario of the default suite
// (tracker/scenarios.hpp) followed by every controller on the closed-loop
// simulator under one set of conditions, and the same over several seeds for
// OMPL's benchmark log format. `rowpilot bench` formats what these return.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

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
  std::vector<BenchRun> runs;  // scenario by scenario, kBenchControllers' order within each
};

// Runs the suite; `on_run` (if given) sees each run as it ends, with the
// runs done and in all, for progress and streaming output.
[[nodiscard]] BenchSuite run_bench_suite(const VehicleProfile& vehicle, const tracker::SimOptions& conditions,
                                         const std::function<void(const BenchSuite&, const BenchRun&, std::size_t done, std::size_t total)>& on_run = {});

// One scenario followed by each controller over `seeds` seeds (conditions'
// seed, +1, ...): per controller, the metrics of each seed's run.
struct SeededRuns {
  tracker::ControllerKind controller = tracker::ControllerKind::four_ws;
  std::vector<tracker::RunMetrics> metrics;
};
[[nodiscard]] std::vector<SeededRuns> run_seeds(const tracker::Scenario& scenario, const VehicleProfile& vehicle,
                                                const tracker::SimOptions& conditions, int seeds);

}  // namespace rowpilot::pipeline
