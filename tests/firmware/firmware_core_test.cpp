// The firmware's hardware-independent core, compiled for the host: frames,
// watchdog, CONFIG, telemetry, the PID on a motor model, speed from edge
// timing, step generation.

#include "firmware_core.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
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

// A CONFIG like the prototype's (docs/protocol.md's vector) with a wider
// steering range, so that the tests' angles fit.
Config test_config() {
  Config c;
  c.kp_q16 = 139;
  c.ki_q16 = 836;
  c.output_limit_pct = 100;
  c.watchdog_ms = 200;
  c.steer_rate_steps_s = 6000;
  c.steer_accel_steps_s2 = 24000;
  for (int i = 0; i < 4; ++i) c.angle_min_steps[i] = -8000, c.angle_max_steps[i] = 8000;
  c.brake_decel_x16 = 38;
  return c;
}

// Nothing moves before a CONFIG: most tests start with one.
void configure(Core& c, uint32_t now = 0, const Config& cfg = test_config()) {
  feed(c, to_frame(cfg, 60000), now);
  (void)drain(c);
}

Setpoint cruise(int16_t speed_x16, int16_t steps, uint16_t valid_ms = 0) {
  Setpoint s;
  for (int i = 0; i < 4; ++i) s.speed_counts_x16[i] = speed_x16, s.angle_steps[i] = steps;
  s.valid_ms = valid_ms;
  return s;
}

TEST(FirmwareCore, ASetpointDrivesTheLoopsAndTheWatchdogStopsThem) {
  Core c;
  configure(c);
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
  // Wheels still turning brake against their motion, never drive on.
  const float counts[4] = {100, 100, 100, 100};
  c.control_tick(counts);
  EXPECT_LT(c.duty(0), 0.0f);
}

TEST(FirmwareCore, ValidityStopAndConfigAreHandled) {
  Core c;
  configure(c);
  feed(c, to_frame(cruise(1000, 0, 50), 1), 0);
  c.poll(40);
  EXPECT_FALSE(c.stopped());
  c.poll(51);
  EXPECT_NE(c.faults() & kFaultExpired, 0);
  feed(c, to_frame(cruise(1000, 0), 2), 60);
  feed(c, to_frame(Stop{StopReason::user}, 3), 61);
  EXPECT_NE(c.faults() & kFaultStopped, 0);
  Config cfg = test_config();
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
  configure(c);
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
  configure(c);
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

// A busy main loop polls late and unevenly (here every 3 or 7 ms): TELEMETRY
// keeps its 50 per second; after a stall it resumes with one frame, not a burst.
TEST(FirmwareCore, TelemetryKeepsItsRateWhenPolledLate) {
  Core c;
  configure(c);
  int telemetry = 0;
  uint32_t t = 0;
  for (int k = 0; t < 10000; ++k) {
    c.poll(t);
    for (const Frame& f : drain(c)) telemetry += f.type == FrameType::telemetry;
    t += (k % 2 == 0) ? 3u : 7u;
  }
  EXPECT_NEAR(telemetry, 500, 1);
  c.poll(10500);  // half a second stalled
  int burst = 0;
  for (const Frame& f : drain(c)) burst += f.type == FrameType::telemetry;
  EXPECT_EQ(burst, 1);
  for (uint32_t u = 10501; u <= 10520; ++u) {
    c.poll(u);
    int sent = 0;
    for (const Frame& f : drain(c)) sent += f.type == FrameType::telemetry;
    EXPECT_EQ(sent, u == 10520 ? 1 : 0) << u;  // the next one 20 ms after the resumed one
  }
}

// Four first-order wheels (tau 0.15 s, full duty = 587.6 counts per tick)
// under the core's 100 Hz loops, with a HEARTBEAT every 100 ms. A held wheel
// does not turn; a wheel whose encoder is wired backwards (A and B swapped)
// reports the opposite of its motion.
struct WheelRig {
  WheelRig() { configure(c); }
  Core c;
  std::array<double, 4> speed{}, turned{}, last{};
  std::array<bool, 4> held{}, backwards{};
  uint16_t seq = 1;
  uint32_t tick = 0;

  void send(const Frame& f) { feed(c, f, tick * 10); }
  template <typename M>
  void send(const M& m) {
    send(to_frame(m, seq++));
  }
  // Runs n ticks; returns after how many `fault` was first set (-1: never).
  int run(int n, uint16_t fault) {
    int first = -1;
    for (int k = 0; k < n; ++k, ++tick) {
      c.poll(tick * 10);
      if (tick % 10 == 0) send(Heartbeat{0});
      float counts[4];
      for (std::size_t i = 0; i < 4; ++i) {
        const double now = std::floor(turned[i]);
        counts[i] = static_cast<float>((now - last[i]) * (backwards[i] ? -1.0 : 1.0));
        last[i] = now;
      }
      c.control_tick(counts);
      if (first < 0 && (c.faults() & fault) != 0) first = k;
      for (std::size_t i = 0; i < 4; ++i) {
        if (held[i]) continue;
        for (int ms = 0; ms < 10; ++ms) {
          speed[i] += (static_cast<double>(c.duty(static_cast<int>(i))) * 587.6 - speed[i]) * (1.0 - std::exp(-0.001 / 0.15));
          turned[i] += speed[i] * 0.1;
        }
      }
    }
    return first;
  }
};

// The PID at 100 Hz against a first-order motor (tau 0.15 s, full duty =
// 5 m/s = 587.6 counts per tick), measured in whole counts per tick.
TEST(FirmwareCore, ThePidBringsAWheelToItsSetpointWithinTwoPercent) {
  WheelRig r;
  r.send(cruise(static_cast<int16_t>(326.5 * 16), 0));
  r.run(300, 0);
  EXPECT_NEAR(r.speed[0], 326.5, 0.02 * 326.5);
  EXPECT_LE(std::abs(r.c.duty(0)), 1.0f);
}

// A blocked wheel: its PID output sits at the limit while it does not turn.
// After 0.5 s every motor stops (stall, bit 2) and SETPOINTs are refused
// until a STOP acknowledges it; then the wheels drive again. The free wheels,
// accelerating from rest at full duty, never trip it.
TEST(FirmwareCore, ABlockedWheelStopsEveryMotorUntilAStop) {
  WheelRig r;
  r.held[2] = true;
  r.send(cruise(static_cast<int16_t>(326.5 * 16), 0));
  const int stalled_at = r.run(100, kFaultStall);
  ASSERT_GE(stalled_at, 0) << "a wheel held at full duty was not noticed";
  EXPECT_GE(stalled_at, 49);  // 0.5 s at the limit, which the PI reaches within 0.1 s
  EXPECT_LE(stalled_at, 60);
  // The free wheels brake to rest from 1 m/s along the ramp (326.5 counts
  // per tick at 2.4 per tick: 1.4 s), the PID holding them to it (a positive
  // duty where the motor alone would slow down faster).
  for (std::size_t i : {0u, 1u, 3u}) EXPECT_LT(r.speed[i], 326.5 - 2.375 * (99 - stalled_at) + 20.0) << "wheel " << i;
  r.run(200, 0);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(r.c.duty(static_cast<int>(i)), 0.0f) << "wheel " << i;
    EXPECT_LT(std::abs(r.speed[i]), 3.0) << "wheel " << i;
  }
  drain(r.c);
  const std::uint16_t refused = r.seq;
  r.send(cruise(static_cast<int16_t>(326.5 * 16), 0));
  const auto out = drain(r.c);
  ASSERT_EQ(out.size(), 1u);
  Nack n;
  ASSERT_TRUE(parse(out[0], n));
  EXPECT_EQ(n.seq, refused);
  EXPECT_EQ(n.reason, NackReason::not_now);
  r.held[2] = false;
  r.run(10, 0);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(r.c.duty(i), 0.0f) << "wheel " << i;
  r.send(Stop{});
  EXPECT_EQ(r.c.faults() & kFaultStall, 0);
  r.send(cruise(static_cast<int16_t>(326.5 * 16), 0));
  EXPECT_EQ(r.run(300, kFaultStall), -1);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(r.speed[i], 326.5, 0.02 * 326.5) << "wheel " << i;
}

