// The firmware's hardware-independent core, compiled for the host: frames,
// watchdog, CONFIG, telemetry, the PID on a motor model, step generation.

#include "firmware_core.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace rowpilot::firmware {
namespace {

using namespace link::protocol;

void feed(Core& c, const Frame& f, uint32_t now) {
  uint8_t w[kMaxEncoded];
  const std::size_t n = encode(f, w, sizeof w);
  for (std::size_t i = 0; i < n; ++i) c.receive(w[i], now);
}

std::vector<Frame> drain(Core& c) {
  std::vector<Frame> out;
  Decoder d;
  uint8_t b;
  while (c.take_output(b)) {
    if (d.feed(b) == DecodeStatus::frame) out.push_back(d.frame());
  }
  return out;
}

Setpoint cruise(int16_t speed_x16, int16_t steps, uint16_t valid_ms = 0) {
  Setpoint s;
  for (int i = 0; i < 4; ++i) s.speed_counts_x16[i] = speed_x16, s.angle_steps[i] = steps;
  s.valid_ms = valid_ms;
  return s;
}

TEST(FirmwareCore, ASetpointDrivesTheLoopsAndTheWatchdogStopsThem) {
  Core c;
  c.poll(0);
  EXPECT_TRUE(c.stopped());  // no setpoint yet: held by the watchdog
  feed(c, to_frame(cruise(4000, 500), 1), 10);
  EXPECT_FALSE(c.stopped());
  EXPECT_EQ(c.speed_setpoint_x16(0), 4000);
  EXPECT_EQ(c.steer_target(2), 500);
  c.poll(100);
  EXPECT_FALSE(c.stopped());
  c.poll(211);  // 201 ms of silence
  EXPECT_TRUE(c.stopped());
  EXPECT_NE(c.faults() & kFaultWatchdog, 0);
  EXPECT_EQ(c.speed_setpoint_x16(0), 0);
  const int16_t counts[4] = {100, 100, 100, 100};
  c.control_tick(counts);
  EXPECT_EQ(c.duty(0), 0.0f);
}

TEST(FirmwareCore, ValidityStopAndConfigAreHandled) {
  Core c;
  feed(c, to_frame(cruise(1000, 0, 50), 1), 0);
  c.poll(40);
  EXPECT_FALSE(c.stopped());
  c.poll(51);
  EXPECT_NE(c.faults() & kFaultExpired, 0);
  feed(c, to_frame(cruise(1000, 0), 2), 60);
  feed(c, to_frame(Stop{StopReason::user}, 3), 61);
  EXPECT_NE(c.faults() & kFaultStopped, 0);
  Config cfg;
  cfg.kp_q16 = 139;
  cfg.ki_q16 = 836;
  cfg.output_limit_pct = 80;
  cfg.watchdog_ms = 300;
  (void)drain(c);
  feed(c, to_frame(cfg, 4), 70);
  EXPECT_EQ(c.watchdog_ms(), 300);
  EXPECT_EQ(c.faults() & kFaultConfig, 0);
  std::vector<Frame> out = drain(c);
  ASSERT_FALSE(out.empty());
  Ack a;
  EXPECT_TRUE(parse(out.back(), a));
  EXPECT_EQ(a.seq, 4);
  cfg.output_limit_pct = 150;  // out of range
  feed(c, to_frame(cfg, 5), 80);
  out = drain(c);
  Nack n;
  ASSERT_FALSE(out.empty());
  EXPECT_TRUE(parse(out.back(), n));
}

TEST(FirmwareCore, GarbageIsAnsweredWithErrorAndTheNextFrameWorks) {
  Core c;
  for (const uint8_t b : {uint8_t{0x13}, uint8_t{0x37}, uint8_t{0x42}, uint8_t{0x00}}) c.receive(b, 0);
  const std::vector<Frame> out = drain(c);
  ASSERT_FALSE(out.empty());
  ErrorReport e;
  EXPECT_TRUE(parse(out.back(), e));
  feed(c, to_frame(cruise(800, 10), 9), 1);
  EXPECT_EQ(c.speed_setpoint_x16(1), 800);
}

TEST(FirmwareCore, TelemetryAndHeartbeatArePeriodic) {
  Core c;
  int telemetry = 0, heartbeat = 0;
  for (uint32_t t = 0; t <= 1000; ++t) {
    c.poll(t);
    for (const Frame& f : drain(c)) {
      telemetry += f.type == FrameType::telemetry;
      heartbeat += f.type == FrameType::heartbeat;
    }
  }
  EXPECT_EQ(telemetry, 51);  // every 20 ms from 0 to 1000
  EXPECT_EQ(heartbeat, 2);   // at 0 and at 1000
}

// The PID at 100 Hz against a first-order motor (tau 0.15 s, full duty =
// 5 m/s = 587.6 counts per tick), measured in whole counts per tick.
TEST(FirmwareCore, ThePidBringsAWheelToItsSetpointWithinTwoPercent) {
  Core c;
  feed(c, to_frame(cruise(static_cast<int16_t>(326.5 * 16), 0), 1), 0);
  double speed = 0.0, turned = 0.0, last_counts = 0.0;
  for (int tick = 0; tick < 300; ++tick) {
    c.poll(static_cast<uint32_t>(tick * 10));
    if (tick % 10 == 0) feed(c, to_frame(Heartbeat{0}, static_cast<uint16_t>(2 + tick)), static_cast<uint32_t>(tick * 10));
    const double counts_now = std::floor(turned);
    const int16_t measured = static_cast<int16_t>(counts_now - last_counts);
    last_counts = counts_now;
    const int16_t counts[4] = {measured, measured, measured, measured};
    c.control_tick(counts);
    for (int k = 0; k < 10; ++k) {  // 1 ms motor steps
      speed += (static_cast<double>(c.duty(0)) * 587.6 - speed) * (1.0 - std::exp(-0.001 / 0.15));
      turned += speed * 0.1;  // counts per tick at 100 Hz = counts per 10 ms
    }
  }
  EXPECT_NEAR(speed, 326.5, 0.02 * 326.5);
  EXPECT_LE(std::abs(c.duty(0)), 1.0f);
}

// The planner at 1 kHz and a 10 kHz pulse ISR (a phase accumulator), as on the Mega.
struct Axis {
  StepPlanner planner;
  int32_t position = 0, acc = 0, inc = 0;
  int run(int32_t target, float rate, float accel, float& peak_v, float& peak_a) {
    planner.set_target(target);
    int steps = 0;
    float last_v = 0.0f;
    for (int ms = 0; ms < 20000 && !(position == target && planner.velocity() == 0.0f); ++ms) {
      const float v = planner.plan(position, 1e-3f, rate, accel);
      peak_v = std::max(peak_v, std::abs(v));
      // Above the start-stop speed (500 steps/s) the acceleration limit holds.
      if (std::abs(v) > 500.0f && std::abs(last_v) > 500.0f) peak_a = std::max(peak_a, std::abs(v - last_v) / 1e-3f);
      last_v = v;
      inc = phase_increment(v, 10000.0f);
      for (int k = 0; k < 10; ++k) {
        if (position == target) break;
        acc += inc;
        if (acc >= 65536) acc -= 65536, ++position, ++steps;
        if (acc <= -65536) acc += 65536, --position, ++steps;
      }
    }
    return steps;
  }
};

TEST(FirmwareCore, StepPlanningReachesTheTargetWithinRateAndAcceleration) {
  Axis a;
  float peak_v = 0.0f, peak_a = 0.0f;
  EXPECT_EQ(a.run(3000, 6000.0f, 24000.0f, peak_v, peak_a), 3000);
  EXPECT_EQ(a.position, 3000);
  EXPECT_LE(peak_v, 6000.0f * 1.001f);
  EXPECT_LE(peak_a, 24000.0f * 1.001f);
  a.run(-200, 6000.0f, 24000.0f, peak_v, peak_a);
  EXPECT_EQ(a.position, -200);
}

}  // namespace
}  // namespace rowpilot::firmware
