// The firmware's edge budget, in the loop: the real rowpilot_mega.elf on
// simavr with all four wheels at one speed (and, in the /1 variants, all four
// steering axes sweeping ±30° at their full rate, so that the step ISR runs
// too). The question is whether the firmware keeps up: the counters are the
// firmware's measured speed over the true one (1.00 when no edge is lost),
// TELEMETRY per second (50 when the main loop keeps its schedule) and the
// SETPOINTs it did not acknowledge in TELEMETRY's last_seq. Wall time is
// simavr's, not the AVR's.

#include <benchmark/benchmark.h>

#include <cmath>

#include "rowpilot/firmware_sim/avr_board.hpp"
#include "rowpilot/firmware_sim/frame_host.hpp"
#include "rowpilot/link/wire_units.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"

namespace {

using namespace rowpilot;
using namespace rowpilot::link::protocol;

void BM_EdgeBudget(benchmark::State& state) {
  const double v = static_cast<double>(state.range(0)) / 1000.0;
  const bool steering = state.range(1) != 0;
  const VehicleProfile p = load_vehicle_profile(ROWPILOT_SOURCE_DIR "/examples/vehicles/paper_prototype.yaml");
  const FirmwareUnits units(p);
  double ratio = 0.0, telemetry_per_s = 0.0, unacknowledged = 0.0;
  for (auto _ : state) {
    firmware_sim::AvrBoard board(ROWPILOT_FIRMWARE_ELF, p);
    firmware_sim::FrameHost host(board);
    host.run(0.05);
    host.send(link::to_wire_config(p, 200));
    host.run(0.05);
    // 1 s to reach the speed, then 1 s measured; SETPOINTs at 50 Hz.
    std::size_t from = 0;
    double measured = 0.0, truth = 0.0;
    int samples = 0;
    for (int k = 0; k < 100; ++k) {
      WheelStates w{};
      for (auto& x : w) {
        x.speed_mps = v;
        x.angle_rad = steering ? ((k / 25) % 2 == 0 ? 0.52 : -0.52) : 0.0;
      }
      host.send(*link::to_wire_setpoint(SteeringMode::crab, w, units, 100));
      if (k == 50) from = host.received().size();
      host.run(0.02);
      if (k >= 50) {
        for (int i = 0; i < 4; ++i) truth += board.wheel_speed_mps(i);
        ++samples;
      }
    }
    const auto tel = host.all_since<Telemetry>(from);
    for (const Telemetry& t : tel) {
      const WheelStates m = link::wheels_of(t, units);
      for (const auto& x : m) measured += x.speed_mps;
    }
    ratio = (measured / static_cast<double>(tel.size())) / (truth / samples);
    telemetry_per_s = static_cast<double>(tel.size());
    const auto last = host.last<Telemetry>();
    unacknowledged = last ? static_cast<double>(static_cast<std::uint16_t>(host.next_seq() - 1 - last->last_seq)) : -1.0;
  }
  state.counters["measured_over_true"] = ratio;
  state.counters["telemetry_per_s"] = telemetry_per_s;
  state.counters["unacknowledged"] = unacknowledged;
}
// 1.0 m/s to the drive's 5.0 m/s limit (the robot's fastest mode runs its wheels at 3.5).
BENCHMARK(BM_EdgeBudget)
    ->ArgsProduct({{1000, 3500, 4000, 4500, 5000}, {0, 1}})
    ->ArgNames({"mm_per_s", "steering"})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
