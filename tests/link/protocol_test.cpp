// Wire protocol v2: the test vectors of docs/protocol.md (computed by an
// independent implementation), round trips, and a decoder that survives
// garbage, truncation, bit flips and oversized input.

#include <gtest/gtest.h>

#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "rowpilot/link/protocol/messages.hpp"

namespace rowpilot::link::protocol {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes hex(const std::string& text) {
  Bytes out;
  std::istringstream in(text);
  for (std::string b; in >> b;) out.push_back(static_cast<std::uint8_t>(std::stoul(b, nullptr, 16)));
  return out;
}

Bytes wire_of(const Frame& f) {
  Bytes out(kMaxEncoded);
  const std::size_t n = encode(f, out.data(), out.size());
  out.resize(n);
  return out;
}

// Feeds bytes and collects every status that is not `incomplete`.
struct Fed {
  std::vector<DecodeStatus> statuses;
  std::vector<Frame> frames;
};
Fed feed(Decoder& d, const Bytes& bytes) {
  Fed out;
  for (std::uint8_t b : bytes) {
    const DecodeStatus s = d.feed(b);
    if (s == DecodeStatus::incomplete) continue;
    out.statuses.push_back(s);
    if (s == DecodeStatus::frame) out.frames.push_back(d.frame());
  }
  return out;
}

Setpoint example_setpoint() {
  Setpoint s;
  s.mode = WireMode::counter_phase;
  const std::int16_t steps[4] = {1288, 816, -1288, -816}, speeds[4] = {4230, 6606, 4230, 6606};
  for (int i = 0; i < 4; ++i) {
    s.angle_steps[i] = steps[i];
    s.speed_counts_x16[i] = speeds[i];
  }
  s.valid_ms = 100;
  return s;
}

TEST(Protocol, DocumentedTestVectors) {
  Telemetry t;
  const std::int16_t speeds[4] = {4226, 6601, 4229, 6610}, steps[4] = {1288, 816, -1288, -816};
  for (int i = 0; i < 4; ++i) {
    t.speed_counts_x16[i] = speeds[i];
    t.angle_steps[i] = steps[i];
  }
  t.last_seq = 1;
  t.time_ms = 123456;
  t.status = kStatusReceived;
  Telemetry estop;
  estop.faults = kFaultEStop | kFaultStopped;
  estop.status = kStatusReceived | kStatusEStopInput;
  estop.last_seq = 812;
  estop.time_ms = 60000;
  estop.stale_setpoints = 2;
  Config c;
  c.kp_q16 = 139;
  c.ki_q16 = 836;
  c.watchdog_ms = 200;
  c.steer_rate_steps_s = 6000;
  c.steer_accel_steps_s2 = 24000;
  for (int i = 0; i < 4; ++i) c.angle_min_steps[i] = -4000, c.angle_max_steps[i] = 4000;
  c.brake_decel_x16 = 38;
  const std::pair<Frame, const char*> vectors[] = {
      {to_frame(example_setpoint(), 1), "04 02 01 01 02 13 12 08 05 30 03 f8 fa d0 fc 86 10 ce 19 86 10 ce 19 64 03 fe 9b 00"},
      {to_frame(t, 1), "04 02 02 01 12 1b 82 10 c9 19 85 10 d2 19 08 05 30 03 f8 fa d0 fc 01 02 01 04 40 e2 01 02 01 01 03 5b bb 00"},
      {to_frame(estop, 900), "06 02 02 84 03 1b 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 07 40 01 2c 03 60 ea 01 03 03 02 03 e4 e5 00"},
      {to_frame(Heartbeat{1000}, 2), "04 02 03 02 04 04 e8 03 01 03 fc a7 00"},
      {to_frame(Stop{StopReason::end_of_plan}, 3), "04 02 04 03 05 01 01 9a b4 00"},
      {to_frame(c, 4),
       "04 02 05 04 03 2a 8b 03 44 03 01 03 64 c8 06 70 17 c0 5d 64 11 60 f0 60 f0 60 f0 60 f0 a0 0f a0 0f a0 0f a0 0f 01 01 01 01 01 01 "
       "01 02 26 01 03 92 2e 00"},
      {to_frame(Ack{FrameType::config, 4}, 5), "04 02 06 05 04 03 05 04 03 54 e0 00"},
      {to_frame(Nack{FrameType::config, 4, NackReason::out_of_range}, 6), "04 02 07 06 04 04 05 04 01 03 ab 51 00"},
      {to_frame(ErrorReport{ErrorCode::crc, 3}, 7), "04 02 08 07 02 03 02 03 03 fb 2b 00"},
  };
  for (const auto& [frame, expected] : vectors) {
    EXPECT_EQ(wire_of(frame), hex(expected)) << "type " << int(frame.type);
    Decoder d;
    const Fed fed = feed(d, hex(expected));
    ASSERT_EQ(fed.frames.size(), 1u);
    EXPECT_EQ(fed.frames[0].seq, frame.seq);
    EXPECT_EQ(Bytes(fed.frames[0].payload, fed.frames[0].payload + fed.frames[0].length),
              Bytes(frame.payload, frame.payload + frame.length));
  }
}

TEST(Protocol, EveryMessageRoundTrips) {
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> i16(-32768, 32767), u16(0, 65535);
  for (int n = 0; n < 2000; ++n) {
    Setpoint s;
    s.mode = static_cast<WireMode>(n % 6);
    for (int i = 0; i < 4; ++i) {
      s.angle_steps[i] = static_cast<std::int16_t>(i16(rng));
      s.speed_counts_x16[i] = static_cast<std::int16_t>(i16(rng));
    }
    s.valid_ms = static_cast<std::uint16_t>(u16(rng));
    const auto seq = static_cast<std::uint16_t>(u16(rng));
    Decoder d;
    const Fed fed = feed(d, wire_of(to_frame(s, seq)));
    ASSERT_EQ(fed.frames.size(), 1u);
    Setpoint back;
    ASSERT_TRUE(parse(fed.frames[0], back));
    EXPECT_EQ(fed.frames[0].seq, seq);
    EXPECT_EQ(back.mode, s.mode);
    EXPECT_EQ(back.valid_ms, s.valid_ms);
    for (int i = 0; i < 4; ++i) {
      ASSERT_EQ(back.angle_steps[i], s.angle_steps[i]);
      ASSERT_EQ(back.speed_counts_x16[i], s.speed_counts_x16[i]);
    }
    Telemetry t;
    t.faults = static_cast<std::uint16_t>(u16(rng));
    t.time_ms = static_cast<std::uint32_t>(u16(rng)) << 16 | static_cast<std::uint32_t>(u16(rng));
    t.angle_steps[2] = static_cast<std::int16_t>(i16(rng));
    Telemetry tb;
    Decoder d2;
    const Fed ft = feed(d2, wire_of(to_frame(t, seq)));
    ASSERT_TRUE(parse(ft.frames.at(0), tb));
    EXPECT_EQ(tb.faults, t.faults);
    EXPECT_EQ(tb.time_ms, t.time_ms);
    EXPECT_EQ(tb.angle_steps[2], t.angle_steps[2]);
  }
  // A frame of another type does not parse as this one.
  Setpoint wrong;
  EXPECT_FALSE(parse(to_frame(Heartbeat{5}, 0), wrong));
}

// CONFIG's documented ranges: one field out of range and the frame is refused.
TEST(Protocol, ConfigOutsideItsRangesIsRefused) {
  Config good;
  good.kp_q16 = 139, good.watchdog_ms = 200, good.steer_rate_steps_s = 6000, good.steer_accel_steps_s2 = 24000, good.brake_decel_x16 = 38;
  for (int i = 0; i < 4; ++i) good.angle_min_steps[i] = -4000, good.angle_max_steps[i] = 4000, good.home_offset_steps[i] = -1000;
  Config back;
  ASSERT_TRUE(parse(to_frame(good, 0), back));
  EXPECT_EQ(back.angle_max_steps[3], 4000);
  EXPECT_EQ(back.home_offset_steps[2], -1000);
  EXPECT_EQ(back.brake_decel_x16, 38);
  const auto refused = [&](auto change, const char* what) {
    Config c = good;
    change(c);
    Config out;
    out.kp_q16 = 7;
    EXPECT_FALSE(parse(to_frame(c, 0), out)) << what;
    EXPECT_EQ(out.kp_q16, 7) << what << ": a refused CONFIG leaves the output alone";
  };
  refused([](Config& c) { c.output_limit_pct = 0; }, "output limit 0");
  refused([](Config& c) { c.output_limit_pct = 101; }, "output limit over 100 %");
  refused([](Config& c) { c.watchdog_ms = 0; }, "watchdog 0");
  refused([](Config& c) { c.watchdog_ms = kMinWatchdogMs - 1; }, "watchdog under the minimum");
  refused([](Config& c) { c.watchdog_ms = kMaxWatchdogMs + 1; }, "watchdog over the maximum");
  refused([](Config& c) { c.steer_rate_steps_s = 0; }, "steering rate 0");
  refused([](Config& c) { c.steer_rate_steps_s = kMaxSteerRateStepsS + 1; }, "steering rate beyond the step ISR");
  refused([](Config& c) { c.steer_accel_steps_s2 = 0; }, "steering acceleration 0");
  refused([](Config& c) { c.control_tick_hz = 50; }, "another control tick");
  refused([](Config& c) { c.angle_min_steps[1] = 10; }, "a range that excludes straight ahead");
  refused([](Config& c) { c.angle_max_steps[2] = -1; }, "a range that excludes straight ahead");
  refused([](Config& c) { c.angle_min_steps[0] = c.angle_max_steps[0] = 0; }, "an empty range");
  refused([](Config& c) { c.brake_decel_x16 = 0; }, "no braking deceleration");
  refused([](Config& c) { c.flags = 0x80; }, "an undefined flag");
}

TEST(Protocol, CrcRejectsEverySingleAndDoubleBitError) {
  // Flip bits of the unframed bytes, re-frame with COBS (as a line error that
  // happens to keep the framing would look) and decode.
  const Frame f = to_frame(example_setpoint(), 42);
  std::uint8_t raw[kMaxFrame] = {};
  const Bytes wire = wire_of(f);
  const std::size_t m = cobs_decode(wire.data(), wire.size() - 1, raw, sizeof raw);
  ASSERT_EQ(m, kHeaderSize + f.length + kCrcSize);
  const auto decodes = [&](const std::uint8_t* bytes) {
    Bytes w(kMaxEncoded);
    const std::size_t n = cobs_encode(bytes, m, w.data(), w.size() - 1);
    w.resize(n);
    w.push_back(0);
    Decoder d;
    return !feed(d, w).frames.empty();
  };
  ASSERT_TRUE(decodes(raw));
  const std::size_t bits = m * 8;
  std::size_t tried = 0;
  for (std::size_t a = 0; a < bits; ++a) {
    std::uint8_t one[kMaxFrame];
    std::copy(raw, raw + m, one);
    one[a / 8] ^= static_cast<std::uint8_t>(1u << (a % 8));
    ASSERT_FALSE(decodes(one)) << "bit " << a;
    for (std::size_t b = a + 1; b < bits; ++b) {
      std::uint8_t two[kMaxFrame];
      std::copy(one, one + m, two);
      two[b / 8] ^= static_cast<std::uint8_t>(1u << (b % 8));
      ASSERT_FALSE(decodes(two)) << "bits " << a << ", " << b;
      ++tried;
    }
  }
  EXPECT_EQ(tried, bits * (bits - 1) / 2);
}

TEST(Protocol, DecoderSurvivesGarbageTruncationAndOversizedInput) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> byte(0, 255), len(0, 300);
  const Bytes good = wire_of(to_frame(example_setpoint(), 9));
  Decoder d;
  std::size_t recovered = 0;
  for (int n = 0; n < 3000; ++n) {
    Bytes stream;
    const int g = len(rng);
    for (int i = 0; i < g; ++i) stream.push_back(static_cast<std::uint8_t>(byte(rng)));
    switch (n % 4) {
      case 0:
        break;  // pure garbage
      case 1:
        stream.insert(stream.end(), good.begin(), good.begin() + 10);
        break;  // truncated frame
      case 2:
        stream.insert(stream.end(), 400, 0x55);
        break;  // oversized block
      case 3:
        stream.push_back(0x00);
        break;  // a stray delimiter
    }
    // The next good frame after a delimiter is always decoded.
    stream.push_back(0x00);
    stream.insert(stream.end(), good.begin(), good.end());
    const Fed fed = feed(d, stream);
    ASSERT_FALSE(fed.frames.empty()) << "iteration " << n;
    EXPECT_EQ(fed.frames.back().seq, 9);
    recovered += fed.frames.size();
  }
  EXPECT_GE(recovered, 3000u);
  Decoder big;
  Bytes flood(1000, 0x42);
  flood.push_back(0);
  EXPECT_EQ(feed(big, flood).statuses.back(), DecodeStatus::oversized);
}

