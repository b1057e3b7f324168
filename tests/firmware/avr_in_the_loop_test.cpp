// Firmware in the loop: the real rowpilot_mega.elf on simavr, its UART
// talking the wire protocol with the host's code, its PWM driving modelled
// motors whose encoders feed it back. The host streams the paper's Case 2
// profile; the firmware's PID must bring the wheels within 5 % of their
// setpoints, the steppers must reach the commanded angles, the watchdog must
// stop the motors when the stream stops, and garbage must be survived. Slow
// wheels are measured by edge timing, and at the top speed the firmware still
// keeps up with every edge and every frame. Homing finds every axis's switch.

#include "rowpilot/firmware_sim/avr_board.hpp"
#include "rowpilot/firmware_sim/frame_host.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "rowpilot/firmware/emulator.hpp"
#include "rowpilot/link/protocol/messages.hpp"
#include "rowpilot/link/wire_units.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/paper_profiles.hpp"
#include "support/test_data.hpp"

namespace rowpilot::firmware_sim {
namespace {

using namespace link::protocol;

TEST(FirmwareInTheLoop, StreamsCase2TracksWithinFivePercentAndStopsOnTheWatchdog) {
  const VehicleProfile p = test::paper_prototype();
  AvrBoard board(ROWPILOT_FIRMWARE_ELF, p);
  FrameHost host(board);
  host.run(0.05);
  ASSERT_TRUE(host.last<Heartbeat>().has_value()) << "no HEARTBEAT after boot";
  host.send(link::to_wire_config(p, 200));
  host.run(0.05);
  const auto ack = host.last<Ack>();
  ASSERT_TRUE(ack.has_value());
  EXPECT_EQ(ack->type, FrameType::config);

  // The paper's Case 2 through the exact kinematics at 2.778 m/s, 50 Hz, up
  // to its +15 deg peak at t = 4 s (the outer wheels then turn at 3.5 m/s).
  const double speed = kPaperBenchSpeedMps;
  const FirmwareUnits units(p);
  const InverseKinematics ik(p);
  WheelAngles current{};
  Setpoint last_sp;
  for (double t = 0.0; t < 4.0 - 1e-9; t += 0.02) {
    const auto tw = to_twist(CounterPhase{speed, paper_bench_delta_front_rad(PaperCase::periodic, t)}, p.geometry);
    const IkResult r = ik.solve(*tw, current);
    ASSERT_TRUE(r.ok());
    for (std::size_t i = 0; i < 4; ++i) current[i] = r.wheels[i].angle_rad;
    last_sp = *link::to_wire_setpoint(SteeringMode::counter_phase, r.wheels, units, 100);
    host.send(last_sp);
    host.run(0.02);
  }
  // Steady state at the peak: the firmware's measured speeds (encoder counts
  // per tick, averaged over the last 0.2 s of TELEMETRY) and the modelled
  // wheels' true speeds within 5 % of the setpoints (the paper's bench criterion).
  const WheelStates want = link::wheels_of(last_sp, units);
  std::array<double, 4> mean{};
  int n = 0;
  for (std::size_t k = host.received().size(); k-- > 0 && n < 10;) {
    Telemetry t;
    if (!parse(host.received()[k], t)) continue;
    for (int i = 0; i < 4; ++i) mean[static_cast<std::size_t>(i)] += t.speed_counts_x16[i];
    ++n;
  }
  ASSERT_EQ(n, 10);
  for (int i = 0; i < 4; ++i) {
    const double sp = last_sp.speed_counts_x16[i];
    EXPECT_NEAR(mean[static_cast<std::size_t>(i)] / n, sp, 0.05 * sp) << "wheel " << i << " (measured)";
    const double truth = want[static_cast<std::size_t>(i)].speed_mps;
    EXPECT_NEAR(board.wheel_speed_mps(i), truth, 0.05 * truth) << "wheel " << i << " (true)";
    EXPECT_NEAR(board.steps(i), last_sp.angle_steps[i], 20) << "axis " << i;  // the steering followed
  }
  const auto telemetry = host.last<Telemetry>();
  ASSERT_TRUE(telemetry.has_value());
  EXPECT_EQ(telemetry->faults & (kFaultWatchdog | kFaultExpired | kFaultStopped | kFaultConfig), 0);
  EXPECT_GE(telemetry->last_seq + 2, host.next_seq() - 1);  // it received every frame (telemetry lags a frame or two)

  // The stream stops: the validity (then the watchdog) stops the wheels, and
  // the firmware brakes them to rest at the profile's 2 m/s^2 instead of
  // letting them coast: the speed falls steadily, never faster than the ramp
  // (with the motor's lag), and the outer wheels' 3.5 m/s are gone within
  // 1.75 s of ramp plus the motor's 0.15 s and the PID's settling.
  std::array<double, 4> before{};
  for (int i = 0; i < 4; ++i) before[static_cast<std::size_t>(i)] = board.wheel_speed_mps(i);
  double rest_at = -1.0;
  for (int k = 1; k <= 60; ++k) {
    host.run(0.05);
    bool all_at_rest = true;
    for (int i = 0; i < 4; ++i) {
      const double v = board.wheel_speed_mps(i);
      EXPECT_LE(v, before[static_cast<std::size_t>(i)] + 0.02) << "wheel " << i << " sped up while braking, at " << 0.05 * k << " s";
      if (k > 6) {
        EXPECT_GE(v, before[static_cast<std::size_t>(i)] - 2.0 * 1.3 * 0.05) << "wheel " << i << " braked harder than 2 m/s^2";
      }
      before[static_cast<std::size_t>(i)] = v;
      all_at_rest = all_at_rest && std::abs(v) < 0.05 && board.duty(i) == 0.0;
    }
    if (all_at_rest && rest_at < 0.0) rest_at = 0.05 * k;
  }
  EXPECT_GT(rest_at, 1.2) << "stopped faster than the ramp: coasting or cut";
  EXPECT_LT(rest_at, 2.5) << "not at rest within the ramp and the motor's time";
  const auto stopped = host.last<Telemetry>();
  ASSERT_TRUE(stopped.has_value());
  EXPECT_NE(stopped->faults & (kFaultWatchdog | kFaultExpired), 0);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(board.duty(i), 0.0) << i;

  // Garbage on the line: ERROR frames, then the next good frame is answered.
  std::mt19937 rng(5);
  std::vector<std::uint8_t> junk(200);
  for (auto& b : junk) b = static_cast<std::uint8_t>(rng());
  board.write_uart(junk.data(), junk.size());
  const std::uint8_t delimiter = 0x00;  // the line resynchronises at the next delimiter
  board.write_uart(&delimiter, 1);
  host.run(0.05);
  EXPECT_TRUE(host.last<ErrorReport>().has_value());
  const std::uint16_t config_seq = host.next_seq();
  host.send(link::to_wire_config(p, 250));
  host.run(0.05);
  const auto ack2 = host.last<Ack>();
  ASSERT_TRUE(ack2.has_value());
  EXPECT_EQ(ack2->seq, config_seq);
}

// Past the boot HEARTBEAT, the profile's CONFIG sent; whether it was acknowledged.
bool configure(FrameHost& host, const VehicleProfile& p) {
  host.run(0.05);
  host.send(link::to_wire_config(p, 200));
  host.run(0.05);
  return host.last<Ack>().has_value();
}

// Straight ahead at v on all four wheels for `seconds`, SETPOINTs at 50 Hz;
// returns the TELEMETRY of the last `window_s`.
std::vector<Telemetry> cruise(FrameHost& host, const FirmwareUnits& units, double v, double seconds, double window_s) {
  WheelStates w{};
  for (auto& x : w) x.speed_mps = v;
  const Setpoint sp = *link::to_wire_setpoint(SteeringMode::crab, w, units, 100);
  std::size_t window_from = 0;
  for (double t = 0.0; t < seconds - 1e-9; t += 0.02) {
    if (t < seconds - window_s - 1e-9) window_from = host.received().size();
    host.send(sp);
    host.run(0.02);
  }
  return host.all_since<Telemetry>(window_from);
}

// A board running the firmware, configured from the paper's prototype.
class ConfiguredBoard : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(configure(host, p)); }
  const VehicleProfile p = test::paper_prototype();
  AvrBoard board{ROWPILOT_FIRMWARE_ELF, p};
  FrameHost host{board};
  const FirmwareUnits units{p};
};

