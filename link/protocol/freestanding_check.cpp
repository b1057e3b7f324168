// Compiled with -ffreestanding -fno-exceptions -fno-rtti: if the protocol
// headers needed more than <cstdint>/<cstddef>, this would not build.
#include "rowpilot/link/protocol/messages.hpp"

namespace {

// A compile-time round trip: the whole encoder and decoder are constexpr.
constexpr bool round_trip() {
  using namespace rowpilot::link::protocol;
  Setpoint s;
  s.angle_steps[0] = -1288;
  s.speed_counts_x16[3] = 6606;
  s.valid_ms = 100;
  std::uint8_t wire[kMaxEncoded] = {};
  const std::size_t n = encode(to_frame(s, 7), wire, sizeof wire);
  Decoder d;
  DecodeStatus last = DecodeStatus::incomplete;
  for (std::size_t i = 0; i < n; ++i) last = d.feed(wire[i]);
  Setpoint back;
  return last == DecodeStatus::frame && parse(d.frame(), back) && back.angle_steps[0] == -1288 && back.speed_counts_x16[3] == 6606 &&
         d.frame().seq == 7;
}
static_assert(round_trip());
constexpr std::uint8_t kCheck[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
static_assert(rowpilot::link::protocol::crc16(kCheck, sizeof kCheck) == 0x29B1);  // the CRC's published check value

}  // namespace