// An encoder wired backwards turns the PID's feedback positive: the wheel
// runs away against its duty. Within 0.3 s of its duty reaching a quarter of
// the limit every motor stops with the encoder fault (bit 3), held until a
// STOP. Reversing at speed and coasting to a stop brake the wheels against
// their duty too, but they slow down: no fault. A count rate no wheel
// reaches is a fault at once.
TEST(FirmwareCore, AnEncoderWiredBackwardsIsCaughtBeforeTheWheelRunsAway) {
  WheelRig r;
  r.backwards[1] = true;
  r.send(cruise(static_cast<int16_t>(100 * 16), 0));
  const int caught = r.run(100, kFaultEncoder);
  ASSERT_GE(caught, 0) << "a wheel running away against its duty was not noticed";
  EXPECT_LE(caught, 45);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(r.c.duty(i), 0.0f) << "wheel " << i;
  EXPECT_LT(std::abs(r.speed[1]), 0.5 * 587.6) << "it ran away before it was caught";

  WheelRig good;
  good.send(cruise(static_cast<int16_t>(326.5 * 16), 0));
  EXPECT_EQ(good.run(200, kFaultEncoder | kFaultStall), -1);
  good.send(cruise(static_cast<int16_t>(-326.5 * 16), 0));  // full reverse at speed
  EXPECT_EQ(good.run(300, kFaultEncoder | kFaultStall), -1);
  EXPECT_NEAR(good.speed[0], -326.5, 0.02 * 326.5);
  good.send(cruise(static_cast<int16_t>(20 * 16), 0));
  EXPECT_EQ(good.run(200, kFaultEncoder | kFaultStall), -1);
  good.send(cruise(0, 0));  // and coast to a stop from a crawl
  EXPECT_EQ(good.run(200, kFaultEncoder | kFaultStall), -1);

  Core noisy;
  configure(noisy);
  feed(noisy, to_frame(cruise(100, 0), 1), 0);
  const float spike[4] = {0.0f, 1500.0f, 0.0f, 0.0f};
  noisy.control_tick(spike);
  EXPECT_NE(noisy.faults() & kFaultEncoder, 0);
  EXPECT_EQ(noisy.duty(0), 0.0f);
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

// One 4 ms main-loop pass of axis 0, every axis at `position`: the step
// planner, then the step ISR at 20 kHz over the 4 ms (a Q16 phase
// accumulator in `acc`). Returns the planned speed, steps/s.
float plan_and_step(Core& c, int32_t& position, int32_t& acc) {
  const int32_t pos[4] = {position, position, position, position};
  int32_t inc[4];
  c.plan_steppers(pos, 0, 4e-3f, 20000.0f, inc);
  for (int k = 0; k < 80; ++k) {
    acc += inc[0];
    if (acc >= 65536) acc -= 65536, ++position;
    if (acc <= -65536) acc += 65536, --position;
  }
  return static_cast<float>(inc[0]) * 20000.0f / 65536.0f;
}

// SETPOINTs at 50 Hz whose angle ramps at 4,000 steps/s (60 deg/s, its
// start within the acceleration), then holds: the axis follows them about a
// period's travel behind, where a still target's braking curve would lag
// v^2 / (2 a) = 333 steps, and stops on the held angle; within rate and
// acceleration all along.
TEST(FirmwareCore, AStreamedTargetIsFollowedNotLaggedByItsBrakingCurve) {
  Core c;
  configure(c);
  int32_t position = 0;
  int32_t acc = 0;
  float peak_v = 0.0f, peak_a = 0.0f, last_v = 0.0f, worst_lag = 0.0f;
  uint16_t seq = 1;
  int32_t angle = 0;
  for (uint32_t ms = 0; ms <= 2000; ms += 4) {
    if (ms % 20 == 0) {
      const double t = std::min(ms, 1200u) / 1000.0;
      // 24,000 steps/s^2 for the first 1/6 s (to 4,000 steps/s), then 4,000 steps/s.
      angle = static_cast<int32_t>(t < 1.0 / 6.0 ? 12000.0 * t * t : 4000.0 * (t - 1.0 / 12.0));
      feed(c, to_frame(cruise(0, static_cast<int16_t>(angle)), seq++), ms);
    }
    c.poll(ms);
    const float v = plan_and_step(c, position, acc);
    peak_v = std::max(peak_v, std::abs(v));
    // Above the start-stop speed (500 steps/s) the acceleration limit holds.
    if (std::abs(v) > 500.0f && std::abs(last_v) > 500.0f) peak_a = std::max(peak_a, std::abs(v - last_v) / 4e-3f);
    last_v = v;
    if (ms >= 400 && ms <= 1200) worst_lag = std::max(worst_lag, static_cast<float>(std::abs(angle - position)));
  }
  EXPECT_LT(worst_lag, 4000.0f * 0.02f * 1.5f);  // about a SETPOINT period's travel
  EXPECT_EQ(position, angle);                    // stopped on the last angle
  EXPECT_LE(peak_v, 6000.0f * 1.001f);
  EXPECT_LE(peak_a, 24000.0f * 1.01f);
}

// A stream that ramps into the end of the range: the target moves on past
// each SETPOINT, but never past CONFIG's range, and the axis stops on it.
TEST(FirmwareCore, AStreamedTargetStopsAtTheEndOfTheRange) {
  for (const int direction : {1, -1}) {
    Core c;
    configure(c);
    int32_t position = 0, acc = 0, last_target = 0;
    uint16_t seq = 1;
    for (uint32_t ms = 0; ms <= 4000; ms += 4) {
      if (ms % 20 == 0 && ms <= 2000) {
        // 4,000 steps/s toward the range's end (8,000), held there from 2 s.
        const int32_t angle = direction * std::min<int32_t>(8000, static_cast<int32_t>(4.0 * ms));
        feed(c, to_frame(cruise(0, static_cast<int16_t>(angle)), seq++), ms);
        last_target = angle;
      }
      c.poll(ms);
      (void)plan_and_step(c, position, acc);
      ASSERT_LE(std::abs(c.steer_target(0)), 8000) << "at " << ms << " ms";
      ASSERT_LE(std::abs(position), 8000) << "at " << ms << " ms";
    }
    EXPECT_EQ(last_target, direction * 8000);
    EXPECT_EQ(position, direction * 8000);
  }
}

// One wheel's A line as the AVR sees it, in 1 us steps: A is high over the
// first `duty` of each encoder cycle (not 50 %: real encoders are not), the
// window is built as main.cpp builds it (timing only while EdgeSpeed asks,
// the timer at 4 us per count, wrapping at 16 bits).
struct EncoderRig {
  double duty = 0.42;
  double cycles = 0.37;  // position in encoder cycles (two A edges each)
  long us = 12345;       // not a multiple of the tick: windows and edges unaligned
  EdgeSpeed speed;
  bool missed = false;

  static bool high(double c, double duty) { return c - std::floor(c) < duty; }
  // One 10 ms tick at cycles_per_s; returns the estimate in A edges per tick
  // (or NaN for a tick the main loop did not see).
  float tick(double cycles_per_s, bool skip = false) {
    EdgeWindow w;
    const bool timing = speed.timing();
    for (int k = 0; k < 10000; ++k) {
      const double before = cycles;
      cycles += cycles_per_s * 1e-6;
      ++us;
      if (high(before, duty) == high(cycles, duty)) continue;
      w.edges = static_cast<int16_t>(w.edges + (cycles > before ? 1 : -1));
      if (timing && high(cycles, duty)) {
        w.stamped = true, w.stamp = static_cast<uint16_t>(us / 4), w.edges_at_stamp = w.edges;
      }
    }
    w.end = static_cast<uint16_t>(us / 4);
    if (skip) {
      missed = true;
      return std::nanf("");
    }
    w.gap = missed;
    missed = false;
    return speed.update(w, 2500.0f);
  }
};

// Whole counts per tick are off by up to one edge in `edges`: at 0.1 m/s a
// wheel gives 5.9 A edges per tick (17 %). Timed, the estimate is within
// 0.5 % at every tick, whatever the duty cycle.
TEST(EdgeSpeed, TimesSlowWheelsToWithinHalfAPercentAtEveryTick) {
  for (const double edges_per_tick : {0.3, 1.0, 2.9, 5.9, 17.0, 35.0}) {
    for (const double sign : {1.0, -1.0}) {
      EncoderRig rig;
      const double cps = sign * edges_per_tick / 2.0 * 100.0;
      double worst = 0.0;
      const int warmup = edges_per_tick < 1.0 ? 40 : 5;
      for (int t = 0; t < 400; ++t) {
        const double est = rig.tick(cps);
        if (t >= warmup) worst = std::max(worst, std::abs(est - sign * edges_per_tick) / edges_per_tick);
      }
      EXPECT_LT(worst, 0.005) << edges_per_tick << " edges per tick, sign " << sign;
      EXPECT_TRUE(rig.speed.timing());
    }
  }
}

// At speed the edges are counted, not timed (the interrupt does no timing),
// and the count is what the estimate says. On a ramp a timed estimate is the
// mean speed over the last encoder cycle: between the true speeds of the
// ticks that cycle spans.
TEST(EdgeSpeed, CountsAtSpeedAndSwitchesWithHysteresis) {
  EncoderRig rig;
  bool was_timing = true;
  int switches = 0;
  std::vector<double> truth;
  // 0 to 100 edges per tick and back down over 6 s.
  for (int t = 0; t <= 600; ++t) {
    const double e = 100.0 * (t <= 300 ? t : 600 - t) / 300.0;
    truth.push_back(e);
    const double est = rig.tick(e / 2.0 * 100.0);
    if (t < 3) continue;
    const auto back = static_cast<std::size_t>(std::ceil(2.0 / std::max(e, 0.5))) + 1;
    double lo = e, hi = e;
    for (std::size_t k = 0; k <= back && k <= static_cast<std::size_t>(t); ++k) {
      lo = std::min(lo, truth[truth.size() - 1 - k]);
      hi = std::max(hi, truth[truth.size() - 1 - k]);
    }
    // Counted: within one edge and a half of the speed; timed: within 1 %.
    const double tol = (!rig.speed.timing() || !was_timing) ? 1.5 : 0.01 * hi + 0.02;
    EXPECT_GE(est, lo - tol) << "tick " << t;
    EXPECT_LE(est, hi + tol) << "tick " << t;
    if (rig.speed.timing() != was_timing) {
      ++switches;
      const double mag = std::abs(est);
      if (rig.speed.timing())
        EXPECT_LT(mag, EdgeSpeed::kTimingOnEdges);
      else
        EXPECT_GT(mag, EdgeSpeed::kTimingOffEdges);
    }
    was_timing = rig.speed.timing();
  }
  EXPECT_EQ(switches, 2);  // off on the way up, on again on the way down: no chatter
  for (int t = 0; t < 50; ++t) rig.tick(100.0 / 2.0 * 100.0);
  EXPECT_FALSE(rig.speed.timing());
}

// A wheel that stops: the estimate falls with the time since the last edge
// and is zero within 0.3 s; one that starts again is measured again.
TEST(EdgeSpeed, AStoppedWheelReadsZeroAndARestartIsMeasured) {
  EncoderRig rig;
  for (int t = 0; t < 100; ++t) rig.tick(10.0);  // 0.2 edges per tick
  EXPECT_NEAR(rig.speed.estimate(), 0.2f, 0.002f);
  float last = rig.speed.estimate();
  for (int t = 0; t < 30; ++t) {
    const float est = rig.tick(0.0);
    EXPECT_LE(est, last + 1e-6f);
    EXPECT_GE(est, 0.0f);
    last = est;
  }
  EXPECT_EQ(rig.speed.estimate(), 0.0f);
  for (int t = 0; t < 300; ++t) rig.tick(0.0);   // long enough for the 16-bit timer to wrap several times
  for (int t = 0; t < 10; ++t) rig.tick(200.0);  // 4 edges per tick
  EXPECT_NEAR(rig.speed.estimate(), 4.0f, 0.02f);
  // Creeping at one edge every 400 ms, slower than the timer spans: once the
  // 4 edges per tick have decayed (0.3 s), small, never a spike.
  for (int t = 0; t < 300; ++t) {
    const float est = rig.tick(1.25);
    if (t >= 30) {
      EXPECT_LE(std::abs(est), 0.1f) << "tick " << t;
    }
  }
}

// A tick the main loop missed loses that tick's edges: the next estimate
// starts over rather than dividing the wrong count by the wrong time.
TEST(EdgeSpeed, AMissedTickDoesNotCorruptTheEstimate) {
  EncoderRig rig;
  for (int t = 0; t < 20; ++t) rig.tick(300.0);  // 6 edges per tick
  rig.tick(300.0, true);
  for (int t = 0; t < 5; ++t) EXPECT_NEAR(rig.tick(300.0), 6.0f, 1.01f);
  EXPECT_NEAR(rig.tick(300.0), 6.0f, 0.03f);
}

// The steering as main.cpp drives it: the core plans at 250 Hz from the step
// counters and the home switches, a 20 kHz phase-accumulator ISR steps each
// axis toward its target, and homing's zeroing shifts a counter by the
// position the core was given. Axis i's switch closes where the axis is
// home[i] steps or more below its power-up position (`physical`).
struct SteeringRig {
  SteeringRig() { configure(core); }
  Core core;
  std::array<int32_t, 4> physical{}, counter{}, acc{}, inc{}, home{};
  std::array<bool, 4> never{}, stuck{};  // a switch that never closes, one that never opens
  uint32_t ms = 0;
  float peak_rate = 0.0f;
  std::vector<Frame> frames;

  bool closed(std::size_t i) const { return stuck[i] || (!never[i] && physical[i] <= -home[i]); }
  void run_ms(int n) {
    for (int k = 0; k < n; ++k) {
      ++ms;
      core.poll(ms);
      if (ms % 4 == 0) {
        uint8_t mask = 0;
        for (std::size_t i = 0; i < 4; ++i) mask = static_cast<uint8_t>(mask | (closed(i) ? 1u << i : 0u));
        const std::array<int32_t, 4> sampled = counter;
        int32_t out[4];
        const uint8_t zeroed = core.plan_steppers(sampled.data(), mask, 4e-3f, 20000.0f, out);
        for (std::size_t i = 0; i < 4; ++i) {
          inc[i] = out[i];
          peak_rate = std::max(peak_rate, std::abs(static_cast<float>(out[i])) * 20000.0f / 65536.0f);
          if ((zeroed & (1u << i)) != 0) counter[i] -= core.zero_shift(static_cast<int>(i));
        }
      }
      for (int t = 0; t < 20; ++t) {
        for (std::size_t i = 0; i < 4; ++i) {
          if (counter[i] == core.steer_target(static_cast<int>(i))) continue;
          acc[i] += inc[i];
          const int d = acc[i] >= 65536 ? 1 : (acc[i] <= -65536 ? -1 : 0);
          acc[i] -= d * 65536, counter[i] += d, physical[i] += d;
        }
      }
      if (ms % 10 == 0) {
        const float zero[4] = {};
        core.control_tick(zero);
      }
      for (const Frame& f : drain(core)) frames.push_back(f);
    }
  }
  void run_until_homed(int max_ms) {
    for (int k = 0; k < max_ms && core.homing(); k += 10) run_ms(10);
  }
  template <typename M>
  std::vector<M> all() const {
    std::vector<M> out;
    for (const Frame& f : frames) {
      M m;
      if (parse(f, m)) out.push_back(m);
    }
    return out;
  }
};

// Homing runs in the step planning while frames go on: TELEMETRY says it is
// homing, a SETPOINT is refused and the wheels stay stopped, HEARTBEATs keep
// their period. Every axis ends on its switch's edge (to the step the 250 Hz
// reading allows) at step 0, one of them starting on its switch; the seek
// never exceeds its rate; SETPOINT angles then count from home.
TEST(Homing, FindsEverySwitchEdgeWhileFramesGoOn) {
  SteeringRig r;
  r.home = {300, 150, 500, 0};
  r.core.begin_homing();
  r.run_ms(300);
  feed(r.core, to_frame(cruise(800, 400), 7), r.ms);
  r.run_ms(20);
  const auto nacks = r.all<Nack>();
  ASSERT_EQ(nacks.size(), 1u);
  EXPECT_EQ(nacks[0].seq, 7);
  EXPECT_EQ(nacks[0].reason, NackReason::not_now);
  ASSERT_FALSE(r.all<Telemetry>().empty());
  EXPECT_NE(r.all<Telemetry>().back().faults & kFaultHoming, 0);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(r.core.duty(i), 0.0f);
  r.run_until_homed(20000);
  EXPECT_FALSE(r.core.homing());
  EXPECT_LT(r.ms, 3000u) << "homing took too long";
  EXPECT_GE(r.all<Heartbeat>().size(), r.ms / 1000);  // one per second throughout
  r.run_ms(100);                                      // back from the steps taken after the switch was read
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(r.core.homing_state(static_cast<int>(i)), HomingAxis::State::homed) << "axis " << i;
    EXPECT_EQ(r.counter[i], 0) << "axis " << i;
    EXPECT_LE(r.physical[i], -r.home[i]) << "axis " << i << ": not on its switch";
    EXPECT_GE(r.physical[i], -r.home[i] - 1) << "axis " << i << ": past the switch's edge";
  }
  EXPECT_EQ(r.core.faults() & (kFaultHoming | kFaultNotHomed), 0);
  EXPECT_LE(r.peak_rate, CoreDefaults{}.home_seek_steps_s * 1.001f);
  const std::array<int32_t, 4> home_at = r.physical;
  feed(r.core, to_frame(cruise(0, 400), 8), r.ms);
  r.run_ms(500);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(r.physical[i], home_at[i] + 400) << "axis " << i;
}