// At 0.1 m/s a wheel gives under six A edges per 10 ms tick: counted, every
// TELEMETRY speed would be off by up to 17 %. Timed, each one is within 3 %
// and so is the wheel the PID drives. Then 3.5 m/s on all four wheels, the
// edge rate the pin-change interrupt must keep up with (82,000 edges/s), with
// timing switched off: every frame is answered, TELEMETRY comes every 20 ms,
// the speeds are within 5 %; and back to slow, timed again.
TEST_F(ConfiguredBoard, SlowWheelsAreTimedAndTheTopSpeedIsKeptUpWith) {
  const auto check = [&](const std::vector<Telemetry>& tel, double v, double tol, std::size_t want_n) {
    EXPECT_GE(tel.size(), want_n) << v << " m/s";
    for (const Telemetry& t : tel) {
      const WheelStates m = link::wheels_of(t, units);
      for (std::size_t i = 0; i < 4; ++i)
        EXPECT_NEAR(m[i].speed_mps, v, tol * v) << v << " m/s, wheel " << i << " at " << t.time_ms << " ms";
      EXPECT_EQ(t.faults & (kFaultWatchdog | kFaultExpired | kFaultStopped), 0);
    }
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(board.wheel_speed_mps(i), v, tol * v) << v << " m/s, wheel " << i << " (true)";
  };
  check(cruise(host, units, 0.1, 2.0, 0.5), 0.1, 0.03, 24);
  check(cruise(host, units, 3.5, 1.5, 0.5), 3.5, 0.05, 24);
  const auto last = host.last<Telemetry>();
  ASSERT_TRUE(last.has_value());
  EXPECT_GE(last->last_seq + 2, host.next_seq() - 1);  // every frame received at the top speed
  check(cruise(host, units, 0.1, 2.0, 0.5), 0.1, 0.03, 24);
}

