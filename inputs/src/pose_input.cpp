#include "rowpilot/inputs/pose_input.hpp"

#include <arpa/inet.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>
#include <vector>

#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot::inputs {

std::optional<Pose2> parse_pose_datagram(std::string_view text) {
  std::istringstream in{std::string(text)};
  Pose2 p;
  std::string rest;
  if (!(in >> p.x_m >> p.y_m >> p.yaw_rad) || (in >> rest)) return std::nullopt;
  if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.yaw_rad) || std::abs(p.yaw_rad) > 2.0 * kPi) return std::nullopt;
  p.yaw_rad = wrap_to_pi(p.yaw_rad);
  return p;
}

std::optional<Pose2> TextPoseDecoder::feed(std::string_view datagram) {
  const auto p = datagram.size() <= 255 ? parse_pose_datagram(datagram) : std::nullopt;
  if (!p) ++rejected_;
  return p;
}

std::uint8_t nmea_checksum(std::string_view body) noexcept {
  std::uint8_t x = 0;
  for (char c : body) x = static_cast<std::uint8_t>(x ^ static_cast<std::uint8_t>(c));
  return x;
}

namespace {

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> out;
  for (std::size_t at = 0;;) {
    const std::size_t next = s.find(sep, at);
    out.push_back(s.substr(at, next == std::string_view::npos ? std::string_view::npos : next - at));
    if (next == std::string_view::npos) return out;
    at = next + 1;
  }
}

std::optional<double> number(std::string_view s) {
  double v = 0.0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc{} || r.ptr != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

// ddmm.mmmm (or dddmm.mmmm) and a hemisphere letter -> signed degrees.
std::optional<double> coordinate(std::string_view value, std::string_view hemisphere, char positive, char negative, double limit) {
  const auto v = number(value);
  if (!v || *v < 0.0 || hemisphere.size() != 1) return std::nullopt;
  const double degrees = std::floor(*v / 100.0);
  const double minutes = *v - 100.0 * degrees;
  if (minutes >= 60.0) return std::nullopt;
  const double d = degrees + minutes / 60.0;
  if (d > limit) return std::nullopt;
  if (hemisphere[0] == positive) return d;
  if (hemisphere[0] == negative) return -d;
  return std::nullopt;
}

}  // namespace

std::optional<Pose2> NmeaPoseDecoder::feed(std::string_view datagram) {
  std::optional<Pose2> newest;
  for (std::string_view line : split(datagram, '\n')) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.remove_suffix(1);
    if (line.empty()) continue;
    if (const auto p = sentence(line)) newest = p;
  }
  return newest;
}

std::optional<Pose2> NmeaPoseDecoder::sentence(std::string_view s) {
  const std::size_t star = s.rfind('*');
  if (s.size() < 7 || s[0] != '$' || star == std::string_view::npos || star + 3 != s.size()) {
    ++rejected_;
    return std::nullopt;
  }
  unsigned given = 0;
  const auto r = std::from_chars(s.data() + star + 1, s.data() + s.size(), given, 16);
  if (r.ec != std::errc{} || r.ptr != s.data() + s.size() || given != nmea_checksum(s.substr(1, star - 1))) {
    ++rejected_;
    return std::nullopt;
  }
  const std::vector<std::string_view> f = split(s.substr(1, star - 1), ',');
  const std::string_view type = f[0].size() == 5 ? f[0].substr(2) : std::string_view{};  // talker (GP, GN, ...) + type
  if (type == "HDT") {
    const auto heading = f.size() >= 2 ? number(f[1]) : std::nullopt;
    if (!heading || *heading < 0.0 || *heading >= 360.0) {
      ++rejected_;
      return std::nullopt;
    }
    heading_yaw_rad_ = wrap_to_pi(kPi / 2.0 - deg_to_rad(*heading));
    return std::nullopt;
  }
  if (type != "GGA") return std::nullopt;  // other sentences: not ours
  if (f.size() < 7) {
    ++rejected_;
    return std::nullopt;
  }
  const auto quality = number(f[6]);
  const auto lat = coordinate(f[2], f[3], 'N', 'S', 90.0);
  const auto lon = coordinate(f[4], f[5], 'E', 'W', 180.0);
  // Fix quality: a whole number, 1 (GPS) to 9 (simulation); 0 is no fix.
  const bool fix = quality && *quality >= 1.0 && *quality <= 9.0 && *quality == std::floor(*quality);
  if (!fix || !lat || !lon) {
    ++rejected_;
    return std::nullopt;
  }
  last_quality_ = static_cast<int>(*quality);
  if (!heading_yaw_rad_) return std::nullopt;  // a position without a heading is not a pose
  const Vec2 at = projection_.to_local(*lat, *lon);
  const Pose2 pose{at.x, at.y, *heading_yaw_rad_};
  heading_yaw_rad_.reset();
  return pose;
}