// A switch that never closes: after one module turn (its power-up angle
// again) the axis stops and counts from there; one that never opens stops
// after a turn the other way. The others home, and TELEMETRY keeps "not
// homed" without "homing".
TEST(Homing, ASwitchThatNeverSwitchesFailsItsAxisAfterOneTurn) {
  SteeringRig r;
  r.home = {300, 0, 0, 200};
  r.never[2] = true;
  r.stuck[1] = true;
  r.core.begin_homing();
  r.run_until_homed(30000);
  ASSERT_FALSE(r.core.homing());
  EXPECT_LT(r.ms, 12000u);
  const int32_t turn = CoreDefaults{}.home_span_steps;
  EXPECT_EQ(r.core.homing_state(2), HomingAxis::State::failed);
  EXPECT_EQ(r.physical[2], -turn);
  EXPECT_EQ(r.core.homing_state(1), HomingAxis::State::failed);
  EXPECT_EQ(r.physical[1], turn);
  EXPECT_EQ(r.core.homing_state(0), HomingAxis::State::homed);
  EXPECT_EQ(r.core.homing_state(3), HomingAxis::State::homed);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(r.counter[i], 0) << "axis " << i;
  EXPECT_NE(r.core.faults() & kFaultNotHomed, 0);
  EXPECT_EQ(r.core.faults() & kFaultHoming, 0);
  r.run_ms(100);
  EXPECT_NE(r.all<Telemetry>().back().faults & kFaultNotHomed, 0);
}

