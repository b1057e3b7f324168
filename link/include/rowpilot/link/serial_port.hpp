#pragma once
// A serial port (or the slave side of a pseudo-terminal) in raw 8N1 mode,
// with timeouts, through POSIX termios: the Mega's USB serial is a plain tty,
// and termios needs no dependency that Boost.Asio or libserialport would add
// for what is one file descriptor, poll() and a few flags.
//
// Errors are rowpilot::Error of kind link (exit code 4) naming the device.

#include <cstddef>
#include <cstdint>
#include <string>

namespace rowpilot::link {

class SerialPort {
 public:
  // Opens and configures the port. Opening a Mega's port raises DTR and resets
  // the board: wait for its first HEARTBEAT before streaming.
  static SerialPort open(const std::string& path, int baud = 115200);

  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  ~SerialPort();

  // Waits up to timeout_ms for data and returns what arrived (0 on timeout).
  std::size_t read(std::uint8_t* buffer, std::size_t capacity, int timeout_ms);
  // Writes everything or throws (a port that stays blocked for timeout_ms, or vanished).
  void write(const std::uint8_t* data, std::size_t n, int timeout_ms = 1000);

  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  [[nodiscard]] int fd() const noexcept { return fd_; }

 private:
  SerialPort(std::string path, int fd) : path_(std::move(path)), fd_(fd) {}
  std::string path_;
  int fd_ = -1;
};

// A pseudo-terminal pair for the firmware emulator and for tests: the master
// side is the "firmware", the slave path is what a host opens as its port.
class PseudoTerminal {
 public:
  static PseudoTerminal open();
  PseudoTerminal(PseudoTerminal&& other) noexcept;
  PseudoTerminal& operator=(PseudoTerminal&&) = delete;
  PseudoTerminal(const PseudoTerminal&) = delete;
  PseudoTerminal& operator=(const PseudoTerminal&) = delete;
  ~PseudoTerminal();

  [[nodiscard]] int master_fd() const noexcept { return master_; }
  [[nodiscard]] const std::string& slave_path() const noexcept { return slave_path_; }
  // Closes the master: the host side then sees the device vanish.
  void close_master() noexcept;

 private:
  PseudoTerminal(int master, std::string slave_path) : master_(master), slave_path_(std::move(slave_path)) {}
  int master_ = -1;
  std::string slave_path_;
  int slave_keepalive_ = -1;  // keeps the slave configured (raw) between host opens
};

}  // namespace rowpilot::link