UdpPoseInput::UdpPoseInput(const std::string& host, int port, std::unique_ptr<PoseDecoder> decoder)
    : socket_(host, port, "pose input"), decoder_(std::move(decoder)) {}

std::optional<Pose2> UdpPoseInput::poll() {
  std::optional<Pose2> newest;
  received_ += socket_.drain([&](std::string_view datagram) {
    if (const auto p = decoder_->feed(datagram)) newest = p;
  });
  return newest;
}

std::optional<PoseFormat> parse_pose_format(std::string_view name) noexcept { return value_of(kPoseFormats, name); }

std::unique_ptr<PoseDecoder> make_pose_decoder(PoseFormat format, const std::optional<maps::GeoOrigin>& origin) {
  if (format == PoseFormat::text) return std::make_unique<TextPoseDecoder>();
  if (!origin) throw_bad_input("NMEA poses need the WGS84 origin of the plan's frame (plan a field given in WGS84)");
  return std::make_unique<NmeaPoseDecoder>(*origin);
}

std::optional<std::string> pose_jump(const Pose2& fix, const Pose2& odometry, double moved_m, double turned_rad,
                                     const PoseGateOptions& gate) {
  const double off_m = std::hypot(fix.x_m - odometry.x_m, fix.y_m - odometry.y_m);
  const double allowed_m = gate.position_m + gate.position_per_m * std::max(moved_m, 0.0);
  const double off_rad = std::abs(wrap_to_pi(fix.yaw_rad - odometry.yaw_rad));
  const double allowed_rad = gate.yaw_rad + gate.yaw_per_rad * std::max(turned_rad, 0.0);
  if (!(off_m <= allowed_m)) return fixed(off_m, 2) + " m from the odometry's pose, " + fixed(allowed_m, 2) + " m allowed";
  if (!(off_rad <= allowed_rad)) {
    return fixed(rad_to_deg(off_rad), 2) + " deg from the odometry's heading, " + fixed(rad_to_deg(allowed_rad), 2) + " deg allowed";
  }
  return std::nullopt;
}

bool UdpEndpoint::loopback() const noexcept {
  in_addr a{};
  return ::inet_pton(AF_INET, host.c_str(), &a) == 1 && (ntohl(a.s_addr) >> 24) == 127;
}

UdpEndpoint parse_udp_endpoint(std::string_view text) {
  UdpEndpoint e;
  const auto colon = text.rfind(':');
  if (colon != std::string_view::npos) e.host = std::string(text.substr(0, colon));
  const std::string port(colon == std::string_view::npos ? text : text.substr(colon + 1));
  try {
    std::size_t used = 0;
    e.port = std::stoi(port, &used);
    if (used != port.size()) e.port = 0;
  } catch (const std::exception&) {
    e.port = 0;
  }
  if (e.port < 1 || e.port > 65535) throw_bad_input("'" + port + "' is not a UDP port number (1 to 65535)");
  return e;
}

}  // namespace rowpilot::inputs
