#include "rowpilot/link/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "rowpilot/core/error.hpp"

namespace rowpilot::link {
namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw Error(ErrorKind::link, path + ": " + what + " (" + std::strerror(errno) + ")");
}

speed_t speed_of(int baud, const std::string& path) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 500000:
      return B500000;
    case 1000000:
      return B1000000;
    default:
      throw Error(ErrorKind::bad_input, path + ": unsupported baud rate " + std::to_string(baud));
  }
}

void make_raw(int fd, speed_t speed, const std::string& path) {
  termios t{};
  if (::tcgetattr(fd, &t) != 0) fail(path, "not a terminal");
  ::cfmakeraw(&t);
  t.c_cflag |= CLOCAL | CREAD;
  t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS);  // 8N1, no flow control
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  ::cfsetispeed(&t, speed);
  ::cfsetospeed(&t, speed);
  if (::tcsetattr(fd, TCSANOW, &t) != 0) fail(path, "cannot configure the port");
}

}  // namespace

SerialPort SerialPort::open(const std::string& path, int baud) {
  const speed_t speed = speed_of(baud, path);
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) fail(path, "cannot open the port");
  SerialPort port(path, fd);
  make_raw(fd, speed, path);
  ::tcflush(fd, TCIOFLUSH);
  return port;
}

SerialPort::SerialPort(SerialPort&& other) noexcept : path_(std::move(other.path_)), fd_(std::exchange(other.fd_, -1)) {}

SerialPort& SerialPort::operator=(SerialPort&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(other.path_);
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

SerialPort::~SerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

std::size_t SerialPort::read(std::uint8_t* buffer, std::size_t capacity, int timeout_ms) {
  pollfd p{fd_, POLLIN, 0};
  const int r = ::poll(&p, 1, timeout_ms);
  if (r < 0) {
    if (errno == EINTR) return 0;
    fail(path_, "poll failed");
  }
  if (r == 0) return 0;
  if ((p.revents & (POLLERR | POLLNVAL)) != 0 || ((p.revents & POLLHUP) != 0 && (p.revents & POLLIN) == 0)) {
    errno = EIO;
    fail(path_, "the device is gone");
  }
  const ssize_t n = ::read(fd_, buffer, capacity);
  if (n < 0) {
    if (errno == EAGAIN || errno == EINTR) return 0;
    fail(path_, "read failed: the device is gone");
  }
  return static_cast<std::size_t>(n);
}

void SerialPort::write(const std::uint8_t* data, std::size_t n, int timeout_ms) {
  std::size_t done = 0;
  while (done < n) {
    const ssize_t w = ::write(fd_, data + done, n - done);
    if (w > 0) {
      done += static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno != EAGAIN && errno != EINTR) fail(path_, "write failed: the device is gone");
    pollfd p{fd_, POLLOUT, 0};
    const int r = ::poll(&p, 1, timeout_ms);
    if (r == 0) {
      errno = ETIMEDOUT;
      fail(path_, "write timed out");
    }
    if (r < 0 && errno != EINTR) fail(path_, "poll failed");
  }
}

PseudoTerminal PseudoTerminal::open() {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (master < 0) fail("/dev/ptmx", "cannot create a pseudo-terminal");
  if (::grantpt(master) != 0 || ::unlockpt(master) != 0) {
    ::close(master);
    fail("/dev/ptmx", "cannot unlock the pseudo-terminal");
  }
  char name[128];
  if (::ptsname_r(master, name, sizeof name) != 0) {
    ::close(master);
    fail("/dev/ptmx", "no slave name");
  }
  PseudoTerminal pty(master, name);
  // Raw mode on the slave (echo and line editing would corrupt frames); an
  // open slave descriptor keeps the settings and the master readable.
  pty.slave_keepalive_ = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (pty.slave_keepalive_ < 0) fail(name, "cannot open the pseudo-terminal's slave");
  make_raw(pty.slave_keepalive_, B115200, name);
  return pty;
}

PseudoTerminal::PseudoTerminal(PseudoTerminal&& other) noexcept
    : master_(std::exchange(other.master_, -1)),
      slave_path_(std::move(other.slave_path_)),
      slave_keepalive_(std::exchange(other.slave_keepalive_, -1)) {}

void PseudoTerminal::close_master() noexcept {
  if (master_ >= 0) ::close(master_);
  master_ = -1;
  if (slave_keepalive_ >= 0) ::close(slave_keepalive_);
  slave_keepalive_ = -1;
}

PseudoTerminal::~PseudoTerminal() { close_master(); }

}  // namespace rowpilot::link