// A wheel blocked at 1 m/s: its PID output climbs to the limit and 0.5 s
// later every motor stops with the stall fault; SETPOINTs are refused until
// a STOP; freed, the wheels drive again.
TEST_F(ConfiguredBoard, ABlockedWheelStopsEveryMotorUntilAStop) {
  (void)cruise(host, units, 1.0, 1.0, 0.2);
  for (int i = 0; i < 4; ++i) ASSERT_NEAR(board.wheel_speed_mps(i), 1.0, 0.05) << "wheel " << i;
  board.set_wheel_blocked(1, true);
  const std::size_t from = host.received().size();
  (void)cruise(host, units, 1.0, 1.5, 0.2);
  const std::vector<Telemetry> after = host.all_since<Telemetry>(from);
  const auto first = std::find_if(after.begin(), after.end(), [](const Telemetry& t) { return (t.faults & kFaultStall) != 0; });
  ASSERT_NE(first, after.end()) << "no stall fault with a wheel held";
  const double stalled_after_s = (first->time_ms - after.front().time_ms) * 1e-3;
  // The PI takes about 0.35 s from the 1 m/s duty to the limit, then 0.5 s.
  EXPECT_GT(stalled_after_s, 0.5);
  EXPECT_LT(stalled_after_s, 1.2);
  // The free wheels brake to rest from 1 m/s (0.5 s at 2 m/s^2); nothing drives on.
  const auto nack = host.last<Nack>();
  host.run(0.5);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(board.duty(i), 0.0) << "wheel " << i;
    EXPECT_LT(std::abs(board.wheel_speed_mps(i)), 0.05) << "wheel " << i;
  }
  ASSERT_TRUE(nack.has_value()) << "SETPOINTs after the stall were not refused";
  EXPECT_EQ(nack->reason, NackReason::not_now);
  board.set_wheel_blocked(1, false);
  host.send(Stop{});
  host.run(0.02);
  (void)cruise(host, units, 1.0, 1.5, 0.2);
  EXPECT_EQ(host.last<Telemetry>()->faults & kFaultStall, 0);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(board.wheel_speed_mps(i), 1.0, 0.05) << "wheel " << i;
}