TEST(Protocol, HeaderFieldsAreChecked) {
  const Frame f = to_frame(Stop{StopReason::user}, 1);
  std::uint8_t raw[kMaxFrame] = {};
  const Bytes wire = wire_of(f);
  const std::size_t m = cobs_decode(wire.data(), wire.size() - 1, raw, sizeof raw);
  const auto status_of = [&](std::uint8_t* bytes, std::size_t n) {
    put_u16(bytes + n - 2, crc16(bytes, n - 2));  // a valid CRC, so the header check must catch it
    Bytes w(kMaxEncoded);
    w.resize(cobs_encode(bytes, n, w.data(), w.size() - 1));
    w.push_back(0);
    Decoder d;
    return feed(d, w).statuses.back();
  };
  std::uint8_t v[kMaxFrame];
  std::copy(raw, raw + m, v);
  v[0] = 1;  // a version 1 frame
  EXPECT_EQ(status_of(v, m), DecodeStatus::bad_version);
  std::copy(raw, raw + m, v);
  v[1] = 0x7F;
  EXPECT_EQ(status_of(v, m), DecodeStatus::unknown_type);
  std::copy(raw, raw + m, v);
  v[4] = 200;  // a length field far beyond the frame
  EXPECT_EQ(status_of(v, m), DecodeStatus::bad_length);
  Decoder d;
  EXPECT_EQ(feed(d, Bytes{0x00}).statuses.back(), DecodeStatus::empty);
  EXPECT_EQ(feed(d, Bytes{0x01, 0x00}).statuses.back(), DecodeStatus::bad_cobs);        // a block that decodes to nothing
  EXPECT_EQ(feed(d, Bytes{0x05, 0x01, 0x00}).statuses.back(), DecodeStatus::bad_cobs);  // code runs past the end
}

