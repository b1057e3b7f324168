// rowpilot emulate: the Mega firmware, emulated on a pseudo-terminal.

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "commands.hpp"
#include "output.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/firmware/emulator.hpp"
#include "rowpilot/link/serial_port.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"
#ifdef ROWPILOT_HAVE_FIRMWARE_SIM
#include "rowpilot/firmware_sim/avr_board.hpp"
#endif

namespace rowpilot::cli {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

struct EmulateOptions {
  bool pty = false;
  std::string avr_elf;
  std::string link_path;
  std::string vehicle_path;
  int watchdog_ms = 200;
  double telemetry_hz = 50.0;
  double duration_s = 0.0;
  std::vector<int> home_switch_steps;  // empty: no homing
  std::optional<double> estop_at_s;
};

std::optional<std::array<std::int32_t, 4>> home_switches(const EmulateOptions& o) {
  if (o.home_switch_steps.empty()) return std::nullopt;
  std::array<std::int32_t, 4> out{};
  for (std::size_t i = 0; i < 4; ++i) {
    const int v = o.home_switch_steps[i];
    if (v < 0 || v > 32767) {  // the firmware counts steps in 16 bits; beyond a turn homing never finds it
      throw_bad_input("--home-switches: axis " + std::to_string(i) + ": " + std::to_string(v) + " steps is outside [0, 32767]");
    }
    out[i] = v;
  }
  return out;
}

// The real firmware binary on simavr, its UART bridged to the pty, paced to
// real time (simavr runs faster than the 16 MHz chip; the host should see a
// board, not a burst).
void serve_avr(const EmulateOptions& o, const std::optional<std::array<std::int32_t, 4>>& home, const VehicleProfile& vehicle,
               link::PseudoTerminal& pty) {
#ifdef ROWPILOT_HAVE_FIRMWARE_SIM
  firmware_sim::AvrBoardOptions bo;
  if (home) bo.homing_jumper = true, bo.home_offset_steps = *home;
  firmware_sim::AvrBoard board(o.avr_elf, vehicle, bo);
  const int fd = pty.master_fd();
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
  const auto t0 = std::chrono::steady_clock::now();
  std::uint8_t buffer[256];
  while (!g_stop && (o.duration_s <= 0.0 || board.time_s() < o.duration_s)) {
    if (o.estop_at_s && board.time_s() >= *o.estop_at_s) board.set_estop(true);  // PL6 pulled low, and held
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n > 0) board.write_uart(buffer, static_cast<std::size_t>(n));
    board.run_for(0.001);
    const std::vector<std::uint8_t> out = board.take_uart_output();
    if (!out.empty()) (void)!::write(fd, out.data(), out.size());
    const auto due = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(board.time_s()));
    std::this_thread::sleep_until(due);
  }
  std::cerr << "simulated firmware: " << fixed(board.time_s(), 1) << " s\n";
#else
  (void)o, (void)home, (void)vehicle, (void)pty;  // --estop-at too: there is no board
  throw_bad_input("--avr: this rowpilot was built without simavr (libsimavr-dev) or avr-gcc");
#endif
}

int run_emulate(const EmulateOptions& o) {
  if (!o.pty) throw_bad_input("--pty is required (the emulator serves a pseudo-terminal)");
  check_watchdog_ms(o.watchdog_ms);
  if (!(o.telemetry_hz > 0.0 && o.telemetry_hz <= 1000.0)) throw_bad_input("--telemetry-hz must be in (0, 1000]");
  const std::optional<std::array<std::int32_t, 4>> home = home_switches(o);
  if (o.estop_at_s && !(*o.estop_at_s >= 0.0 && *o.estop_at_s <= 86400.0)) throw_bad_input("--estop-at must be in [0, 86400] s");
  const VehicleProfile vehicle = load_vehicle_profile(o.vehicle_path);
  link::PseudoTerminal pty = link::PseudoTerminal::open();
  if (!o.link_path.empty()) {
    std::error_code ec;
    std::filesystem::remove(o.link_path, ec);
    std::filesystem::create_symlink(pty.slave_path(), o.link_path, ec);
    if (ec) throw Error(ErrorKind::link, o.link_path + ": cannot create the link (" + ec.message() + ")");
  }
  std::cout << (o.link_path.empty() ? pty.slave_path() : o.link_path) << std::endl;
  std::cerr << "emulating the firmware of '" << vehicle.name << "' on " << pty.slave_path() << " (watchdog " << o.watchdog_ms
            << " ms, telemetry " << o.telemetry_hz << " Hz); Ctrl-C ends\n";

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  if (!o.avr_elf.empty()) {
    serve_avr(o, home, vehicle, pty);
    if (!o.link_path.empty()) std::filesystem::remove(o.link_path);
    return 0;
  }
  firmware::EmulatorOptions eo;
  eo.watchdog_ms = static_cast<std::uint16_t>(o.watchdog_ms);
  eo.telemetry_hz = o.telemetry_hz;
  eo.home_switch_steps = home;
  if (o.estop_at_s) eo.estop_at_ms = static_cast<std::uint32_t>(std::lround(*o.estop_at_s * 1000.0));
  firmware::FirmwareEmulator emulator(vehicle, eo, 0);
  firmware::serve(emulator, pty, std::chrono::steady_clock::now(), g_stop, o.duration_s);
  if (!o.link_path.empty()) std::filesystem::remove(o.link_path);
  std::cerr << "emulator: " << emulator.frames_received() << " frames received, " << emulator.decode_errors() << " rejected\n";
  return 0;
}

}  // namespace

Run add_emulate_command(CLI::App& app) {
  auto o = std::make_shared<EmulateOptions>();
  CLI::App* cmd = app.add_subcommand("emulate", "Emulate the Mega firmware on a pseudo-terminal (docs/protocol.md)");
  cmd->add_flag("--pty", o->pty, "Serve a pseudo-terminal; its path is printed on stdout")->required();
  cmd->add_option("--link", o->link_path, "Also make this path a symlink to the pseudo-terminal");
  cmd->add_option("--avr", o->avr_elf,
                  "Run this firmware ELF (build/<preset>/firmware/rowpilot_mega.elf) on a simulated ATmega2560 instead");
  cmd->add_option("--vehicle", o->vehicle_path, "Vehicle profile (PID gains, motor time constant, encoder, steering rate and acceleration)")
      ->required();
  cmd->add_option("--watchdog-ms", o->watchdog_ms,
                  "Watchdog until the first CONFIG sets the host's (20 to 2000 ms; nothing moves before a CONFIG)")
      ->capture_default_str();
  cmd->add_option("--telemetry-hz", o->telemetry_hz, "TELEMETRY rate")->capture_default_str();
  cmd->add_option("--duration", o->duration_s, "Stop after this many seconds (default: until Ctrl-C)");
  cmd->add_option(
         "--home-switches", o->home_switch_steps,
         "Model steering home switches FL,FR,RL,RR steps below each axis's power-up position; the firmware homes after the first CONFIG")
      ->expected(4)
      ->delimiter(',');
  cmd->add_option("--estop-at", o->estop_at_s, "Press the emergency stop this many seconds after power-up, and hold it");
  cmd->footer(
      "Nothing moves until the host's CONFIG is accepted (docs/protocol.md).\n"
      "Exit codes: 0 ok, 2 bad input, 4 the pseudo-terminal could not be made.");
  return [o] { return run_emulate(*o); };
}

}  // namespace rowpilot::cli
