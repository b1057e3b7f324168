// libFuzzer target for the datagrams a closed-loop stream takes from the
// network (the "fuzz" preset): the text, NMEA and authenticated pose
// decoders and the obstacle decoder on any bytes never crash, read out of
// bounds or throw; every pose they give is finite with a yaw in [-pi, pi],
// and every obstacle report either enters the obstacle set, with a shape
// whose clearance from the footprint is finite, or is refused with a reason.
// Sealed with the key, the same bytes give exactly what the plain decoder
// gives them unsealed; unsealed or sealed with another key, nothing.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string_view>
#include <utility>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/inputs/obstacle_input.hpp"
#include "rowpilot/inputs/pose_auth.hpp"
#include "rowpilot/inputs/pose_input.hpp"

namespace {

using namespace rowpilot::inputs;

void check(const std::optional<rowpilot::Pose2>& p) {
  if (!p) return;
  if (!std::isfinite(p->x_m) || !std::isfinite(p->y_m) || !(std::abs(p->yaw_rad) <= rowpilot::kPi)) std::abort();
}

InputKey key(std::uint8_t first) {
  InputKey k;
  for (int i = 0; i < 32; ++i) k.bytes.push_back(static_cast<std::uint8_t>(first + i));
  return k;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  constexpr std::uint64_t kNow = 1'766'059'200'000'000;
  const AuthOptions at_now{1'000'000, [] { return kNow; }};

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

  // Obstacles: plain, sealed, and each report into a set (with and without a boundary).
  ObstacleDecoder plain_obstacles;
  const auto reports = plain_obstacles.feed(bytes);
  ObstacleDecoder sealed_obstacles(key(0), at_now);
  if (sealed_obstacles.feed(seal_datagram(kObstacleTag, key(0), kNow, bytes)).size() != reports.size()) std::abort();
  if (!ObstacleDecoder(key(1), at_now).feed(seal_datagram(kObstacleTag, key(0), kNow, bytes)).empty()) std::abort();
  rowpilot::maps::Polygon field;
  for (const auto& [x, y] : {std::pair{-50.0, -50.0}, {50.0, -50.0}, {50.0, 50.0}, {-50.0, 50.0}, {-50.0, -50.0}})
    field.outer().emplace_back(x, y);
  rowpilot::maps::ObstacleSet anywhere, bounded(field);
  rowpilot::Geometry body;
  body.wheelbase_m = 0.5, body.track_m = 0.44, body.wheel_radius_m = 0.065, body.wheel_width_m = 0.06;
  body.footprint_length_m = 0.8, body.footprint_width_m = 0.6, body.ground_clearance_m = 0.25;
  for (const rowpilot::maps::ObstacleReport& r : reports) {
    const auto why = anywhere.apply(r, 0.0);
    if (why.has_value() != rowpilot::maps::why_invalid(r).has_value()) std::abort();
    (void)bounded.apply(r, 0.0);
  }
  for (const rowpilot::maps::LiveObstacle& o : anywhere.obstacles()) {
    if (!(rowpilot::maps::obstacle_clearance(o, body, {0.0, 0.0, 0.3}) >= 0.0)) std::abort();
  }
  (void)anywhere.expire(1e9);
  return 0;
}
