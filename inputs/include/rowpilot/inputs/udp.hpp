#pragma once
// A UDP socket bound for one input channel, read without blocking: what the
// pose and obstacle inputs receive on.

#include <cstddef>
#include <functional>
#include <string>
#include <string_view>

namespace rowpilot::inputs {

class UdpSocket {
 public:
  // Binds `host` (an IPv4 address) at `port`; `what` names the channel in
  // errors ("pose input"). Throws rowpilot::Error (bad_input) for an
  // address or port that is not one, (link) when it cannot be bound.
  UdpSocket(const std::string& host, int port, std::string_view what);
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  // Hands every datagram waiting (up to 2048 bytes each) to `take`, in the
  // order they came; returns how many.
  std::size_t drain(const std::function<void(std::string_view)>& take);
  [[nodiscard]] int port() const noexcept { return port_; }

 private:
  int fd_ = -1;
  int port_ = 0;
};

}  // namespace rowpilot::inputs
