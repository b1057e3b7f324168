#pragma once
// The host's side of a simulated board's UART in frames: what the tests and
// the benchmark use to talk the wire protocol to the firmware in simavr.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "rowpilot/firmware_sim/avr_board.hpp"
#include "rowpilot/link/protocol/messages.hpp"

namespace rowpilot::firmware_sim {

class FrameHost {
 public:
  explicit FrameHost(AvrBoard& board) : board_(board) {}

  // Sends message `m` (SETPOINT, CONFIG, ...) with the next sequence number.
  template <typename M>
  void send(const M& m) {
    const link::protocol::Frame f = link::protocol::to_frame(m, seq_++);
    std::uint8_t w[link::protocol::kMaxEncoded];
    board_.write_uart(w, link::protocol::encode(f, w, sizeof w));
  }
  // Runs the board for `seconds` and decodes what it sent.
  void run(double seconds) {
    board_.run_for(seconds);
    for (std::uint8_t b : board_.take_uart_output()) {
      if (decoder_.feed(b) == link::protocol::DecodeStatus::frame) received_.push_back(decoder_.frame());
    }
  }
  // The newest received message of type M.
  template <typename M>
  [[nodiscard]] std::optional<M> last() const {
    for (auto it = received_.rbegin(); it != received_.rend(); ++it) {
      M m;
      if (link::protocol::parse(*it, m)) return m;
    }
    return std::nullopt;
  }
  // Every message of type M received from frame `from` on.
  template <typename M>
  [[nodiscard]] std::vector<M> all_since(std::size_t from) const {
    std::vector<M> out;
    for (std::size_t k = from; k < received_.size(); ++k) {
      M m;
      if (link::protocol::parse(received_[k], m)) out.push_back(m);
    }
    return out;
  }
  [[nodiscard]] const std::vector<link::protocol::Frame>& received() const noexcept { return received_; }
  // The sequence number the next frame gets.
  [[nodiscard]] std::uint16_t next_seq() const noexcept { return seq_; }
  AvrBoard& board() noexcept { return board_; }

 private:
  AvrBoard& board_;
  link::protocol::Decoder decoder_;
  std::vector<link::protocol::Frame> received_;
  std::uint16_t seq_ = 0;
};

}  // namespace rowpilot::firmware_sim