// Without homing the switches are only pins: nothing moves or is zeroed.
TEST(Homing, SwitchesDoNothingUnlessHomingWasStarted) {
  SteeringRig r;
  r.stuck = {true, true, true, true};
  r.run_ms(500);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(r.physical[i], 0);
  EXPECT_NE(r.core.faults() & kFaultNotHomed, 0);
  EXPECT_EQ(r.core.faults() & kFaultHoming, 0);
}

// ---------------------------------------------------------------- limits the firmware owns

template <typename M>
std::vector<M> frames_of(Core& c) {
  std::vector<M> out;
  for (const Frame& f : drain(c)) {
    M m;
    if (parse(f, m)) out.push_back(m);
  }
  return out;
}

Telemetry last_telemetry(Core& c, uint32_t& now) {
  for (int k = 0; k < 30; ++k) {
    c.poll(++now);
    const std::vector<Telemetry> t = frames_of<Telemetry>(c);
    if (!t.empty()) return t.back();
  }
  ADD_FAILURE() << "no TELEMETRY";
  return {};
}

TEST(FirmwareLimits, NothingMovesBeforeAValidConfig) {
  Core c;
  feed(c, to_frame(cruise(4000, 500), 1), 0);
  const std::vector<Nack> n = frames_of<Nack>(c);
  ASSERT_EQ(n.size(), 1u);
  EXPECT_EQ(n[0].reason, NackReason::not_now);
  EXPECT_EQ(c.speed_setpoint_x16(0), 0);
  EXPECT_EQ(c.steer_target(0), 0);
  const float counts[4] = {};
  c.control_tick(counts);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(c.duty(i), 0.0f);
  int32_t inc[4];
  const int32_t pos[4] = {};
  c.plan_steppers(pos, 0, 4e-3f, 20000.0f, inc);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(inc[i], 0);
  EXPECT_NE(c.faults() & kFaultConfig, 0);
  // A refused CONFIG changes nothing either.
  Config bad = test_config();
  bad.steer_rate_steps_s = 0;
  feed(c, to_frame(bad, 2), 1);
  ASSERT_EQ(frames_of<Nack>(c).size(), 1u);
  EXPECT_FALSE(c.configured());
  configure(c, 2);
  EXPECT_TRUE(c.configured());
  EXPECT_EQ(c.faults() & kFaultConfig, 0);
  feed(c, to_frame(cruise(4000, 500), 3), 3);
  EXPECT_EQ(c.speed_setpoint_x16(0), 4000);
  EXPECT_EQ(c.steer_target(1), 500);
}

