// The firmware emulator in simulated time: CONFIG handshake, wheels reaching
// their setpoints, steering at its rate, the watchdog, STOP, validity, garbage.

#include "rowpilot/link/emulator.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "support/test_data.hpp"

namespace rowpilot::link {
namespace {

using namespace protocol;

std::vector<std::uint8_t> wire(const Frame& f) {
  std::vector<std::uint8_t> w(kMaxEncoded);
  w.resize(encode(f, w.data(), w.size()));
  return w;
}

std::vector<Frame> frames_in(const std::vector<std::uint8_t>& bytes) {
  Decoder d;
  std::vector<Frame> out;
  for (std::uint8_t b : bytes) {
    if (d.feed(b) == DecodeStatus::frame) out.push_back(d.frame());
  }
  return out;
}

Setpoint case2_setpoint(std::uint16_t valid_ms = 0) {
  Setpoint s;
  const std::int16_t steps[4] = {1288, 816, -1288, -816}, speeds[4] = {4230, 6606, 4230, 6606};
  for (int i = 0; i < 4; ++i) {
    s.angle_steps[i] = steps[i];
    s.speed_counts_x16[i] = speeds[i];
  }
  s.valid_ms = valid_ms;
  return s;
}

TEST(Emulator, ConfigIsAnsweredAndApplied) {
  FirmwareEmulator e(test::paper_prototype(), {}, 0);
  Config c;
  c.watchdog_ms = 300;
  auto w = wire(to_frame(c, 11));
  e.receive(w.data(), w.size(), 5);
  auto out = frames_in(e.take_output());
  bool acked = false, booted = false;
  for (const Frame& f : out) {
    Ack a;
    if (parse(f, a)) acked = a.type == FrameType::config && a.seq == 11;
    booted = booted || f.type == FrameType::heartbeat;
  }
  EXPECT_TRUE(acked);
  EXPECT_TRUE(booted);  // the firmware says it is up before anything else
  EXPECT_EQ(e.watchdog_ms(), 300);
  EXPECT_EQ(e.faults() & kFaultConfig, 0);
  Frame bad = to_frame(c, 12);
  bad.payload[6] = 150;  // limit over 100 %
  w = wire(bad);
  e.receive(w.data(), w.size(), 6);
  Nack n;
  ASSERT_TRUE(parse(frames_in(e.take_output()).back(), n));
  EXPECT_EQ(n.seq, 12);
}

TEST(Emulator, WheelsReachTheirSetpointsAndTheWatchdogStopsThem) {
  const VehicleProfile p = test::paper_prototype();
  FirmwareEmulator e(p, {}, 0);
  const Setpoint s = case2_setpoint();
  std::uint32_t t = 0;
  std::uint16_t seq = 0;
  std::size_t telemetry = 0;
  for (; t < 2000; t += 20) {  // 50 Hz for 2 s
    const auto w = wire(to_frame(s, seq++));
    e.receive(w.data(), w.size(), t);
    for (const Frame& f : frames_in(e.take_output())) telemetry += f.type == FrameType::telemetry;
  }
  EXPECT_NEAR(static_cast<double>(telemetry), 100.0, 2.0);  // 50 Hz telemetry
  for (std::size_t i = 0; i < 4; ++i) {
    // Within 5 % of the setpoint in steady state (the paper's criterion).
    EXPECT_NEAR(e.wheel_speed_counts_x16()[i], s.speed_counts_x16[i], 0.05 * s.speed_counts_x16[i]) << i;
    EXPECT_NEAR(e.steering_steps()[i], s.angle_steps[i], 0.5) << i;
  }
  EXPECT_EQ(e.faults() & kFaultWatchdog, 0);
  // Streaming stops: after the 200 ms watchdog the motors are commanded to zero.
  e.advance(t + 150);
  EXPECT_EQ(e.faults() & kFaultWatchdog, 0);
  e.advance(t + 260);
  EXPECT_NE(e.faults() & kFaultWatchdog, 0);
  e.advance(t + 2000);
  for (double v : e.wheel_speed_counts_x16()) EXPECT_NEAR(v, 0.0, 1.0);
  // The last telemetry says so.
  Telemetry last;
  for (const Frame& f : frames_in(e.take_output())) parse(f, last);
  EXPECT_NE(last.faults & kFaultWatchdog, 0);
  EXPECT_EQ(last.speed_counts_x16[0], 0);
  EXPECT_EQ(last.last_seq, seq - 1);
}

TEST(Emulator, SteeringMovesAtItsRate) {
  const VehicleProfile p = test::paper_prototype();
  FirmwareEmulator e(p, {}, 0);
  Setpoint s;
  s.angle_steps[0] = 4000;  // 60 degrees at 66.7 steps/deg; 90 deg/s = 6000 steps/s
  const auto w = wire(to_frame(s, 0));
  e.receive(w.data(), w.size(), 0);
  e.advance(100);
  EXPECT_NEAR(e.steering_steps()[0], 600.0, 1.0);
  for (std::uint32_t t = 100; t <= 1000; t += 50) {
    const auto hb = wire(to_frame(Heartbeat{t}, 1));
    e.receive(hb.data(), hb.size(), t);
  }
  EXPECT_NEAR(e.steering_steps()[0], 4000.0, 1e-9);
}

TEST(Emulator, StopAndValidityStopTheWheels) {
  FirmwareEmulator e(test::paper_prototype(), {}, 0);
  auto w = wire(to_frame(case2_setpoint(100), 0));
  e.receive(w.data(), w.size(), 0);
  e.advance(50);
  EXPECT_EQ(e.faults() & kFaultExpired, 0);
  e.advance(120);
  EXPECT_NE(e.faults() & kFaultExpired, 0);
  w = wire(to_frame(case2_setpoint(), 1));
  e.receive(w.data(), w.size(), 130);
  EXPECT_EQ(e.faults() & kFaultExpired, 0);
  w = wire(to_frame(Stop{StopReason::user}, 2));
  e.receive(w.data(), w.size(), 140);
  EXPECT_NE(e.faults() & kFaultStopped, 0);
  e.advance(1500);
  for (double v : e.wheel_speed_counts_x16()) EXPECT_NEAR(v, 0.0, 1.0);
}

TEST(Emulator, GarbageIsReportedAndSurvived) {
  FirmwareEmulator e(test::paper_prototype(), {}, 0);
  std::vector<std::uint8_t> junk = {0x13, 0x37, 0x00, 0x04, 0x01, 0x01, 0x00};
  e.receive(junk.data(), junk.size(), 1);
  const auto out = frames_in(e.take_output());
  std::size_t errors = 0;
  for (const Frame& f : out) errors += f.type == FrameType::error;
  EXPECT_EQ(errors, 2u);
  EXPECT_EQ(e.decode_errors(), 2u);
  const auto w = wire(to_frame(case2_setpoint(), 5));
  e.receive(w.data(), w.size(), 2);
  EXPECT_EQ(e.frames_received(), 1u);
}

}  // namespace
}  // namespace rowpilot::link
