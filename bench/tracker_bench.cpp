// One control step of each controller (projection onto the path, control
// law, the actuator envelope) on the S-curve weave, and the simulator's speed.
// Targets: the decoupled law's step under 5 us, the MPC's median under 2 ms;
// the simulator faster than 500x real time.

#include <benchmark/benchmark.h>

#include <memory>
#include <optional>

#include "rowpilot/tracker/run.hpp"
#include "rowpilot/tracker/scenarios.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"

namespace {

using namespace rowpilot;
using namespace rowpilot::tracker;

const VehicleProfile& vehicle() {
  static const VehicleProfile v = load_vehicle_profile(ROWPILOT_SOURCE_DIR "/examples/vehicles/paper_prototype.yaml");
  return v;
}

const planner::Trajectory& weave() {
  static const planner::Trajectory t = [] {
    for (Scenario& s : default_scenarios(vehicle())) {
      if (s.name == "S-curve weave") return s.plan;
    }
    return planner::Trajectory{};
  }();
  return t;
}

// One control step of each controller as a run meets it: the measured poses
// and wheels of a closed-loop run of the weave under the benchmark's base
// condition (2 cm pose noise, 50 ms latency, tyres), replayed through a
// fresh tracker, so that every step sees the state the run gave it.
void BM_ControlStep(benchmark::State& state) {
  const ControllerInfo& info = *controllers()[static_cast<std::size_t>(state.range(0))];
  const TrackerConfig config{std::string(info.name), {}, 0.05, 1};
  SimOptions so;
  so.pose_noise_m = 0.02;
  so.latency_s = 0.05;
  const RunResult run = run_closed_loop(weave(), vehicle(), config, so);
  const auto path = std::make_shared<const PathReference>(weave());
  std::size_t i = run.log.size();
  std::optional<PathTracker> tracker;
  for (auto _ : state) {
    if (i == run.log.size()) {
      state.PauseTiming();
      tracker.emplace(make_tracker(path, vehicle(), config, 0.02));
      i = 0;
      state.ResumeTiming();
    }
    const StepResult r = tracker->step(run.log[i].measured, run.log[i].actual);
    benchmark::DoNotOptimize(r);
    ++i;
  }
  state.SetLabel(std::string(info.name));
}
BENCHMARK(BM_ControlStep)->DenseRange(0, static_cast<int>(controllers().size()) - 1)->Unit(benchmark::kMicrosecond);

// A whole closed-loop run of the weave (49.6 s of robot time) with the real actuators.
void BM_ClosedLoopRun(benchmark::State& state) {
  SimOptions so;
  so.pose_noise_m = 0.02;
  so.latency_s = 0.05;
  double simulated = 0.0;
  for (auto _ : state) {
    const RunResult r = run_closed_loop(weave(), vehicle(), {"4ws", {}, so.latency_s, so.seed}, so);
    simulated = r.metrics.time_s;
    benchmark::DoNotOptimize(r);
  }
  state.counters["robot_s"] = simulated;
  state.counters["x_real_time"] = benchmark::Counter(simulated * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ClosedLoopRun)->Unit(benchmark::kMillisecond);

}  // namespace
