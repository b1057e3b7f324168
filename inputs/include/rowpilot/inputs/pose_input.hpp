#pragma once
// External poses for closed-loop streaming (an RTK GNSS receiver's or a
// localisation node's), from UDP datagrams read without blocking whenever
// the tracker steps, in one of two forms (docs/formats.md, "Pose input"):
//  - text: "x_m y_m yaw_rad" in the plan's field frame, one pose per datagram;
//  - nmea: NMEA 0183 sentences, GGA (position, fix quality) and HDT (true
//    heading, from a dual-antenna receiver), checksums checked, projected
//    into the plan's frame through its WGS84 origin.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/geometry.hpp"
#include "rowpilot/core/named.hpp"
#include "rowpilot/inputs/udp.hpp"
#include "rowpilot/maps/projection.hpp"

namespace rowpilot::inputs {

class PoseInput {
 public:
  virtual ~PoseInput() = default;
  // The newest pose received since the last call, if any.
  virtual std::optional<Pose2> poll() = 0;
};

// Turns datagrams into poses; counts what it could not use.
class PoseDecoder {
 public:
  virtual ~PoseDecoder() = default;
  // The pose a datagram completes, if any.
  virtual std::optional<Pose2> feed(std::string_view datagram) = 0;
  [[nodiscard]] virtual std::size_t rejected() const noexcept { return rejected_; }

 protected:
  std::size_t rejected_ = 0;
};

// "x_m y_m yaw_rad": three finite numbers, yaw within ±2π.
class TextPoseDecoder final : public PoseDecoder {
 public:
  std::optional<Pose2> feed(std::string_view datagram) override;
};

// GGA with a fix (quality >= 1) gives the position, the latest HDT the
// heading (clockwise from true north, turned into yaw counter-clockwise from
// east); a pose is complete at each GGA that follows an HDT. The antenna
// reference point is taken to be the body origin. Sentences with a wrong
// checksum, no fix or unparsable fields are rejected; others are ignored.
class NmeaPoseDecoder final : public PoseDecoder {
 public:
  explicit NmeaPoseDecoder(const maps::GeoOrigin& origin) : projection_(origin) {}
  std::optional<Pose2> feed(std::string_view datagram) override;
  [[nodiscard]] int last_fix_quality() const noexcept { return last_quality_; }

 private:
  std::optional<Pose2> sentence(std::string_view s);
  maps::LocalProjection projection_;
  std::optional<double> heading_yaw_rad_;
  int last_quality_ = 0;
};

class UdpPoseInput final : public PoseInput {
 public:
  // Binds `host` (an IPv4 address) at `port`. Throws rowpilot::Error
  // (bad_input) for an address or port that is not one, (link) when it
  // cannot be bound.
  UdpPoseInput(const std::string& host, int port, std::unique_ptr<PoseDecoder> decoder);

  std::optional<Pose2> poll() override;
  [[nodiscard]] std::size_t received() const noexcept { return received_; }
  [[nodiscard]] std::size_t rejected() const noexcept { return decoder_->rejected(); }
  [[nodiscard]] int port() const noexcept { return socket_.port(); }

 private:
  UdpSocket socket_;
  std::unique_ptr<PoseDecoder> decoder_;
  std::size_t received_ = 0;
};

enum class PoseFormat { text, nmea };
inline constexpr std::array<Named<PoseFormat>, 2> kPoseFormats{{
    {"text", PoseFormat::text, "'x_m y_m yaw_rad' in the plan's frame"},
    {"nmea", PoseFormat::nmea, "GGA + HDT, needs a WGS84 plan"},
}};
[[nodiscard]] std::optional<PoseFormat> parse_pose_format(std::string_view name) noexcept;

// The decoder of a format. NMEA needs the WGS84 origin of the plan's frame:
// throws rowpilot::Error (bad_input) without one.
[[nodiscard]] std::unique_ptr<PoseDecoder> make_pose_decoder(PoseFormat format, const std::optional<maps::GeoOrigin>& origin);

struct UdpEndpoint {
  std::string host = "127.0.0.1";
  int port = 0;
  // Whether the host is an IPv4 loopback address (127.0.0.0/8): only this
  // machine can send to it.
  [[nodiscard]] bool loopback() const noexcept;
};
// "PORT" (on the loopback address) or "HOST:PORT". Throws rowpilot::Error
// (bad_input) for a port that is not a number in [1, 65535].
[[nodiscard]] UdpEndpoint parse_udp_endpoint(std::string_view text);

// How far an external pose may differ from the pose the wheel odometry
// carried on from the last accepted one (or from the plan's start, before
// the first): a fixed part for the pose source's own error, and a part that
// grows with the motion since, for the odometry's drift. A pose beyond it (an
// RTK fix dropping to float, a multipath jump, a spoofed datagram) is
// rejected and never reaches the tracker; so many in a row, or none
// accepted for too long, that the robot cannot know where it is end the run.
struct PoseGateOptions {
  double position_m = 0.30;
  double position_per_m = 0.10;  // per metre driven since
  double yaw_rad = deg_to_rad(10.0);
  double yaw_per_rad = 0.20;  // per radian turned since
  std::size_t max_rejected_in_a_row = 10;
  // The longest the run goes on without an accepted pose (from the start,
  // or since the last), s; then it ends: the pose source is silent or its
  // poses are all rejected. 0: no limit.
  double max_silence_s = 5.0;
};

// Why `fix` is a jump from `odometry` after `moved_m` driven and
// `turned_rad` turned since the last accepted pose ("0.52 m from the
// odometry's pose, 0.33 m allowed"), or nullopt when it is not.
[[nodiscard]] std::optional<std::string> pose_jump(const Pose2& fix, const Pose2& odometry, double moved_m, double turned_rad,
                                                   const PoseGateOptions& gate = {});

// "x y yaw" -> a pose, or nullopt.
[[nodiscard]] std::optional<Pose2> parse_pose_datagram(std::string_view text);
// The NMEA 0183 checksum of a sentence's body (between '$' and '*').
[[nodiscard]] std::uint8_t nmea_checksum(std::string_view body) noexcept;

}  // namespace rowpilot::inputs
