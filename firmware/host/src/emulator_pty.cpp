#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include "rowpilot/firmware/emulator.hpp"

namespace rowpilot::firmware {

void serve(FirmwareEmulator& emulator, link::PseudoTerminal& pty, std::chrono::steady_clock::time_point origin,
           const std::atomic<bool>& stop, double duration_s) {
  const int fd = pty.master_fd();
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
  const auto now_ms = [&] {
    return static_cast<std::uint32_t>(
        std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - origin).count());
  };
  std::uint8_t buffer[256];
  while (!stop.load() && (duration_s <= 0.0 || now_ms() < duration_s * 1000.0)) {
    pollfd p{fd, POLLIN, 0};
    // 1 ms: the emulator's resolution; data wakes it at once.
    if (::poll(&p, 1, 1) > 0 && (p.revents & POLLIN) != 0) {
      const ssize_t n = ::read(fd, buffer, sizeof buffer);
      if (n > 0) emulator.receive(buffer, static_cast<std::size_t>(n), now_ms());
    }
    emulator.advance(now_ms());
    const std::vector<std::uint8_t> out = emulator.take_output();
    std::size_t done = 0;
    while (done < out.size()) {
      const ssize_t w = ::write(fd, out.data() + done, out.size() - done);
      if (w <= 0) break;  // full (nobody reads) or gone: dropped
      done += static_cast<std::size_t>(w);
    }
  }
}

}  // namespace rowpilot::firmware
