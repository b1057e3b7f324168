// Host-to-firmware latency over a pseudo-terminal: a CONFIG goes from the
// host's SerialPort to the emulator, which answers ACK at once; the time to the
// ACK is one round trip (host write, pty, emulator poll and decode, encode,
// pty, host read and decode). Half of it is the one-way latency a SETPOINT sees
// before the firmware acts on it, bounded above by the emulator's 1 ms poll.

#include <benchmark/benchmark.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "rowpilot/firmware/emulator.hpp"
#include "rowpilot/link/serial_port.hpp"
#include "rowpilot/link/wire_units.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"

namespace {

using namespace rowpilot::link;
using rowpilot::firmware::EmulatorOptions;
using rowpilot::firmware::FirmwareEmulator;
using rowpilot::firmware::serve;
using namespace rowpilot::link::protocol;

void BM_PtyConfigRoundTrip(benchmark::State& state) {
  const rowpilot::VehicleProfile p =
      rowpilot::load_vehicle_profile(std::string(ROWPILOT_SOURCE_DIR) + "/examples/vehicles/paper_prototype.yaml");
  PseudoTerminal pty = PseudoTerminal::open();
  EmulatorOptions eo;
  eo.telemetry_hz = 50.0;  // telemetry keeps flowing, as on the robot
  FirmwareEmulator emulator(p, eo, 0);
  std::atomic<bool> stop{false};
  std::thread fw([&] { serve(emulator, pty, std::chrono::steady_clock::now(), stop); });
  SerialPort port = SerialPort::open(pty.slave_path());
  const Config config = to_wire_config(p, 200);
  Decoder decoder;
  std::uint8_t wire[kMaxEncoded], buffer[256];
  std::uint16_t seq = 0;
  for (auto _ : state) {
    const std::size_t n = encode(to_frame(config, ++seq), wire, sizeof wire);
    port.write(wire, n);
    bool acked = false;
    while (!acked) {
      const std::size_t got = port.read(buffer, sizeof buffer, 100);
      if (got == 0) {
        state.SkipWithError("no ACK within 100 ms");
        break;
      }
      for (std::size_t i = 0; i < got; ++i) {
        Ack a;
        if (decoder.feed(buffer[i]) == DecodeStatus::frame && parse(decoder.frame(), a) && a.seq == seq) acked = true;
      }
    }
    if (!acked) break;
  }
  stop = true;
  fw.join();
}
BENCHMARK(BM_PtyConfigRoundTrip)->UseRealTime()->Unit(benchmark::kMicrosecond);

}  // namespace
