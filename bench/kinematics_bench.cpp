// Inverse and forward kinematics per call. Target: inverse under 100 ns on one
// core of the 2-core CI machine.

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/paper_eds.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"
#include "rowpilot/vehicle_model/steering_mode.hpp"

namespace {

using namespace rowpilot;

const VehicleProfile& profile() {
  static const VehicleProfile p = load_vehicle_profile(ROWPILOT_SOURCE_DIR "/examples/vehicles/paper_prototype.yaml");
  return p;
}

// A control loop's commands: a weave like the paper's Case 3 (counter-phase,
// growing steering amplitude up to 30 deg) sampled at 50 Hz, every one feasible.
std::vector<Twist2> weave() {
  std::vector<Twist2> out(1024);
  for (std::size_t k = 0; k < out.size(); ++k) {
    const double t = static_cast<double>(k) / 50.0;
    const double delta = 0.5236 * (t / 20.48) * std::sin(2.0 * 3.14159 * t / 3.0);
    out[k] = *to_twist(CounterPhase{2.778, delta}, profile().geometry);
  }
  return out;
}

// Random twists, a sixth of them infeasible: the worst case for branch prediction.
std::vector<Twist2> twists() {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> v(0.2, 2.5), vy(-0.5, 0.5), w(-1.5, 1.5);
  std::vector<Twist2> out(1024);
  for (Twist2& t : out) t = {v(rng), vy(rng), w(rng)};
  return out;
}

void BM_InverseKinematics(benchmark::State& state) {
  const InverseKinematics ik(profile());
  const auto input = weave();
  WheelAngles current{};
  std::size_t i = 0;
  for (auto _ : state) {
    const IkResult r = ik.solve(input[i++ & 1023], current);
    current = {r.wheels[0].angle_rad, r.wheels[1].angle_rad, r.wheels[2].angle_rad, r.wheels[3].angle_rad};
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_InverseKinematics);

void BM_InverseKinematicsRandom(benchmark::State& state) {
  const InverseKinematics ik(profile());
  const auto input = twists();
  WheelAngles current{};
  std::size_t i = 0;
  for (auto _ : state) {
    const IkResult r = ik.solve(input[i++ & 1023], current);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_InverseKinematicsRandom);

void BM_ForwardKinematics(benchmark::State& state) {
  const InverseKinematics ik(profile());
  const ForwardKinematics fk(profile().geometry);
  const auto input = twists();
  std::vector<WheelStates> measured;
  for (const Twist2& t : input) measured.push_back(ik.solve(t, {}).wheels);
  std::size_t i = 0;
  for (auto _ : state) {
    const FkResult r = fk.solve(measured[i++ & 1023]);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_ForwardKinematics);

void BM_PaperEds(benchmark::State& state) {
  const Geometry& g = profile().geometry;
  double d = 0.05;
  for (auto _ : state) {
    d = d > 0.5 ? 0.05 : d + 1e-3;
    benchmark::DoNotOptimize(paper_eds(g, 2.778, d, d));
  }
}
BENCHMARK(BM_PaperEds);

}  // namespace