// The issue's own frame: 5000 steps (75 deg) against a +-60 deg range.
TEST(FirmwareLimits, ASetpointBeyondTheSteeringRangeIsRefusedAndNothingChanges) {
  Core c;
  Config cfg = test_config();
  for (int i = 0; i < 4; ++i) cfg.angle_min_steps[i] = -4000, cfg.angle_max_steps[i] = 4000;
  cfg.angle_max_steps[3] = 3000;  // one axis narrower
  configure(c, 0, cfg);
  feed(c, to_frame(cruise(800, 1200), 1), 1);
  ASSERT_EQ(c.steer_target(2), 1200);
  uint16_t seq = 2;
  for (const int16_t angle : {int16_t{5000}, int16_t{-4001}, int16_t{3001}}) {
    Setpoint s = cruise(2000, 0);
    s.angle_steps[3] = angle;
    feed(c, to_frame(s, seq++), 2);
    const std::vector<Nack> n = frames_of<Nack>(c);
    ASSERT_EQ(n.size(), 1u) << angle;
    EXPECT_EQ(n[0].reason, NackReason::out_of_range) << angle;
    EXPECT_EQ(c.speed_setpoint_x16(0), 800) << "the refused frame's speed was applied";
    for (int i = 0; i < 4; ++i) EXPECT_EQ(c.steer_target(i), 1200) << angle;
  }
  // A later CONFIG with a narrower range pulls the target inside it at once.
  cfg.angle_max_steps[2] = 1000;
  configure(c, 3, cfg);
  EXPECT_EQ(c.steer_target(2), 1000);
  EXPECT_EQ(c.steer_target(1), 1200);
}

