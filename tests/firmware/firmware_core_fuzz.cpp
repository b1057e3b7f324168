// libFuzzer target for the firmware core (built with clang by
// scripts/test.sh and run for a bounded time): the input is a script of
// what the Mega's main loop sees (bytes from the UART, whole frames with
// fuzzed fields, time passing, encoder counts at the control tick, the E-stop
// input), and after every step the invariants a robot's last line of defence
// must keep are checked:
//  - nothing moves before a CONFIG is accepted (no duty, no steps);
//  - no steering target outside the range of the CONFIG in force (but for
//    an axis held where it stands);
//  - no wheel commanded once the watchdog time has passed without a frame
//    that could feed it;
//  - no drive and no steering while the E-stop fault is set;
//  - every duty within [-1, 1]; and no crash, overflow or undefined behaviour.

#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "firmware_core.hpp"

using namespace rowpilot::link::protocol;
using rowpilot::firmware::Core;

namespace {

struct Script {
  const std::uint8_t* data;
  std::size_t size, at = 0;
  bool done() const { return at >= size; }
  std::uint8_t u8() { return at < size ? data[at++] : 0; }
  std::uint16_t u16() { return static_cast<std::uint16_t>(u8() | (u8() << 8)); }
};

void check(bool ok) {
  if (!ok) std::abort();
}

void feed(Core& core, const Frame& f, std::uint32_t now) {
  std::uint8_t wire[kMaxEncoded];
  const std::size_t n = encode(f, wire, sizeof wire);
  for (std::size_t i = 0; i < n; ++i) core.receive(wire[i], now);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Core core;
  Script in{data, size};
  std::uint32_t now = 0, last_feed = 0;
  std::int32_t positions[4] = {};
  bool estop = false;
  std::uint8_t sink;
  while (!in.done()) {
    const std::uint8_t op = in.u8();
    switch (op % 8) {
      case 0: {  // raw bytes
        const std::uint8_t n = in.u8();
        for (std::uint8_t k = 0; k < n && !in.done(); ++k) core.receive(in.u8(), now);
        break;
      }
      case 1: {  // a SETPOINT with fuzzed fields
        Setpoint s;
        s.mode = static_cast<WireMode>(in.u8() % 7);
        for (int i = 0; i < 4; ++i) s.angle_steps[i] = static_cast<std::int16_t>(in.u16());
        for (int i = 0; i < 4; ++i) s.speed_counts_x16[i] = static_cast<std::int16_t>(in.u16());
        s.valid_ms = in.u16();
        feed(core, to_frame(s, in.u16()), now);
        last_feed = now;
        break;
      }
      case 2: {  // a CONFIG, mostly valid
        Config c;
        c.kp_q16 = in.u16(), c.ki_q16 = in.u16(), c.kd_q16 = in.u16();
        c.output_limit_pct = static_cast<std::uint8_t>(in.u8() % 102);
        c.watchdog_ms = static_cast<std::uint16_t>(in.u16() % 2100);
        c.steer_rate_steps_s = static_cast<std::uint16_t>(in.u16() % 10100);
        c.steer_accel_steps_s2 = in.u16();
        c.control_tick_hz = (in.u8() & 7) == 0 ? in.u16() : kControlTickHz;
        for (int i = 0; i < 4; ++i) {
          c.angle_min_steps[i] = static_cast<std::int16_t>(-static_cast<int>(in.u16() % 9000));
          c.angle_max_steps[i] = static_cast<std::int16_t>(in.u16() % 9000);
          c.home_offset_steps[i] = static_cast<std::int16_t>(in.u16());
        }
        c.brake_decel_x16 = in.u16();
        c.flags = static_cast<std::uint8_t>(in.u8() & 3);
        feed(core, to_frame(c, in.u16()), now);
        break;
      }
      case 3:
        feed(core, to_frame(Heartbeat{now}, in.u16()), now), last_feed = now;
        break;
      case 4: {
        Frame f = to_frame(Stop{StopReason::user}, in.u16());
        f.payload[0] = in.u8();
        feed(core, f, now);
        break;
      }
      case 5:
        estop = (in.u8() & 1) != 0;
        break;
      case 6:  // time passes
        now += 1u + in.u8();
        break;
      default: {  // a control tick with fuzzed encoder counts, then the step planning
        float counts[4];
        for (int i = 0; i < 4; ++i) counts[i] = static_cast<float>(static_cast<std::int16_t>(in.u16())) / 16.0f;
        core.set_estop(estop, positions);
        core.control_tick(counts);
        std::int32_t inc[4];
        core.plan_steppers(positions, 0, 4e-3f, 20000.0f, inc);
        for (int i = 0; i < 4; ++i) {
          check(core.duty(i) >= -1.0f && core.duty(i) <= 1.0f);
          if (!core.configured()) check(core.duty(i) == 0.0f && inc[i] == 0);
          if ((core.faults() & kFaultEStop) != 0) check(core.duty(i) == 0.0f && inc[i] == 0);
          // The axis moves toward its target by what 4 ms at the planned rate give.
          const std::int32_t steps = static_cast<std::int32_t>((inc[i] < 0 ? -inc[i] : inc[i]) / 65536.0f * 20000.0f * 4e-3f);
          const std::int32_t to_go = core.steer_target(i) - positions[i];
          positions[i] += to_go > 0 ? (steps < to_go ? steps : to_go) : (steps < -to_go ? -steps : to_go);
        }
        break;
      }
    }
    core.poll(now);
    while (core.take_output(sink)) {
    }
    for (int i = 0; i < 4; ++i) {
      // Aimed within the range, or held where the axis stands (an E-stop
      // catching an axis still on its way back into a range a CONFIG narrowed).
      const bool in_range = core.steer_target(i) >= core.angle_min(i) && core.steer_target(i) <= core.angle_max(i);
      if (core.configured() && !core.homing()) check(in_range || core.steer_target(i) == positions[i]);
      if (now - last_feed > core.watchdog_ms()) check(core.speed_setpoint_x16(i) == 0 && core.stopped());
    }
  }
  return 0;
}
