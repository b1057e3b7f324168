#include "rowpilot/pipeline/bench_suite.hpp"

#include <iterator>

namespace rowpilot::pipeline {

tracker::SimOptions default_bench_conditions(std::uint64_t seed) {
  tracker::SimOptions so;
  so.pose_noise_m = 0.02;
  so.latency_s = 0.05;
  so.slip_longitudinal = 0.05;
  so.seed = seed;
  return so;
}

BenchSuite run_bench_suite(const VehicleProfile& vehicle, const tracker::SimOptions& conditions,
                           const std::function<void(const BenchSuite&, const BenchRun&, std::size_t, std::size_t)>& on_run) {
  BenchSuite suite;
  suite.scenarios = tracker::default_scenarios(vehicle);
  const std::size_t total = suite.scenarios.size() * std::size(kBenchControllers);
  for (std::size_t s = 0; s < suite.scenarios.size(); ++s) {
    for (const tracker::ControllerKind k : kBenchControllers) {
      suite.runs.push_back({s, k, tracker::run_closed_loop(suite.scenarios[s].plan, vehicle, k, conditions)});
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