// No sequence of accepted frames moves a yoke past its range: random
// SETPOINTs and CONFIGs, the step planner run after each, the axis never
// aimed or driven beyond the range in force.
TEST(FirmwareLimits, NoSequenceOfFramesDrivesAnAxisPastItsRange) {
  Core c;
  configure(c);
  uint32_t now = 1, seed = 7;
  const auto next = [&] { return seed = seed * 1103515245u + 12345u, (seed >> 8) & 0xFFFF; };
  int32_t pos[4] = {}, lo[4], hi[4];
  for (int i = 0; i < 4; ++i) lo[i] = -8000, hi[i] = 8000;
  for (int k = 0; k < 3000; ++k) {
    if (k % 97 == 0) {
      Config cfg = test_config();
      for (int i = 0; i < 4; ++i) {
        cfg.angle_min_steps[i] = static_cast<int16_t>(-static_cast<int>(next() % 6000) - 1);
        cfg.angle_max_steps[i] = static_cast<int16_t>(next() % 6000 + 1);
      }
      feed(c, to_frame(cfg, static_cast<uint16_t>(next())), now);
      for (int i = 0; i < 4; ++i) lo[i] = cfg.angle_min_steps[i], hi[i] = cfg.angle_max_steps[i];
    }
    Setpoint s = cruise(0, 0);
    for (int i = 0; i < 4; ++i) s.angle_steps[i] = static_cast<int16_t>(next() - 32768);
    feed(c, to_frame(s, static_cast<uint16_t>(next())), now);
    (void)drain(c);
    for (int t = 0; t < 10; ++t, ++now) {
      int32_t inc[4];
      c.plan_steppers(pos, 0, 4e-3f, 20000.0f, inc);
      for (int i = 0; i < 4; ++i) {
        ASSERT_GE(c.steer_target(i), lo[i]) << k;
        ASSERT_LE(c.steer_target(i), hi[i]) << k;
        // 4 ms of the step ISR at the planned rate, toward the target.
        const int32_t steps = static_cast<int32_t>(std::abs(static_cast<float>(inc[i])) * 20000.0f / 65536.0f * 4e-3f + 0.5f);
        const int32_t to_go = c.steer_target(i) - pos[i];
        pos[i] += to_go > 0 ? std::min(steps, to_go) : -std::min(steps, -to_go);
        // Within the range, or still coming back into a range narrowed by a CONFIG.
        if (pos[i] > hi[i]) {
          ASSERT_LE(c.steer_target(i), hi[i]);
        }
        if (pos[i] < lo[i]) {
          ASSERT_GE(c.steer_target(i), lo[i]);
        }
      }
    }
  }
}

