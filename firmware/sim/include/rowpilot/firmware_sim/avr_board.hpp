#pragma once
// The real firmware binary on a simulated ATmega2560 (simavr), with the
// robot's actuators modelled around it: the four motors driven by its PWM
// duty and direction pins (first-order, the profile's time constant, full
// duty = the drive's speed limit) turn the encoders, whose quadrature edges
// go back to its port B; the steppers' STEP and DIR pins are counted. Its
// UART0 is a byte stream in both directions. Time is simulated: run_for()
// executes that many seconds of the AVR's 16 MHz cycles. The steering home
// switches (PL0..PL3) close where each axis's home is, and the homing
// jumper (PL7) is set as the options say.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::firmware_sim {

struct AvrBoardOptions {
  bool homing_jumper = false;  // PL7 grounded: home switches fitted, the firmware homes after the first CONFIG
  // Where each axis's home switch closes: this many steps on the negative
  // side of its power-up position (0: it is at home already).
  std::array<std::int32_t, 4> home_offset_steps{};
};

class AvrBoard {
 public:
  // Throws rowpilot::Error (bad_input) naming the file when the ELF cannot be loaded.
  AvrBoard(const std::string& elf_path, const VehicleProfile& profile, const AvrBoardOptions& options = {});
  ~AvrBoard();
  AvrBoard(const AvrBoard&) = delete;
  AvrBoard& operator=(const AvrBoard&) = delete;

  // Bytes to the firmware's UART (delivered at the line's pace as it runs).
  void write_uart(const std::uint8_t* data, std::size_t n);
  // Bytes the firmware sent since the last call.
  [[nodiscard]] std::vector<std::uint8_t> take_uart_output();
  // Runs the simulated board for `seconds`. Throws rowpilot::Error (link)
  // if the firmware crashed or stopped.
  void run_for(double seconds);

  [[nodiscard]] double time_s() const noexcept;
  [[nodiscard]] double wheel_speed_mps(int wheel) const noexcept { return speed_[static_cast<std::size_t>(wheel)]; }
  [[nodiscard]] double duty(int wheel) const noexcept;
  // A wheel held (a stone, a rut): it does not turn whatever its duty.
  void set_wheel_blocked(int wheel, bool blocked) noexcept { blocked_[static_cast<std::size_t>(wheel)] = blocked; }
  // The emergency stop (PL6, to ground when pressed) from now on.
  void set_estop(bool pressed);
  // Whether the firmware drives the drivers' brake output (PL5) high.
  [[nodiscard]] bool brake() const noexcept;
  // STEP pulses counted (signed by DIR) since power-up.
  [[nodiscard]] std::int32_t steps(int axis) const noexcept { return steps_[static_cast<std::size_t>(axis)]; }

  struct State;  // simavr's side, for its callbacks

 private:
  std::unique_ptr<State> s_;
  VehicleProfile p_;
  std::array<double, 4> speed_{};
  std::array<double, 4> turn_counts_{};  // encoder counts as a real number
  std::array<std::int64_t, 4> edges_{};  // counts already signalled
  std::array<std::uint8_t, 4> lines_{};  // the A (bit 0) and B (bit 1) levels
  std::array<std::int32_t, 4> steps_{};
  std::array<bool, 4> blocked_{};
  AvrBoardOptions options_;
  std::uint8_t home_closed_ = 0;  // switch i closed: bit i
  void update_home_switches(bool force);
};

}  // namespace rowpilot::firmware_sim
