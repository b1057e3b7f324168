// libFuzzer target for the wire-protocol decoder (built with clang by
// scripts/test.sh and run for a bounded time): arbitrary bytes never crash the
// decoder or read out of bounds (ASan, UBSan), and every frame it accepts
// parses as its type or is refused cleanly, and survives re-encoding.

#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "rowpilot/link/protocol/messages.hpp"

using namespace rowpilot::link::protocol;

namespace {

template <typename Message>
void check(const Frame& f) {
  Message m;
  if (!parse(f, m)) return;
  std::uint8_t wire[kMaxEncoded];
  const std::size_t n = encode(to_frame(m, f.seq), wire, sizeof wire);
  if (n == 0) std::abort();
  Decoder d;
  DecodeStatus last = DecodeStatus::incomplete;
  for (std::size_t i = 0; i < n; ++i) last = d.feed(wire[i]);
  if (last != DecodeStatus::frame || d.frame().type != f.type || d.frame().seq != f.seq) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Decoder d;
  for (std::size_t i = 0; i < size; ++i) {
    if (d.feed(data[i]) != DecodeStatus::frame) continue;
    const Frame& f = d.frame();
    switch (f.type) {
      case FrameType::setpoint:
        check<Setpoint>(f);
        break;
      case FrameType::telemetry:
        check<Telemetry>(f);
        break;
      case FrameType::heartbeat:
        check<Heartbeat>(f);
        break;
      case FrameType::stop:
        check<Stop>(f);
        break;
      case FrameType::config:
        check<Config>(f);
        break;
      case FrameType::ack:
        check<Ack>(f);
        break;
      case FrameType::nack:
        check<Nack>(f);
        break;
      case FrameType::error:
        check<ErrorReport>(f);
        break;
    }
  }
  // COBS alone, with a small output buffer: never writes past it.
  std::uint8_t out[64];
  (void)cobs_decode(data, size, out, sizeof out);
  (void)cobs_encode(data, size, out, sizeof out);
  return 0;
}