// The E-stop pressed while the robot drives at 1 m/s with the steering on
// its way: the firmware cuts every duty within one 10 ms control tick
// (measured in simulated time), the steppers stop within one more planning
// period, TELEMETRY says so, SETPOINTs are refused, a STOP while it is held
// does not clear it, and releasing it and a STOP do.
TEST_F(ConfiguredBoard, TheEStopCutsWithinOneTickAndLatches) {
  (void)cruise(host, units, 1.0, 1.0, 0.2);
  Setpoint turn = *link::to_wire_setpoint(SteeringMode::crab, WheelStates{{{0.5, 1.0}, {0.5, 1.0}, {0.5, 1.0}, {0.5, 1.0}}}, units, 100);
  host.send(turn);
  host.run(0.03);  // the steppers are moving toward 0.5 rad
  const int32_t moving = board.steps(0);
  ASSERT_GT(moving, 0);
  ASSERT_LT(moving, units.angle_to_steps(0.5));
  const double pressed_at = board.time_s();
  board.set_estop(true);
  double cut_at = -1.0;
  for (int k = 0; k < 400 && cut_at < 0.0; ++k) {
    host.run(50e-6);
    bool all_cut = true;
    for (int i = 0; i < 4; ++i) all_cut = all_cut && board.duty(i) == 0.0;
    if (all_cut) cut_at = board.time_s();
  }
  ASSERT_GE(cut_at, 0.0) << "the drive was not cut within 20 ms";
  const double latency_us = (cut_at - pressed_at) * 1e6;
  RecordProperty("estop_cut_latency_us", static_cast<int>(latency_us));
  EXPECT_LE(latency_us, 10050.0) << "more than one control tick";
  host.run(0.01);
  const int32_t held = board.steps(0);
  for (int k = 0; k < 20; ++k) {
    host.send(turn);  // the host keeps asking: refused
    host.run(0.02);
  }
  EXPECT_EQ(board.steps(0), held) << "the steering moved after the E-stop";
  EXPECT_LT(held, units.angle_to_steps(0.5));
  const auto t = host.last<Telemetry>();
  ASSERT_TRUE(t.has_value());
  EXPECT_NE(t->faults & kFaultEStop, 0);
  EXPECT_NE(t->status & kStatusEStopInput, 0);
  const auto nack = host.last<Nack>();
  ASSERT_TRUE(nack.has_value());
  EXPECT_EQ(nack->reason, NackReason::not_now);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(board.duty(i), 0.0) << i;
  host.send(Stop{});
  host.run(0.05);
  EXPECT_NE(host.last<Telemetry>()->faults & kFaultEStop, 0) << "cleared while still pressed";
  board.set_estop(false);
  host.run(0.05);
  EXPECT_NE(host.last<Telemetry>()->faults & kFaultEStop, 0) << "cleared by the release alone";
  host.send(Stop{});
  host.run(0.05);
  EXPECT_EQ(host.last<Telemetry>()->faults & kFaultEStop, 0);
  (void)cruise(host, units, 0.5, 1.0, 0.2);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(board.wheel_speed_mps(i), 0.5, 0.05) << "wheel " << i << " after the E-stop was cleared";
}