TEST(Protocol, LinkBudgetAt115200Baud) {
  // 8N1: 10 bits a byte, 11,520 bytes/s.
  const double bytes_per_s = 115200.0 / 10.0;
  const std::size_t setpoint = wire_of(to_frame(example_setpoint(), 0)).size();
  const std::size_t telemetry = wire_of(to_frame(Telemetry{}, 0)).size();
  EXPECT_EQ(setpoint, 28u);
  EXPECT_EQ(telemetry, 36u);
  EXPECT_EQ(wire_of(to_frame(Config{}, 0)).size(), kMaxEncoded);  // the largest frame: 50 bytes and the delimiter
  const double share = 50.0 * static_cast<double>(setpoint + telemetry) / bytes_per_s;
  EXPECT_LT(share, 0.30);  // 50 Hz each way: 27.8 % of the link
}

TEST(Cobs, RoundTripsAndNeverEmitsZero) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> byte(0, 255), len(0, 600);
  for (int n = 0; n < 2000; ++n) {
    Bytes in(static_cast<std::size_t>(len(rng)));
    for (auto& b : in) b = static_cast<std::uint8_t>(n % 3 == 0 ? (byte(rng) < 40 ? 0 : byte(rng)) : byte(rng));
    Bytes enc(in.size() + in.size() / 254 + 2);
    const std::size_t e = cobs_encode(in.data(), in.size(), enc.data(), enc.size());
    ASSERT_GT(e, 0u);
    for (std::size_t i = 0; i < e; ++i) ASSERT_NE(enc[i], 0);
    Bytes dec(in.size() + 1);
    const std::size_t d = cobs_decode(enc.data(), e, dec.data(), dec.size());
    ASSERT_EQ(d, in.size());
    ASSERT_TRUE(std::equal(in.begin(), in.end(), dec.begin()));
  }
  std::uint8_t small[3];
  const std::uint8_t data[5] = {1, 2, 3, 4, 5};
  EXPECT_EQ(cobs_encode(data, 5, small, sizeof small), 0u);  // does not fit: refused, nothing overrun
}

}  // namespace
}  // namespace rowpilot::link::protocol