// A replayed or duplicated SETPOINT never moves the robot; TELEMETRY counts it
// and says whether anything has been received at all.
TEST(FirmwareLimits, StaleSetpointsAreDroppedAndCounted) {
  Core c;
  uint32_t now = 0;
  Telemetry t = last_telemetry(c, now);
  EXPECT_EQ(t.status & kStatusReceived, 0) << "nothing received yet";
  EXPECT_EQ(t.last_seq, 0);
  configure(c, now);
  feed(c, to_frame(cruise(1000, 100), 0), now);  // seq 0 right after CONFIG: taken
  EXPECT_EQ(c.speed_setpoint_x16(0), 1000);
  t = last_telemetry(c, now);
  EXPECT_NE(t.status & kStatusReceived, 0) << "a seq 0 was received";
  EXPECT_EQ(t.last_seq, 0);
  feed(c, to_frame(cruise(2000, 200), 10), now);
  feed(c, to_frame(cruise(3000, 300), 10), now);     // duplicate
  feed(c, to_frame(cruise(3000, 300), 9), now);      // older
  feed(c, to_frame(cruise(3000, 300), 40000), now);  // more than half the sequence space ahead: behind
  EXPECT_EQ(c.speed_setpoint_x16(0), 2000);
  EXPECT_EQ(c.steer_target(0), 200);
  EXPECT_EQ(c.stale_setpoints(), 3);
  EXPECT_TRUE(frames_of<Nack>(c).empty()) << "dropped silently, counted in TELEMETRY";
  t = last_telemetry(c, now);
  EXPECT_EQ(t.stale_setpoints, 3);
  // The window wraps: 65535 -> 0 is forward.
  feed(c, to_frame(cruise(4000, 0), 65535), now);
  EXPECT_EQ(c.speed_setpoint_x16(0), 2000) << "65535 is behind 10";
  feed(c, to_frame(cruise(4000, 0), 30000), now);
  feed(c, to_frame(cruise(4100, 0), 62000), now);
  feed(c, to_frame(cruise(4200, 0), 1), now);  // 62000 -> 1 wraps forward
  EXPECT_EQ(c.speed_setpoint_x16(0), 4200);
  // A CONFIG starts a new session: a host counting from 0 again is taken.
  configure(c, now);
  feed(c, to_frame(cruise(500, 0), 0), now);
  EXPECT_EQ(c.speed_setpoint_x16(0), 500);
}

TEST(FirmwareLimits, AStopWithAnUnknownReasonStillStopsAndIsAnswered) {
  Core c;
  configure(c);
  feed(c, to_frame(cruise(1000, 0), 1), 1);
  Frame stop = to_frame(Stop{StopReason::user}, 2);
  stop.payload[0] = 4;  // no such reason
  feed(c, stop, 2);
  EXPECT_TRUE(c.stopped());
  EXPECT_NE(c.faults() & kFaultStopped, 0);
  EXPECT_EQ(c.speed_setpoint_x16(0), 0);
  const std::vector<Nack> n = frames_of<Nack>(c);
  ASSERT_EQ(n.size(), 1u);
  EXPECT_EQ(n[0].type, FrameType::stop);
  EXPECT_EQ(n[0].seq, 2);
  EXPECT_EQ(n[0].reason, NackReason::out_of_range);
}

// ---------------------------------------------------------------- braking and the E-stop

// After a STOP the wheels brake along the configured ramp: the speed never
// falls faster than the ramp allows once the motor follows it, it never
// rises, and the wheels are at rest within the ramp's time plus the motor's.
TEST(FirmwareBraking, AStopBrakesEachWheelToRestUnderTheDeceleration) {
  WheelRig r;
  r.send(cruise(static_cast<int16_t>(326.5 * 16), 0));
  r.run(300, 0);
  ASSERT_NEAR(r.speed[0], 326.5, 0.02 * 326.5);
  r.send(Stop{});
  const double per_tick = 38.0 / 16.0;  // the CONFIG's ramp: 2.4 counts per tick per tick (2 m/s^2)
  double last = r.speed[0];
  int at_rest = -1;
  for (int k = 0; k < 400; ++k) {
    r.run(1, 0);
    EXPECT_LE(r.speed[0], last + 0.5) << "tick " << k << ": braking sped the wheel up";
    EXPECT_GE(r.speed[0], -3.0) << "tick " << k << ": braked into reverse";
    last = r.speed[0];
    if (at_rest < 0 && std::abs(r.speed[0]) < 2.0 && r.c.duty(0) == 0.0f) at_rest = k;
  }
  ASSERT_GE(at_rest, 0) << "never came to rest";
  const double ramp_ticks = 326.5 / per_tick;  // 137
  EXPECT_GE(at_rest, 0.8 * ramp_ticks) << "stopped faster than the deceleration allows";
  EXPECT_LE(at_rest, ramp_ticks + 60) << "the ramp plus the motor's 0.15 s and the PID";
  for (int i = 0; i < 4; ++i) EXPECT_EQ(r.c.duty(i), 0.0f);
}