// Homing with the PL7 jumper closed: every axis seeks its switch (here 300,
// 150 and 500 steps below, one already on it), pulls off and creeps back
// onto the switch's edge, which becomes step 0 (to the step the 250 Hz
// reading allows); the "not homed" fault is gone and a SETPOINT's angles are
// then counted from home. The UART is served throughout: HEARTBEAT and
// TELEMETRY (with the homing bit) come, a SETPOINT is refused with NACK
// not_now. Without the jumper nothing moves and the fault stays.
TEST(FirmwareInTheLoop, HomesEveryAxisOnItsSwitch) {
  const VehicleProfile p = test::paper_prototype();
  AvrBoardOptions o;
  o.homing_jumper = true;
  o.home_offset_steps = {300, 150, 500, 0};
  AvrBoard board(ROWPILOT_FIRMWARE_ELF, p, o);
  FrameHost host(board);
  host.run(0.2);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(board.steps(i), 0) << "axis " << i << " moved before any CONFIG";
  ASSERT_TRUE(configure(host, p));  // homing begins with the first CONFIG
  host.run(0.25);
  ASSERT_TRUE(host.last<Heartbeat>().has_value()) << "no HEARTBEAT while homing";
  auto t = host.last<Telemetry>();
  ASSERT_TRUE(t.has_value()) << "no TELEMETRY while homing";
  EXPECT_NE(t->faults & kFaultHoming, 0);
  Setpoint early;
  const std::uint16_t early_seq = host.next_seq();
  host.send(early);
  host.run(0.05);
  const auto nack = host.last<Nack>();
  ASSERT_TRUE(nack.has_value());
  EXPECT_EQ(nack->seq, early_seq);
  EXPECT_EQ(nack->reason, NackReason::not_now);
  for (int k = 0; k < 40 && (host.last<Telemetry>()->faults & kFaultHoming) != 0; ++k) host.run(0.1);
  host.run(0.1);
  t = host.last<Telemetry>();
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(t->faults & (kFaultHoming | kFaultNotHomed), 0) << "homing did not finish in " << board.time_s() << " s";
  std::array<std::int32_t, 4> home_at{};
  for (std::size_t i = 0; i < 4; ++i) {
    home_at[i] = board.steps(static_cast<int>(i));
    EXPECT_LE(home_at[i], -o.home_offset_steps[i]) << "axis " << i << ": not on its switch";
    EXPECT_GE(home_at[i], -o.home_offset_steps[i] - 1) << "axis " << i << ": past the switch's edge";
    EXPECT_EQ(t->angle_steps[i], 0) << "axis " << i;
  }
  host.send(link::to_wire_config(p, 200));  // a second CONFIG does not home again
  host.run(0.05);
  EXPECT_EQ(host.last<Telemetry>()->faults & kFaultHoming, 0);
  Setpoint sp;
  for (auto& a : sp.angle_steps) a = 400;
  sp.valid_ms = 0;
  for (int k = 0; k < 25; ++k) {
    host.send(sp);
    host.run(0.02);
  }
  t = host.last<Telemetry>();
  ASSERT_TRUE(t.has_value());
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(t->angle_steps[i], 400) << "axis " << i;
    EXPECT_EQ(board.steps(i), 400 + home_at[static_cast<std::size_t>(i)]) << "axis " << i;
  }

  AvrBoard unhomed(ROWPILOT_FIRMWARE_ELF, p, {false, {300, 150, 500, 0}});
  FrameHost host2(unhomed);
  ASSERT_TRUE(configure(host2, p));
  host2.run(0.1);
  const auto t2 = host2.last<Telemetry>();
  ASSERT_TRUE(t2.has_value());
  EXPECT_NE(t2->faults & kFaultNotHomed, 0);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(unhomed.steps(i), 0) << "axis " << i;
}

}  // namespace
}  // namespace rowpilot::firmware_sim

