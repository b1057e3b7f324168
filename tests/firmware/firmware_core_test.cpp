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
  const float counts[4] = {100, 100, 100, 100};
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

// A busy main loop polls late and unevenly (here every 3 or 7 ms): TELEMETRY
// keeps its 50 per second; after a stall it resumes with one frame, not a burst.
TEST(FirmwareCore, TelemetryKeepsItsRateWhenPolledLate) {
  Core c;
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
  Core c;
  std::array<double, 4> speed{}, turned{}, last{};
  std::array<bool, 4> held{}, backwards{};
  uint16_t seq = 1;
  uint32_t tick = 0;

  void send(const Frame& f) { feed(c, f, tick * 10); }
  template <typename M>
  void send(const M& m) { send(to_frame(m, seq++)); }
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
  for (int i = 0; i < 4; ++i) EXPECT_EQ(r.c.duty(i), 0.0f) << "wheel " << i;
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
      if (rig.speed.timing()) EXPECT_LT(mag, EdgeSpeed::kTimingOnEdges);
      else EXPECT_GT(mag, EdgeSpeed::kTimingOffEdges);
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
  for (int t = 0; t < 300; ++t) rig.tick(0.0);  // long enough for the 16-bit timer to wrap several times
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
          if ((zeroed & (1u << i)) != 0) counter[i] -= sampled[i];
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
  r.run_ms(100);  // back from the steps taken after the switch was read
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

}  // namespace
}  // namespace rowpilot::firmware
