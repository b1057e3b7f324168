// One control step of each tracker (projection onto the path, control law,
// exact inverse kinematics) on the S-curve weave, and the simulator's speed.
// Targets: a control step under 5 us; the simulator faster than 1000x real time.

#include <benchmark/benchmark.h>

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

void BM_ControlStep(benchmark::State& state) {
  const ControllerInfo& info = *controllers()[static_cast<std::size_t>(state.range(0))];
  const auto path = std::make_shared<const PathReference>(weave());
  PathTracker tracker = make_tracker(path, vehicle(), {std::string(info.name), {}, 0.05, 1}, 0.02);
  // Poses along the plan, slightly off it, as a run would present them.
  std::vector<Pose2> poses;
  for (std::size_t i = 0; i < weave().samples.size(); i += 5) {
    Pose2 p = weave().samples[i].pose();
    p.y_m += 0.02;
    poses.push_back(p);
  }
  (void)tracker.step(poses.front(), WheelStates{});  // past the first re-steer
  WheelStates wheels{};
  std::size_t i = 0;
  for (auto _ : state) {
    const StepResult r = tracker.step(poses[i], wheels);
    benchmark::DoNotOptimize(r);
    wheels = r.setpoints;
    if (++i == poses.size()) i = 0;
  }
  state.SetLabel(std::string(info.name));
}
BENCHMARK(BM_ControlStep)->DenseRange(0, static_cast<int>(controllers().size()) - 1);

// A whole closed-loop run of the weave (50.9 s of robot time) with the real actuators.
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
