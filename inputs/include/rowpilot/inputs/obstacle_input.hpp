#pragma once
// Obstacle reports while the robot drives (docs/formats.md, "Obstacle
// input"), from UDP datagrams read without blocking whenever the tracker
// steps. A datagram is text, one report per line (LF or CR LF), in the
// plan's field frame:
//
//     disc <id> <x_m> <y_m> <radius_m> [life=<s>] [height=<m>]
//     polygon <id> <x1_m> <y1_m> <x2_m> <y2_m> <x3_m> <y3_m> [... more vertices] [life=<s>] [height=<m>]
//     clear <id>
//     clear *
//
// and is taken whole or not at all. With a key it comes in the envelope of
// auth.hpp with the tag "RPO1", its own counter beside the poses'.

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rowpilot/inputs/auth.hpp"
#include "rowpilot/inputs/udp.hpp"
#include "rowpilot/maps/live_obstacles.hpp"

namespace rowpilot::inputs {

// The reports of a datagram, or why it is not one ("line 2: 'disc' needs
// <id> <x_m> <y_m> <radius_m>"). Numbers are parsed, not checked: the
// obstacle set refuses a report that is out of range (maps::why_invalid).
struct ObstacleDatagram {
  std::vector<maps::ObstacleReport> reports;
  std::optional<std::string> error;
};
[[nodiscard]] ObstacleDatagram parse_obstacle_datagram(std::string_view text);

// The line of a report, as a sender writes it (shortest round-trip numbers).
[[nodiscard]] std::string obstacle_line(const maps::ObstacleReport& report);

// Where the tracker takes obstacle reports from.
class ObstacleInput {
 public:
  virtual ~ObstacleInput() = default;
  // The reports received since the last call, in order.
  virtual std::vector<maps::ObstacleReport> poll() = 0;
};

// Turns datagrams into reports, opening them first when it has a key;
// counts what it could not use.
class ObstacleDecoder {
 public:
  ObstacleDecoder() = default;  // plain datagrams
  ObstacleDecoder(InputKey key, AuthOptions options = {});

  [[nodiscard]] std::vector<maps::ObstacleReport> feed(std::string_view datagram);
  // Every datagram not used: not authentic (with a key), or not reports.
  [[nodiscard]] std::size_t rejected() const noexcept { return unparsed_ + (auth_ ? auth_->rejected() : 0); }
  [[nodiscard]] std::size_t unparsed() const noexcept { return unparsed_; }
  [[nodiscard]] const std::optional<DatagramAuthenticator>& authenticator() const noexcept { return auth_; }
  // Why the last datagram that was not reports was not.
  [[nodiscard]] const std::string& last_error() const noexcept { return last_error_; }

 private:
  std::optional<DatagramAuthenticator> auth_;
  std::size_t unparsed_ = 0;
  std::string last_error_;
};

class UdpObstacleInput final : public ObstacleInput {
 public:
  // Binds `host` at `port` (as UdpSocket).
  UdpObstacleInput(const std::string& host, int port, ObstacleDecoder decoder);

  std::vector<maps::ObstacleReport> poll() override;
  [[nodiscard]] std::size_t received() const noexcept { return received_; }
  [[nodiscard]] const ObstacleDecoder& decoder() const noexcept { return decoder_; }
  [[nodiscard]] int port() const noexcept { return socket_.port(); }

 private:
  UdpSocket socket_;
  ObstacleDecoder decoder_;
  std::size_t received_ = 0;
};

}  // namespace rowpilot::inputs
