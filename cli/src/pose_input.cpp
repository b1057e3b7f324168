#include "pose_input.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>

#include "rowpilot/core/error.hpp"

namespace rowpilot::cli {

std::optional<Pose2> parse_pose_datagram(const std::string& text) {
  std::istringstream in(text);
  Pose2 p;
  std::string rest;
  if (!(in >> p.x_m >> p.y_m >> p.yaw_rad) || (in >> rest)) return std::nullopt;
  if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.yaw_rad) || std::abs(p.yaw_rad) > 2.0 * kPi) return std::nullopt;
  p.yaw_rad = wrap_to_pi(p.yaw_rad);
  return p;
}

UdpPoseInput::UdpPoseInput(const std::string& host, int port) : port_(port) {
  if (port < 1 || port > 65535) throw_bad_input("--pose-udp: port " + std::to_string(port) + " is not in [1, 65535]");
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  if (::inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1) throw_bad_input("--pose-udp: '" + host + "' is not an IPv4 address");
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw Error(ErrorKind::link, std::string("pose input: socket: ") + std::strerror(errno));
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    throw Error(ErrorKind::link, "pose input: cannot bind UDP " + host + ":" + std::to_string(port) + ": " + std::strerror(e));
  }
}

UdpPoseInput::~UdpPoseInput() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<Pose2> UdpPoseInput::poll() {
  std::optional<Pose2> newest;
  char buf[256];
  for (;;) {
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n < 0) break;  // EAGAIN: drained (any other error: nothing to read either)
    ++received_;
    const auto p = static_cast<std::size_t>(n) < sizeof buf ? parse_pose_datagram(std::string(buf, static_cast<std::size_t>(n))) : std::nullopt;
    if (p) newest = p;
    else ++rejected_;
  }
  return newest;
}

}  // namespace rowpilot::cli
