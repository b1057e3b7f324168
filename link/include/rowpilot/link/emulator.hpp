#pragma once
// A firmware emulator: what the Mega firmware does, on the host, in simulated
// time. It decodes the host's frames, answers CONFIG with ACK or NACK, drives
// each wheel toward its setpoint through a first-order motor response (the
// profile's motor_time_constant_s, standing in for the closed PID loop),
// steps the steering toward its setpoint at the configured rate, enforces the
// watchdog and the setpoints' validity, and sends TELEMETRY at a fixed rate
// with speeds quantised to whole encoder counts per tick, as the firmware
// measures them. Time is passed in: deterministic, and fast in tests.

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <vector>

#include "rowpilot/link/protocol/messages.hpp"
#include "rowpilot/link/serial_port.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::link {

struct EmulatorOptions {
  std::uint16_t watchdog_ms = 200;  // until a CONFIG changes it
  double telemetry_hz = 50.0;
  std::uint32_t heartbeat_period_ms = 1000;
};

class FirmwareEmulator {
 public:
  FirmwareEmulator(const VehicleProfile& profile, const EmulatorOptions& options, std::uint32_t now_ms);

  // Bytes from the host, received at now_ms.
  void receive(const std::uint8_t* data, std::size_t n, std::uint32_t now_ms);
  // Advances the motor and steering model to now_ms and queues due TELEMETRY and HEARTBEAT frames.
  void advance(std::uint32_t now_ms);
  // The bytes queued for the host since the last call.
  [[nodiscard]] std::vector<std::uint8_t> take_output();

  [[nodiscard]] const std::array<double, 4>& wheel_speed_counts_x16() const noexcept { return speed_; }
  [[nodiscard]] const std::array<double, 4>& steering_steps() const noexcept { return steps_; }
  [[nodiscard]] std::uint16_t faults() const noexcept { return faults_; }
  [[nodiscard]] std::uint16_t watchdog_ms() const noexcept { return watchdog_ms_; }
  [[nodiscard]] std::uint32_t frames_received() const noexcept { return frames_received_; }
  [[nodiscard]] std::uint32_t decode_errors() const noexcept { return decode_errors_; }

 private:
  void handle(const protocol::Frame& f, std::uint32_t now_ms);
  void send(const protocol::Frame& f);
  void stop_motors(std::uint16_t fault_bit);

  double tau_s_;
  double steer_rate_steps_s_;
  EmulatorOptions options_;
  std::uint16_t watchdog_ms_;
  protocol::Decoder decoder_;
  std::vector<std::uint8_t> out_;
  std::uint16_t seq_ = 0;
  std::uint16_t last_rx_seq_ = 0;
  std::uint32_t now_ms_;
  std::uint32_t last_valid_rx_ms_;
  std::uint32_t setpoint_expires_ms_ = 0;
  bool setpoint_expiry_ = false;
  std::uint32_t next_telemetry_ms_;
  std::uint32_t next_heartbeat_ms_;
  std::uint32_t boot_ms_;
  std::array<double, 4> speed_{};         // counts per tick x 16
  std::array<double, 4> speed_target_{};
  std::array<double, 4> steps_{};
  std::array<double, 4> steps_target_{};
  std::uint16_t faults_ = protocol::kFaultConfig;
  std::uint32_t frames_received_ = 0;
  std::uint32_t decode_errors_ = 0;
  std::array<std::uint16_t, 6> error_counts_{};
};

// Serves `emulator` on the master side of `pty` in real time, its clock in
// milliseconds since `origin`, until `stop` is set or `duration_s` (when > 0)
// has passed. Output the host does not read is dropped once the pty's buffer
// is full, as the Mega's UART would drop it.
void serve(FirmwareEmulator& emulator, PseudoTerminal& pty, std::chrono::steady_clock::time_point origin,
           const std::atomic<bool>& stop, double duration_s = 0.0);

}  // namespace rowpilot::link