TEST(FirmwareBraking, WithADriverBrakeTheDriveIsCutAndTheBrakeAsserted) {
  WheelRig r;
  Config cfg = test_config();
  cfg.flags = kConfigDriverBrake;
  configure(r.c, 0, cfg);
  r.send(cruise(static_cast<int16_t>(200 * 16), 0));
  r.run(100, 0);
  EXPECT_FALSE(r.c.brake());
  r.send(Stop{});
  r.run(1, 0);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(r.c.duty(i), 0.0f);
  EXPECT_TRUE(r.c.brake());
  r.send(cruise(static_cast<int16_t>(200 * 16), 0));
  r.run(1, 0);
  EXPECT_FALSE(r.c.brake()) << "released by the next SETPOINT";
}

// The E-stop cuts the drive at the tick it is seen and holds the steering;
// it stays latched while pressed (a STOP does not clear it then), refuses
// SETPOINTs, and clears on a STOP once released.
TEST(FirmwareEStop, CutsWithinOneTickHoldsTheSteeringAndLatches) {
  Core c;
  configure(c);
  feed(c, to_frame(cruise(3000, 2000), 1), 0);
  const float turning[4] = {150, 150, 150, 150};
  c.control_tick(turning);
  ASSERT_GT(c.duty(0), 0.0f);
  const int32_t at[4] = {700, -300, 700, -300};  // the steering on its way to 2000
  c.set_estop(true, at);
  c.control_tick(turning);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(c.duty(i), 0.0f) << "not cut at the first tick";
  for (int i = 0; i < 4; ++i) EXPECT_EQ(c.steer_target(i), at[i]) << "the steering kept moving";
  int32_t inc[4];
  c.plan_steppers(at, 0, 4e-3f, 20000.0f, inc);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(inc[i], 0);
  EXPECT_NE(c.faults() & kFaultEStop, 0);
  (void)drain(c);
  feed(c, to_frame(cruise(3000, 2000), 2), 10);
  std::vector<Nack> n = frames_of<Nack>(c);
  ASSERT_EQ(n.size(), 1u);
  EXPECT_EQ(n[0].reason, NackReason::not_now);
  feed(c, to_frame(Stop{}, 3), 20);  // pressed still: stays latched
  EXPECT_NE(c.faults() & kFaultEStop, 0);
  c.set_estop(false, at);
  c.control_tick(turning);
  EXPECT_NE(c.faults() & kFaultEStop, 0) << "released alone does not clear it";
  feed(c, to_frame(Stop{}, 4), 30);
  EXPECT_EQ(c.faults() & kFaultEStop, 0);
  feed(c, to_frame(cruise(3000, 2000), 5), 40);
  EXPECT_EQ(c.speed_setpoint_x16(0), 3000);
}

TEST(FirmwareEStop, AbortsHoming) {
  SteeringRig r;
  r.home = {3000, 3000, 3000, 3000};
  r.core.begin_homing();
  r.run_ms(100);
  ASSERT_TRUE(r.core.homing());
  int32_t at[4];
  for (std::size_t i = 0; i < 4; ++i) at[i] = r.counter[i];
  r.core.set_estop(true, at);
  r.run_ms(200);
  EXPECT_FALSE(r.core.homing());
  EXPECT_NE(r.core.faults() & kFaultNotHomed, 0);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(r.counter[i], at[i], 2) << "axis " << i << " moved after the E-stop";
}

// With home switches fitted the first CONFIG starts homing, and each axis
// then counts from its home offset.
TEST(Homing, StartsWithTheFirstConfigAndCountsFromTheHomeOffset) {
  SteeringRig r;  // configured without switches: no homing
  EXPECT_FALSE(r.core.homing());
  SteeringRig h;
  h.core = Core{};
  h.core.set_home_switches(true);
  h.home = {300, 150, 500, 0};
  h.run_ms(100);
  EXPECT_FALSE(h.core.homing()) << "homing before a CONFIG";
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(h.counter[i], 0);
  Config cfg = test_config();
  const int16_t offsets[4] = {-1200, -900, -1500, -10};
  for (int i = 0; i < 4; ++i) cfg.home_offset_steps[i] = offsets[i];
  configure(h.core, h.ms, cfg);
  EXPECT_TRUE(h.core.homing());
  h.run_until_homed(20000);
  ASSERT_FALSE(h.core.homing());
  EXPECT_EQ(h.core.faults() & kFaultNotHomed, 0);
  h.run_ms(2000);  // then to straight ahead
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(h.counter[i], 0) << "axis " << i;
    // Straight ahead lies |offset| steps above the switch's edge, which is home[i] below power-up.
    EXPECT_NEAR(h.physical[i], -h.home[i] - offsets[i], 2) << "axis " << i;
  }
  configure(h.core, h.ms, cfg);
  EXPECT_FALSE(h.core.homing()) << "a later CONFIG homes again";
}

}  // namespace
}  // namespace rowpilot::firmware
