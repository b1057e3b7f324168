// Inverse and forward kinematics per call. Target: inverse under 100 ns on one
// core of the 2-core CI machine.

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/paper_eds.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"

namespace {

using namespace rowpilot;

const VehicleProfile& profile() {
  static const VehicleProfile p = load_vehicle_profile(ROWPILOT_SOURCE_DIR "/examples/vehicles/paper_prototype.yaml");
  return p;
}

// A ring of varied, mostly feasible twists so the branch predictor sees real work.
std::vector<Twist2> twists() {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> v(0.2, 2.5), vy(-0.5, 0.5), w(-1.5, 1.5);
  std::vector<Twist2> out(1024);
  for (Twist2& t : out) t = {v(rng), vy(rng), w(rng)};
  return out;
}

void BM_InverseKinematics(benchmark::State& state) {
  const InverseKinematics ik(profile());
  const auto input = twists();
  WheelAngles current{};
  std::size_t i = 0;
  for (auto _ : state) {
    const IkResult r = ik.solve(input[i++ & 1023], current);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_InverseKinematics);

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
