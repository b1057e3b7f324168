#pragma once
// A closed-loop stream in simulated time, as the streamer runs one: CONFIG,
// then a SETPOINT from the source every 20 ms to the firmware emulator,
// whose TELEMETRY goes back to the source.

#include <cstdint>
#include <functional>

#include "rowpilot/firmware/emulator.hpp"
#include "rowpilot/link/wire_units.hpp"
#include "rowpilot/pipeline/live_tracking.hpp"

namespace rowpilot::pipeline::test_stream {

// Streams `source` to `fw` at 50 Hz until the source finishes or `limit_s`
// (a stop of any kind); `after` runs after each period with the time.
inline LiveTrackingSummary drive(TrackingSource& source, firmware::FirmwareEmulator& fw, const VehicleProfile& p, double limit_s,
                                 const std::function<void(std::uint32_t)>& after = {}) {
  using namespace link::protocol;
  Decoder decoder;
  std::uint16_t seq = 0;
  const auto send = [&](const Frame& f, std::uint32_t t_ms) {
    std::uint8_t w[kMaxEncoded];
    fw.receive(w, encode(f, w, sizeof w), t_ms);
  };
  const auto deliver = [&] {
    for (std::uint8_t b : fw.take_output()) {
      if (decoder.feed(b) == DecodeStatus::frame) source.on_frame(0.0, link::Direction::firmware_to_host, decoder.frame(), 0.0);
    }
  };
  send(to_frame(link::to_wire_config(p, 200), seq++), 0);
  deliver();
  for (std::uint32_t t_ms = 20; t_ms < limit_s * 1000.0; t_ms += 20) {
    const link::SourceStep step = source.next(t_ms / 1000.0);
    if (step.kind == link::SourceStep::Kind::finished) break;
    Setpoint sp = step.setpoint;
    sp.valid_ms = 100;
    send(to_frame(sp, seq++), t_ms);
    fw.advance(t_ms + 20);
    deliver();
    if (after) after(t_ms + 20);
  }
  return source.summary();
}

}  // namespace rowpilot::pipeline::test_stream
