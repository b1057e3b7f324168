// The firmware emulator in simulated time: CONFIG handshake, wheels reaching
// their setpoints, steering within its rate and acceleration, the watchdog,
// STOP, validity, garbage. The emulator runs the firmware's own core.

#include "rowpilot/firmware/emulator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "rowpilot/link/wire_units.hpp"
#include "support/test_data.hpp"

namespace rowpilot::link {
namespace {

using firmware::EmulatorOptions;
using firmware::FirmwareEmulator;
using firmware::serve;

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

// An emulator that has accepted the profile's CONFIG (nothing moves before one).
FirmwareEmulator configured(const VehicleProfile& p, const EmulatorOptions& o = {}) {
  FirmwareEmulator e(p, o, 0);
  const auto w = wire(to_frame(to_wire_config(p, o.watchdog_ms), 60000));
  e.receive(w.data(), w.size(), 0);
  (void)e.take_output();
  return e;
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
  const Config c = to_wire_config(test::paper_prototype(), 300);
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
  FirmwareEmulator e = configured(p);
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
  // Braked from 3.5 m/s at 2 m/s^2 (1.75 s), then the last 2 counts per tick coast out.
  e.advance(t + 3500);
  for (double v : e.wheel_speed_counts_x16()) EXPECT_NEAR(v, 0.0, 1.0);
  // The last telemetry says so.
  Telemetry last;
  for (const Frame& f : frames_in(e.take_output())) parse(f, last);
  EXPECT_NE(last.faults & kFaultWatchdog, 0);
  EXPECT_EQ(last.speed_counts_x16[0], 0);
  EXPECT_EQ(last.last_seq, seq - 1);
}

// The firmware's step planning: from rest at the profile's acceleration
// (360 deg/s^2 = 24,000 steps/s^2), never over its rate (90 deg/s = 6,000
// steps/s), onto the target without overshoot.
TEST(Emulator, SteeringMovesWithinItsRateAndAcceleration) {
  const VehicleProfile p = test::paper_prototype();
  FirmwareEmulator e = configured(p);
  Setpoint s;
  s.angle_steps[0] = 4000;  // 60 degrees at 66.7 steps/deg
  const auto w = wire(to_frame(s, 0));
  e.receive(w.data(), w.size(), 0);
  std::vector<double> at;  // position at each ms
  for (std::uint32_t t = 1; t <= 1200; ++t) {
    if (t % 50 == 0) {
      const auto hb = wire(to_frame(Heartbeat{t}, 1));
      e.receive(hb.data(), hb.size(), t);
    }
    e.advance(t);
    at.push_back(e.steering_steps()[0]);
    EXPECT_LE(at.back(), 4000.0) << t;
  }
  EXPECT_NEAR(at[99], 0.5 * 24000.0 * 0.1 * 0.1, 15.0);  // accelerating at 100 ms
  double peak = 0.0;
  for (std::size_t k = 10; k < at.size(); ++k) peak = std::max(peak, (at[k] - at[k - 10]) / 0.01);
  EXPECT_LE(peak, 6000.0 * 1.02);
  EXPECT_GE(peak, 6000.0 * 0.9);  // and it does reach the rate
  EXPECT_EQ(at.back(), 4000.0);
}

// A slow wheel: the firmware's edge timing makes every TELEMETRY speed
// within 3 % of the setpoint, where the A edges counted per tick would be off
// by up to 17 % (0.1 m/s is 11.75 counts per tick, 5.9 A edges).
TEST(Emulator, SlowWheelsAreMeasuredByEdgeTiming) {
  const VehicleProfile p = test::paper_prototype();
  FirmwareEmulator e = configured(p);
  Setpoint s;
  for (auto& v : s.speed_counts_x16) v = 188;  // 11.75 counts per tick: 0.1 m/s
  std::uint16_t seq = 0;
  std::vector<Telemetry> tel;
  for (std::uint32_t t = 0; t < 3000; t += 20) {
    const auto w = wire(to_frame(s, seq++));
    e.receive(w.data(), w.size(), t);
    for (const Frame& f : frames_in(e.take_output())) {
      Telemetry m;
      if (t >= 2500 && parse(f, m)) tel.push_back(m);
    }
  }
  ASSERT_GE(tel.size(), 24u);
  for (const Telemetry& m : tel) {
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(m.speed_counts_x16[i], 188, 0.03 * 188) << "wheel " << i << " at " << m.time_ms;
  }
  for (double v : e.wheel_speed_counts_x16()) EXPECT_NEAR(v, 188.0, 0.03 * 188.0);
}

TEST(Emulator, StopAndValidityStopTheWheels) {
  FirmwareEmulator e = configured(test::paper_prototype());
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
  e.advance(3500);  // braking from 3.5 m/s at 2 m/s^2, then the last counts coast out
  for (double v : e.wheel_speed_counts_x16()) EXPECT_NEAR(v, 0.0, 1.0);
}

TEST(Emulator, GarbageIsReportedAndSurvived) {
  FirmwareEmulator e = configured(test::paper_prototype());
  std::vector<std::uint8_t> junk = {0x13, 0x37, 0x00, 0x04, 0x01, 0x01, 0x00};
  e.receive(junk.data(), junk.size(), 1);
  const auto out = frames_in(e.take_output());
  std::size_t errors = 0;
  for (const Frame& f : out) errors += f.type == FrameType::error;
  EXPECT_EQ(errors, 2u);
  EXPECT_EQ(e.decode_errors(), 2u);
  const auto w = wire(to_frame(case2_setpoint(), 5));
  e.receive(w.data(), w.size(), 2);
  EXPECT_EQ(e.frames_received(), 2u);  // the CONFIG and this SETPOINT
}

TEST(Emulator, NothingMovesBeforeConfig) {
  FirmwareEmulator e(test::paper_prototype(), {}, 0);
  const auto w = wire(to_frame(case2_setpoint(), 0));
  e.receive(w.data(), w.size(), 0);
  e.advance(500);
  for (double v : e.wheel_speed_counts_x16()) EXPECT_EQ(v, 0.0);
  for (double a : e.steering_steps()) EXPECT_EQ(a, 0.0);
  EXPECT_NE(e.faults() & kFaultConfig, 0);
}

// The E-stop cuts the drive: the wheels coast down on their own from the
// next tick, the steering stops where it is, and TELEMETRY says so.
TEST(Emulator, TheEStopCutsTheDriveAndHoldsTheSteering) {
  FirmwareEmulator e = configured(test::paper_prototype());
  Setpoint s = case2_setpoint();
  std::uint16_t seq = 0;
  std::uint32_t t = 0;
  for (; t < 150; t += 20) {
    const auto w = wire(to_frame(s, seq++));
    e.receive(w.data(), w.size(), t);
  }
  const std::array<double, 4> steering_at = e.steering_steps();
  ASSERT_LT(std::abs(steering_at[0]), 1288.0) << "the steering should still be moving";
  e.set_estop(true);
  for (; t < 1200; t += 20) {  // the host goes on sending: refused
    const auto w = wire(to_frame(s, seq++));
    e.receive(w.data(), w.size(), t);
  }
  EXPECT_NE(e.faults() & kFaultEStop, 0);
  // Held within one planning period of where the E-stop found it (a 10 ms tick at 6000 steps/s at most).
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(e.steering_steps()[i], steering_at[i], 60.0) << i;
  std::size_t nacks = 0;
  Telemetry last;
  for (const Frame& f : frames_in(e.take_output())) {
    Nack n;
    if (parse(f, n) && n.reason == NackReason::not_now) ++nacks;
    parse(f, last);
  }
  EXPECT_GT(nacks, 40u);
  EXPECT_NE(last.status & kStatusEStopInput, 0);
  e.advance(3000);
  for (double v : e.wheel_speed_counts_x16()) EXPECT_NEAR(v, 0.0, 2.0);
}

}  // namespace
}  // namespace rowpilot::link