namespace rowpilot::firmware_sim {
namespace {

using namespace link::protocol;

// One host session, the same bytes at the same times, against the
// emulator (`rowpilot emulate --pty`: the firmware's core on the host) and
// against the real firmware on simavr, neither with home switches: the
// fault bits and status of their TELEMETRY go through the same states in
// the same order, each change within two TELEMETRY periods of the other's,
// and every TELEMETRY agrees with the other's of the same period or, next
// to a change, the one beside it (the board receives each frame at the
// line's pace, a few milliseconds after the emulator). The session: boot, CONFIG, a stream of SETPOINTs,
// a STOP, silence until the watchdog, a SETPOINT whose validity runs out,
// the watchdog again, HEARTBEATs (which do not clear it), a SETPOINT.
struct State {
  std::uint16_t faults = 0;
  std::uint8_t status = 0;
  std::uint32_t since_ms = 0;
  bool operator==(const State& o) const { return faults == o.faults && status == o.status; }
};

std::vector<State> changes(const std::vector<Telemetry>& telemetry) {
  std::vector<State> out;
  for (const Telemetry& t : telemetry) {
    const State s{t.faults, t.status, t.time_ms};
    if (out.empty() || !(out.back() == s)) out.push_back(s);
  }
  return out;
}

TEST(FirmwareInTheLoop, TheEmulatorReportsTheFaultsTheFirmwareReports) {
  const VehicleProfile p = test::paper_prototype();
  const FirmwareUnits units(p);
  std::vector<std::pair<std::uint32_t, Frame>> script;
  std::uint16_t seq = 0;
  const auto at = [&](std::uint32_t ms, const auto& m) { script.emplace_back(ms, to_frame(m, seq++)); };
  Setpoint sp;
  for (int i = 0; i < 4; ++i) sp.speed_counts_x16[i] = static_cast<std::int16_t>(units.speed_to_counts_per_tick_fixed(0.3));
  sp.valid_ms = 100;
  at(100, link::to_wire_config(p, 200));
  for (std::uint32_t t = 200; t < 600; t += 20) at(t, sp);
  at(600, Stop{StopReason::user});
  Setpoint brief = sp;
  brief.valid_ms = 50;
  at(1000, brief);
  for (std::uint32_t t = 1400; t < 1800; t += 100) at(t, Heartbeat{t});
  at(1800, sp);
  constexpr std::uint32_t kEndMs = 2100;

  const auto encoded = [](const Frame& f) {
    std::vector<std::uint8_t> w(kMaxEncoded);
    w.resize(encode(f, w.data(), w.size()));
    return w;
  };
  const auto telemetry_of = [](Decoder& d, const std::vector<std::uint8_t>& bytes, std::vector<Telemetry>& out) {
    for (std::uint8_t b : bytes) {
      Telemetry t;
      if (d.feed(b) == DecodeStatus::frame && parse(d.frame(), t)) out.push_back(t);
    }
  };

  std::vector<Telemetry> emulated;
  {
    firmware::FirmwareEmulator e(p, {}, 0);
    Decoder d;
    std::size_t next = 0;
    for (std::uint32_t t = 1; t <= kEndMs; ++t) {
      for (; next < script.size() && script[next].first == t; ++next) {
        const std::vector<std::uint8_t> w = encoded(script[next].second);
        e.receive(w.data(), w.size(), t);
      }
      e.advance(t);
      telemetry_of(d, e.take_output(), emulated);
    }
  }
  std::vector<Telemetry> real;
  {
    AvrBoard board(ROWPILOT_FIRMWARE_ELF, p);
    Decoder d;
    double now_ms = 0.0;
    for (const auto& [ms, frame] : script) {
      board.run_for((ms - now_ms) * 1e-3);
      now_ms = ms;
      const std::vector<std::uint8_t> w = encoded(frame);
      board.write_uart(w.data(), w.size());
      telemetry_of(d, board.take_uart_output(), real);
    }
    board.run_for((kEndMs - now_ms) * 1e-3);
    telemetry_of(d, board.take_uart_output(), real);
  }
  ASSERT_GT(emulated.size(), 90u);
  ASSERT_GT(real.size(), 90u);
  EXPECT_EQ(emulated.front().faults, kFaultConfig | kFaultNotHomed | kFaultWatchdog);
  const std::vector<State> a = changes(emulated), b = changes(real);
  const auto show = [](const std::vector<State>& v) {
    std::ostringstream o;
    for (const State& x : v) o << " " << x.since_ms << " ms: faults 0x" << std::hex << x.faults << " status 0x" << +x.status << std::dec;
    return o.str();
  };
  ASSERT_EQ(a.size(), b.size()) << "emulator:" << show(a) << "\nfirmware:" << show(b);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].faults, b[i].faults) << "state " << i << "\nemulator:" << show(a) << "\nfirmware:" << show(b);
    EXPECT_EQ(a[i].status, b[i].status) << "state " << i;
    EXPECT_NEAR(static_cast<double>(a[i].since_ms), static_cast<double>(b[i].since_ms), 40.0) << "state " << i;
  }
  // Every TELEMETRY, frame by frame (both send one each 20 ms from power-up):
  // the same faults and status, or, next to a change, those of the other's
  // frame before or after (a change seen one period apart).
  const std::size_t n = std::min(emulated.size(), real.size());
  for (std::size_t k = 0; k < n; ++k) {
    const auto same = [&](std::size_t j) { return j < n && emulated[k].faults == real[j].faults && emulated[k].status == real[j].status; };
    EXPECT_TRUE(same(k) || (k > 0 && same(k - 1)) || same(k + 1))
        << "TELEMETRY " << k << " at " << emulated[k].time_ms << " ms: the emulator's faults 0x" << std::hex << emulated[k].faults
        << ", the firmware's 0x" << real[k].faults << std::dec;
  }
  // What the session passes through: stopped, then the watchdog on top; the
  // validity running out, then the watchdog; "not homed" throughout.
  const auto has = [&](std::uint16_t faults) {
    return std::any_of(a.begin(), a.end(), [&](const State& s) { return s.faults == faults; });
  };
  EXPECT_TRUE(has(kFaultNotHomed | kFaultStopped));
  EXPECT_TRUE(has(kFaultNotHomed | kFaultStopped | kFaultWatchdog));
  EXPECT_TRUE(has(kFaultNotHomed | kFaultExpired));
  EXPECT_TRUE(has(kFaultNotHomed | kFaultExpired | kFaultWatchdog));
  for (const State& s : a) EXPECT_NE(s.faults & kFaultNotHomed, 0);
}

}  // namespace
}  // namespace rowpilot::firmware_sim
