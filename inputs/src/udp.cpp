#include "rowpilot/inputs/udp.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>

#include "rowpilot/core/error.hpp"

namespace rowpilot::inputs {

UdpSocket::UdpSocket(const std::string& host, int port, std::string_view what) : port_(port) {
  const std::string who(what);
  if (port < 1 || port > 65535) throw_bad_input(who + ": port " + std::to_string(port) + " is not in [1, 65535]");
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  if (::inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1) throw_bad_input(who + ": '" + host + "' is not an IPv4 address");
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw Error(ErrorKind::link, who + ": socket: " + std::strerror(errno));
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    throw Error(ErrorKind::link, who + ": cannot bind UDP " + host + ":" + std::to_string(port) + ": " + std::strerror(e));
  }
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

std::size_t UdpSocket::drain(const std::function<void(std::string_view)>& take) {
  std::size_t n = 0;
  char buf[2048];
  for (;;) {
    const ssize_t got = ::recv(fd_, buf, sizeof buf, 0);
    if (got < 0) break;  // EAGAIN: drained (any other error: nothing to read either)
    ++n;
    take(std::string_view(buf, static_cast<std::size_t>(got)));
  }
  return n;
}

}  // namespace rowpilot::inputs
