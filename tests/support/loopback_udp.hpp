#pragma once
// A UDP sender to a port on this machine's loopback address: what the
// input tests send their datagrams with.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdint>
#include <string_view>

namespace rowpilot::test {

class LoopbackUdp {
 public:
  explicit LoopbackUdp(int port) : fd_(::socket(AF_INET, SOCK_DGRAM, 0)) {
    to_.sin_family = AF_INET;
    to_.sin_port = htons(static_cast<std::uint16_t>(port));
    ::inet_pton(AF_INET, "127.0.0.1", &to_.sin_addr);
  }
  ~LoopbackUdp() {
    if (fd_ >= 0) ::close(fd_);
  }
  LoopbackUdp(const LoopbackUdp&) = delete;
  LoopbackUdp& operator=(const LoopbackUdp&) = delete;

  // Whether the whole datagram went out.
  bool send(std::string_view datagram) const {
    return fd_ >= 0 && ::sendto(fd_, datagram.data(), datagram.size(), 0, reinterpret_cast<const sockaddr*>(&to_), sizeof to_) ==
                           static_cast<ssize_t>(datagram.size());
  }

 private:
  int fd_;
  sockaddr_in to_{};
};

}  // namespace rowpilot::test
