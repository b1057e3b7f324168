#pragma once
// External poses for closed-loop streaming (an RTK GNSS receiver's or a
// localisation node's): UDP datagrams "x_m y_m yaw_rad" in the plan's field
// frame (local east-north-up metres, yaw CCW from east), one pose each, read
// without blocking whenever the tracker steps. docs/formats.md, "Pose input".

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "rowpilot/core/geometry.hpp"

namespace rowpilot::cli {

class PoseInput {
 public:
  virtual ~PoseInput() = default;
  // The newest pose received since the last call, if any.
  virtual std::optional<Pose2> poll() = 0;
};

class UdpPoseInput final : public PoseInput {
 public:
  // Binds `host` (an IPv4 address) at `port`. Throws rowpilot::Error (bad_input)
  // for an address or port that is not one, (link) when it cannot be bound.
  UdpPoseInput(const std::string& host, int port);
  ~UdpPoseInput() override;
  UdpPoseInput(const UdpPoseInput&) = delete;
  UdpPoseInput& operator=(const UdpPoseInput&) = delete;

  std::optional<Pose2> poll() override;
  // Datagrams that were not three finite numbers (yaw within ±2π), ignored.
  [[nodiscard]] std::size_t rejected() const noexcept { return rejected_; }
  [[nodiscard]] std::size_t received() const noexcept { return received_; }
  [[nodiscard]] int port() const noexcept { return port_; }

 private:
  int fd_ = -1;
  int port_ = 0;
  std::size_t rejected_ = 0, received_ = 0;
};

// "x y yaw" -> a pose, or nullopt.
[[nodiscard]] std::optional<Pose2> parse_pose_datagram(const std::string& text);

}  // namespace rowpilot::cli
