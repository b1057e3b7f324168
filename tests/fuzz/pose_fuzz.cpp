// libFuzzer target for the pose datagrams a closed-loop stream takes from the
// network (the "fuzz" preset): the text, NMEA and authenticated decoders on
// any bytes never crash, read out of bounds or throw, and every pose they
// give is finite with a yaw in [-pi, pi]. Sealed with the key, the same
// bytes give exactly what the text decoder gives them unsealed; unsealed or
// sealed with another key, never a pose.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string_view>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/inputs/pose_auth.hpp"
#include "rowpilot/inputs/pose_input.hpp"

namespace {

using namespace rowpilot::inputs;

void check(const std::optional<rowpilot::Pose2>& p) {
  if (!p) return;
  if (!std::isfinite(p->x_m) || !std::isfinite(p->y_m) || !(std::abs(p->yaw_rad) <= rowpilot::kPi)) std::abort();
}

PoseKey key(std::uint8_t first) {
  PoseKey k;
  for (int i = 0; i < 32; ++i) k.bytes.push_back(static_cast<std::uint8_t>(first + i));
  return k;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  constexpr std::uint64_t kNow = 1'766'059'200'000'000;
  const PoseAuthOptions at_now{1'000'000, [] { return kNow; }};

  TextPoseDecoder text;
  const auto plain = text.feed(bytes);
  check(plain);
  NmeaPoseDecoder nmea(rowpilot::maps::GeoOrigin{51.0, 7.0, 0.0});
  check(nmea.feed(bytes));

  AuthenticatedPoseDecoder raw(key(0), std::make_unique<TextPoseDecoder>(), at_now);
  if (raw.feed(bytes)) std::abort();  // forging a MAC by chance: not in this universe

  AuthenticatedPoseDecoder sealed(key(0), std::make_unique<TextPoseDecoder>(), at_now);
  const auto opened = sealed.feed(seal_pose_datagram(key(0), kNow, bytes));
  check(opened);
  if (opened.has_value() != plain.has_value()) std::abort();
  if (opened && (opened->x_m != plain->x_m || opened->y_m != plain->y_m || opened->yaw_rad != plain->yaw_rad)) std::abort();
  if (sealed.feed(seal_pose_datagram(key(0), kNow, bytes))) std::abort();  // the same counter again: a replay

  AuthenticatedPoseDecoder other(key(1), std::make_unique<TextPoseDecoder>(), at_now);
  if (other.feed(seal_pose_datagram(key(0), kNow, bytes))) std::abort();
  return 0;
}
