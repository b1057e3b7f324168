#pragma once
// A firmware emulator: the Mega firmware's own core (firmware/core/: frame
// handling, watchdog and validity, CONFIG, the per-wheel PID on encoder
// counts, edge-timed speed at low speed, acceleration-limited step planning,
// TELEMETRY and HEARTBEAT) run on the host in simulated time, with the
// robot's actuators modelled around it as the simulated board models them:
// first-order motors driven by the PID's duty (the profile's time constant,
// full duty = the drive's speed limit) turning quadrature encoders, and the
// steppers following the planned step rate. Time is passed in:
// deterministic, and fast in tests. For the real binary on a simulated
// ATmega2560 see firmware/sim/ (rowpilot emulate --avr).

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "rowpilot/link/protocol/messages.hpp"
#include "rowpilot/link/serial_port.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::firmware {

struct EmulatorOptions {
  std::uint16_t watchdog_ms = 200;  // until a CONFIG changes it
  double telemetry_hz = 50.0;
  std::uint32_t heartbeat_period_ms = 1000;
  // Steering home switches: each closes this many steps on the negative side
  // of its axis's power-up position, and the firmware homes after its first
  // valid CONFIG (as the Mega does with its homing jumper closed). Unset: no
  // switches, as the Mega with the jumper open: the power-up position is
  // step 0 and TELEMETRY keeps fault bit 1 "not homed" (the firmware's core
  // decides every fault bit, here as on the board).
  std::optional<std::array<std::int32_t, 4>> home_switch_steps;
  // The emergency stop pressed at this time (ms since power-up) and held: the
  // firmware's E-stop input (docs/firmware.md). Unset: never pressed.
  std::optional<std::uint32_t> estop_at_ms;
};

class FirmwareEmulator {
 public:
  // Nothing moves until a valid CONFIG arrives, as on the Mega. Throws
  // rowpilot::Error (bad_input) for a profile whose units the wire cannot
  // carry (link::wire_units).
  FirmwareEmulator(const VehicleProfile& profile, const EmulatorOptions& options, std::uint32_t now_ms);
  ~FirmwareEmulator();
  FirmwareEmulator(FirmwareEmulator&&) noexcept;
  FirmwareEmulator& operator=(FirmwareEmulator&&) noexcept;

  // Bytes from the host, received at now_ms.
  void receive(const std::uint8_t* data, std::size_t n, std::uint32_t now_ms);
  // Advances the firmware and the actuator models to now_ms (1 ms steps).
  void advance(std::uint32_t now_ms);
  // The bytes queued for the host since the last call.
  [[nodiscard]] std::vector<std::uint8_t> take_output();

  // The modelled wheels' true speeds (counts per tick x 16) and steering positions (steps).
  [[nodiscard]] std::array<double, 4> wheel_speed_counts_x16() const noexcept;
  [[nodiscard]] std::array<double, 4> steering_steps() const noexcept;
  [[nodiscard]] std::uint16_t faults() const noexcept;
  // The emergency-stop input, pressed or released from now on (read at every control tick).
  void set_estop(bool pressed) noexcept;
  // Whether the firmware asserts the drivers' brake input.
  [[nodiscard]] bool brake() const noexcept;
  [[nodiscard]] std::uint16_t watchdog_ms() const noexcept;
  [[nodiscard]] std::uint32_t frames_received() const noexcept;
  [[nodiscard]] std::uint32_t decode_errors() const noexcept;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

// Serves `emulator` on the master side of `pty` in real time, its clock in
// milliseconds since `origin`, until `stop` is set or `duration_s` (when > 0)
// has passed. Output the host does not read is dropped once the pty's buffer
// is full, as the Mega's UART would drop it.
void serve(FirmwareEmulator& emulator, link::PseudoTerminal& pty, std::chrono::steady_clock::time_point origin,
           const std::atomic<bool>& stop, double duration_s = 0.0);

}  // namespace rowpilot::firmware
