#pragma once
// The payloads of protocol version 2 (docs/protocol.md gives every field's
// offset, type, unit and range). Units are the firmware's
// (vehicle_model/firmware_units.hpp): steering in stepper steps from straight
// ahead (left is +), wheel speed in encoder counts per control tick times 16
// (signed, + rolls forward along the wheel's angle). Wheel order fl, fr, rl, rr.

#include "rowpilot/link/protocol/wire.hpp"

// Nested the C++11 way: avr-gcc 5 has no C++17 nested namespace definitions.
namespace rowpilot {
namespace link {
namespace protocol {

// The firmware runs its wheel-speed loop at this fixed rate, and wheel speeds
// on the wire are counts per one of its ticks. CONFIG carries the rate the
// host converts with, and the firmware refuses any other
// (link::to_wire_config refuses a profile whose control.tick_hz differs).
constexpr std::uint16_t kControlTickHz = 100;
constexpr std::uint16_t kControlTickMs = 1000 / kControlTickHz;

// A measured wheel rate above this many counts per tick (not x 16) is no
// wheel's: the firmware takes it for an encoder fault (TELEMETRY bit 3), so
// a vehicle's top speed must stay below it.
constexpr std::uint16_t kMaxPlausibleCountsPerTick = 1000;

// CONFIG's gains are unsigned Q0.16: the gain times 65536.
constexpr double kGainQ16Scale = 65536.0;
constexpr float gain_of_q16(std::uint16_t q) { return static_cast<float>(q) / static_cast<float>(kGainQ16Scale); }

enum class WireMode : std::uint8_t { counter_phase = 0, crab = 1, general = 2, pivot = 3, ackermann = 4, twist = 5 };

// Fault bits of TELEMETRY.
enum FaultBit : std::uint16_t {
  kFaultWatchdog = 1u << 0,  // no valid SETPOINT or HEARTBEAT within the watchdog time: motors stopped
  kFaultNotHomed = 1u << 1,  // steering not homed since power-up
  kFaultStall = 1u << 2,     // a wheel does not turn under full duty: motors stopped until a STOP
  kFaultEncoder = 1u << 3,   // implausible encoder: a rate no wheel reaches, or a wheel running away against its duty
  kFaultConfig = 1u << 4,    // running on defaults: no CONFIG accepted yet
  kFaultExpired = 1u << 5,   // the last SETPOINT's validity ran out: motors stopped
  kFaultStopped = 1u << 6,   // a STOP was received; the next SETPOINT clears it
  kFaultHoming = 1u << 7,    // the steering is homing: motors stopped, SETPOINTs refused (NACK not_now)
  kFaultEStop = 1u << 8,     // the emergency-stop input was pressed: drive cut, steering held, until released and a STOP
};

// TELEMETRY's status bits.
enum StatusBit : std::uint8_t {
  kStatusReceived = 1u << 0,    // a valid frame has come from the host since power-up (last_seq is its seq)
  kStatusEStopInput = 1u << 1,  // the emergency-stop input is pressed now
  kStatusBrake = 1u << 2,       // the motor drivers' brake input is asserted now
};

// CONFIG's ranges (docs/protocol.md); the firmware answers NACK out_of_range
// to a CONFIG outside them.
constexpr std::uint16_t kMinWatchdogMs = 20;
constexpr std::uint16_t kMaxWatchdogMs = 2000;
constexpr std::uint16_t kMaxSteerRateStepsS = 10000;  // what the step ISR can generate
// CONFIG flags.
enum ConfigFlag : std::uint8_t {
  kConfigDriverBrake = 1u << 0,  // the motor drivers have a brake input: cut the drive and assert it whenever the wheels must stop
};

struct Setpoint {
  WireMode mode = WireMode::counter_phase;
  std::int16_t angle_steps[4] = {};
  std::int16_t speed_counts_x16[4] = {};
  std::uint16_t valid_ms = 0;  // the firmware stops the wheels this long after receipt unless renewed
};

struct Telemetry {
  std::int16_t speed_counts_x16[4] = {};  // measured by the encoders
  std::int16_t angle_steps[4] = {};       // stepper positions
  std::uint16_t faults = 0;
  std::uint16_t last_seq = 0;         // sequence number of the last valid frame received (see kStatusReceived)
  std::uint32_t time_ms = 0;          // firmware clock since power-up
  std::uint8_t status = 0;            // StatusBit
  std::uint16_t stale_setpoints = 0;  // SETPOINTs dropped as older than the last applied one (saturating)
};

struct Heartbeat {
  std::uint32_t time_ms = 0;  // sender's clock
};

enum class StopReason : std::uint8_t { user = 0, end_of_plan = 1, error = 2, link_lost = 3 };
struct Stop {
  StopReason reason = StopReason::user;
};

struct Config {
  std::uint16_t kp_q16 = 0;                        // PWM duty (1 = full) per (count/tick) of speed error, times 65536
  std::uint16_t ki_q16 = 0;                        // the same per (count/tick x s) of integrated error
  std::uint16_t kd_q16 = 0;                        // the same per (count/tick / s) of error change
  std::uint8_t output_limit_pct = 100;             // 1 .. 100
  std::uint16_t watchdog_ms = 200;                 // kMinWatchdogMs .. kMaxWatchdogMs
  std::uint16_t steer_rate_steps_s = 0;            // 1 .. kMaxSteerRateStepsS
  std::uint16_t steer_accel_steps_s2 = 0;          // >= 1
  std::uint16_t control_tick_hz = kControlTickHz;  // must be the firmware's
  std::int16_t angle_min_steps[4] = {};            // each axis's steering range: min <= 0 <= max, min < max
  std::int16_t angle_max_steps[4] = {};
  std::int16_t home_offset_steps[4] = {};  // where each axis is at its home switch's edge, steps from straight ahead
  std::uint16_t brake_decel_x16 = 0;       // braking: counts per tick x 16 by which the speed setpoint falls per tick, >= 1
  std::uint8_t flags = 0;                  // ConfigFlag
};

struct Ack {
  FrameType type = FrameType::config;
  std::uint16_t seq = 0;
};

enum class NackReason : std::uint8_t { out_of_range = 0, not_now = 1, unsupported = 2 };
struct Nack {
  FrameType type = FrameType::config;
  std::uint16_t seq = 0;
  NackReason reason = NackReason::out_of_range;
};

enum class ErrorCode : std::uint8_t { crc = 0, framing = 1, length = 2, version = 3, type = 4, internal = 5 };
struct ErrorReport {
  ErrorCode code = ErrorCode::crc;
  std::uint16_t count = 0;  // how many of these since power-up (saturating)
};

// The ERROR code that reports a failed decode (DecodeStatus other than
// frame, incomplete or empty).
constexpr ErrorCode error_code_of(DecodeStatus s) {
  return s == DecodeStatus::bad_crc        ? ErrorCode::crc
         : s == DecodeStatus::bad_version  ? ErrorCode::version
         : s == DecodeStatus::unknown_type ? ErrorCode::type
         : s == DecodeStatus::bad_length   ? ErrorCode::length
                                           : ErrorCode::framing;
}

namespace detail {
constexpr Frame start(FrameType t, std::uint16_t seq) {
  Frame f;
  f.type = t;
  f.seq = seq;
  f.length = static_cast<std::uint8_t>(payload_size(t));
  return f;
}
}  // namespace detail

constexpr Frame to_frame(const Setpoint& m, std::uint16_t seq) {
  Frame f = detail::start(FrameType::setpoint, seq);
  f.payload[0] = static_cast<std::uint8_t>(m.mode);
  for (int i = 0; i < 4; ++i) put_i16(f.payload + 1 + 2 * i, m.angle_steps[i]);
  for (int i = 0; i < 4; ++i) put_i16(f.payload + 9 + 2 * i, m.speed_counts_x16[i]);
  put_u16(f.payload + 17, m.valid_ms);
  return f;
}
constexpr Frame to_frame(const Telemetry& m, std::uint16_t seq) {
  Frame f = detail::start(FrameType::telemetry, seq);
  for (int i = 0; i < 4; ++i) put_i16(f.payload + 2 * i, m.speed_counts_x16[i]);
  for (int i = 0; i < 4; ++i) put_i16(f.payload + 8 + 2 * i, m.angle_steps[i]);
  put_u16(f.payload + 16, m.faults);
  put_u16(f.payload + 18, m.last_seq);
  put_u32(f.payload + 20, m.time_ms);
  f.payload[24] = m.status;
  put_u16(f.payload + 25, m.stale_setpoints);
  return f;
}
constexpr Frame to_frame(const Heartbeat& m, std::uint16_t seq) {
  Frame f = detail::start(FrameType::heartbeat, seq);
  put_u32(f.payload, m.time_ms);
  return f;
}
constexpr Frame to_frame(const Stop& m, std::uint16_t seq) {
  Frame f = detail::start(FrameType::stop, seq);
  f.payload[0] = static_cast<std::uint8_t>(m.reason);
  return f;
}
constexpr Frame to_frame(const Config& m, std::uint16_t seq) {
  Frame f = detail::start(FrameType::config, seq);
  put_u16(f.payload + 0, m.kp_q16);
  put_u16(f.payload + 2, m.ki_q16);
  put_u16(f.payload + 4, m.kd_q16);
  f.payload[6] = m.output_limit_pct;
  put_u16(f.payload + 7, m.watchdog_ms);
  put_u16(f.payload + 9, m.steer_rate_steps_s);
  put_u16(f.payload + 11, m.steer_accel_steps_s2);
  put_u16(f.payload + 13, m.control_tick_hz);
  for (int i = 0; i < 4; ++i) put_i16(f.payload + 15 + 2 * i, m.angle_min_steps[i]);
  for (int i = 0; i < 4; ++i) put_i16(f.payload + 23 + 2 * i, m.angle_max_steps[i]);
  for (int i = 0; i < 4; ++i) put_i16(f.payload + 31 + 2 * i, m.home_offset_steps[i]);
  put_u16(f.payload + 39, m.brake_decel_x16);
  f.payload[41] = m.flags;
  return f;
}
constexpr Frame to_frame(const Ack& m, std::uint16_t seq) {
  Frame f = detail::start(FrameType::ack, seq);
  f.payload[0] = static_cast<std::uint8_t>(m.type);
  put_u16(f.payload + 1, m.seq);
  return f;
}
constexpr Frame to_frame(const Nack& m, std::uint16_t seq) {
  Frame f = detail::start(FrameType::nack, seq);
  f.payload[0] = static_cast<std::uint8_t>(m.type);
  put_u16(f.payload + 1, m.seq);
  f.payload[3] = static_cast<std::uint8_t>(m.reason);
  return f;
}
constexpr Frame to_frame(const ErrorReport& m, std::uint16_t seq) {
  Frame f = detail::start(FrameType::error, seq);
  f.payload[0] = static_cast<std::uint8_t>(m.code);
  put_u16(f.payload + 1, m.count);
  return f;
}

// Each parse returns false when the frame is of another type or a field is out
// of its range (the caller answers NACK or ERROR); `out` is then unchanged.
constexpr bool parse(const Frame& f, Setpoint& out) {
  if (f.type != FrameType::setpoint || f.payload[0] > static_cast<std::uint8_t>(WireMode::twist)) return false;
  out.mode = static_cast<WireMode>(f.payload[0]);
  for (int i = 0; i < 4; ++i) out.angle_steps[i] = get_i16(f.payload + 1 + 2 * i);
  for (int i = 0; i < 4; ++i) out.speed_counts_x16[i] = get_i16(f.payload + 9 + 2 * i);
  out.valid_ms = get_u16(f.payload + 17);
  return true;
}
constexpr bool parse(const Frame& f, Telemetry& out) {
  if (f.type != FrameType::telemetry) return false;
  for (int i = 0; i < 4; ++i) out.speed_counts_x16[i] = get_i16(f.payload + 2 * i);
  for (int i = 0; i < 4; ++i) out.angle_steps[i] = get_i16(f.payload + 8 + 2 * i);
  out.faults = get_u16(f.payload + 16);
  out.last_seq = get_u16(f.payload + 18);
  out.time_ms = get_u32(f.payload + 20);
  out.status = f.payload[24];
  out.stale_setpoints = get_u16(f.payload + 25);
  return true;
}
constexpr bool parse(const Frame& f, Heartbeat& out) {
  if (f.type != FrameType::heartbeat) return false;
  out.time_ms = get_u32(f.payload);
  return true;
}
constexpr bool parse(const Frame& f, Stop& out) {
  if (f.type != FrameType::stop || f.payload[0] > static_cast<std::uint8_t>(StopReason::link_lost)) return false;
  out.reason = static_cast<StopReason>(f.payload[0]);
  return true;
}
// A CONFIG within every documented range (see Config); `out` unchanged otherwise.
constexpr bool parse(const Frame& f, Config& out) {
  if (f.type != FrameType::config) return false;
  Config c;
  c.kp_q16 = get_u16(f.payload + 0);
  c.ki_q16 = get_u16(f.payload + 2);
  c.kd_q16 = get_u16(f.payload + 4);
  c.output_limit_pct = f.payload[6];
  c.watchdog_ms = get_u16(f.payload + 7);
  c.steer_rate_steps_s = get_u16(f.payload + 9);
  c.steer_accel_steps_s2 = get_u16(f.payload + 11);
  c.control_tick_hz = get_u16(f.payload + 13);
  for (int i = 0; i < 4; ++i) {
    c.angle_min_steps[i] = get_i16(f.payload + 15 + 2 * i);
    c.angle_max_steps[i] = get_i16(f.payload + 23 + 2 * i);
    c.home_offset_steps[i] = get_i16(f.payload + 31 + 2 * i);
    if (!(c.angle_min_steps[i] <= 0 && c.angle_max_steps[i] >= 0 && c.angle_min_steps[i] < c.angle_max_steps[i])) return false;
  }
  c.brake_decel_x16 = get_u16(f.payload + 39);
  c.flags = f.payload[41];
  if (c.output_limit_pct < 1 || c.output_limit_pct > 100) return false;
  if (c.watchdog_ms < kMinWatchdogMs || c.watchdog_ms > kMaxWatchdogMs) return false;
  if (c.steer_rate_steps_s < 1 || c.steer_rate_steps_s > kMaxSteerRateStepsS || c.steer_accel_steps_s2 < 1) return false;
  if (c.control_tick_hz != kControlTickHz || c.brake_decel_x16 < 1) return false;
  if ((c.flags & ~kConfigDriverBrake) != 0) return false;
  out = c;
  return true;
}
constexpr bool parse(const Frame& f, Ack& out) {
  if (f.type != FrameType::ack || !known_type(f.payload[0])) return false;
  out.type = static_cast<FrameType>(f.payload[0]);
  out.seq = get_u16(f.payload + 1);
  return true;
}
constexpr bool parse(const Frame& f, Nack& out) {
  if (f.type != FrameType::nack || !known_type(f.payload[0]) || f.payload[3] > static_cast<std::uint8_t>(NackReason::unsupported)) {
    return false;
  }
  out.type = static_cast<FrameType>(f.payload[0]);
  out.seq = get_u16(f.payload + 1);
  out.reason = static_cast<NackReason>(f.payload[3]);
  return true;
}
constexpr bool parse(const Frame& f, ErrorReport& out) {
  if (f.type != FrameType::error || f.payload[0] > static_cast<std::uint8_t>(ErrorCode::internal)) return false;
  out.code = static_cast<ErrorCode>(f.payload[0]);
  out.count = get_u16(f.payload + 1);
  return true;
}

}  // namespace protocol
}  // namespace link
}  // namespace rowpilot
