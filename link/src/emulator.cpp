#include "rowpilot/link/emulator.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace rowpilot::link {

using namespace protocol;

FirmwareEmulator::FirmwareEmulator(const VehicleProfile& p, const EmulatorOptions& o, std::uint32_t now_ms)
    : tau_s_(p.drive.motor_time_constant_s),
      steer_rate_steps_s_(p.steering.rate_max_radps * p.stepper.steps_per_rev * p.stepper.microsteps * p.stepper.gear_ratio /
                          (2.0 * std::numbers::pi)),
      options_(o),
      watchdog_ms_(o.watchdog_ms),
      now_ms_(now_ms),
      last_valid_rx_ms_(now_ms),
      next_telemetry_ms_(now_ms),
      next_heartbeat_ms_(now_ms),
      boot_ms_(now_ms) {}

void FirmwareEmulator::send(const Frame& f) {
  std::uint8_t wire[kMaxEncoded];
  const std::size_t n = encode(f, wire, sizeof wire);
  out_.insert(out_.end(), wire, wire + n);
}

std::vector<std::uint8_t> FirmwareEmulator::take_output() {
  std::vector<std::uint8_t> o;
  o.swap(out_);
  return o;
}

void FirmwareEmulator::stop_motors(std::uint16_t fault_bit) {
  speed_target_.fill(0.0);
  faults_ = static_cast<std::uint16_t>(faults_ | fault_bit);
  setpoint_expiry_ = false;
}

void FirmwareEmulator::receive(const std::uint8_t* data, std::size_t n, std::uint32_t now_ms) {
  advance(now_ms);
  for (std::size_t i = 0; i < n; ++i) {
    const DecodeStatus s = decoder_.feed(data[i]);
    switch (s) {
      case DecodeStatus::incomplete:
      case DecodeStatus::empty: break;
      case DecodeStatus::frame:
        ++frames_received_;
        handle(decoder_.frame(), now_ms);
        break;
      default: {
        ++decode_errors_;
        const ErrorCode code = error_code_of(s);
        auto& count = error_counts_[static_cast<std::size_t>(code)];
        if (count < 0xFFFF) ++count;
        send(to_frame(ErrorReport{code, count}, seq_++));
      }
    }
  }
}

void FirmwareEmulator::handle(const Frame& f, std::uint32_t now_ms) {
  last_rx_seq_ = f.seq;
  switch (f.type) {
    case FrameType::setpoint: {
      Setpoint s;
      if (!parse(f, s)) {
        send(to_frame(Nack{f.type, f.seq, NackReason::out_of_range}, seq_++));
        return;
      }
      last_valid_rx_ms_ = now_ms;
      for (std::size_t i = 0; i < 4; ++i) {
        speed_target_[i] = s.speed_counts_x16[i];
        steps_target_[i] = s.angle_steps[i];
      }
      setpoint_expiry_ = s.valid_ms != 0;
      setpoint_expires_ms_ = now_ms + s.valid_ms;
      faults_ = static_cast<std::uint16_t>(faults_ & ~(kFaultWatchdog | kFaultExpired | kFaultStopped));
      return;
    }
    case FrameType::heartbeat: last_valid_rx_ms_ = now_ms; return;
    case FrameType::stop: stop_motors(kFaultStopped); return;
    case FrameType::config: {
      Config c;
      if (!parse(f, c)) {
        send(to_frame(Nack{f.type, f.seq, NackReason::out_of_range}, seq_++));
        return;
      }
      watchdog_ms_ = c.watchdog_ms;
      if (c.steer_rate_steps_s > 0) steer_rate_steps_s_ = c.steer_rate_steps_s;
      faults_ = static_cast<std::uint16_t>(faults_ & ~kFaultConfig);
      send(to_frame(Ack{f.type, f.seq}, seq_++));
      return;
    }
    case FrameType::telemetry:
    case FrameType::ack:
    case FrameType::nack:
    case FrameType::error: send(to_frame(Nack{f.type, f.seq, NackReason::unsupported}, seq_++)); return;
  }
}

void FirmwareEmulator::advance(std::uint32_t now_ms) {
  // Integrate in 1 ms steps so that events (watchdog, telemetry) land on time.
  while (static_cast<std::int32_t>(now_ms - now_ms_) > 0) {
    ++now_ms_;
    if (now_ms_ - last_valid_rx_ms_ > watchdog_ms_ && (faults_ & kFaultWatchdog) == 0) stop_motors(kFaultWatchdog);
    if (setpoint_expiry_ && static_cast<std::int32_t>(now_ms_ - setpoint_expires_ms_) > 0) stop_motors(kFaultExpired);
    const double dt = 1e-3;
    const double alpha = 1.0 - std::exp(-dt / tau_s_);
    const double max_step = steer_rate_steps_s_ * dt;
    for (std::size_t i = 0; i < 4; ++i) {
      speed_[i] += alpha * (speed_target_[i] - speed_[i]);
      steps_[i] += std::clamp(steps_target_[i] - steps_[i], -max_step, max_step);
    }
    if (static_cast<std::int32_t>(now_ms_ - next_heartbeat_ms_) >= 0) {
      send(to_frame(Heartbeat{now_ms_ - boot_ms_}, seq_++));
      next_heartbeat_ms_ += options_.heartbeat_period_ms;
    }
    if (static_cast<std::int32_t>(now_ms_ - next_telemetry_ms_) >= 0) {
      Telemetry t;
      for (std::size_t i = 0; i < 4; ++i) {
        // The firmware counts whole encoder edges per tick.
        t.speed_counts_x16[i] = static_cast<std::int16_t>(std::lround(speed_[i] / 16.0) * 16);
        t.angle_steps[i] = static_cast<std::int16_t>(std::lround(steps_[i]));
      }
      t.faults = faults_;
      t.last_seq = last_rx_seq_;
      t.time_ms = now_ms_ - boot_ms_;
      send(to_frame(t, seq_++));
      next_telemetry_ms_ += static_cast<std::uint32_t>(std::lround(1000.0 / options_.telemetry_hz));
    }
  }
}

}  // namespace rowpilot::link
