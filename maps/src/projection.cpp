#include "rowpilot/maps/projection.hpp"

#include <GeographicLib/LocalCartesian.hpp>

namespace rowpilot::maps {

LocalProjection::LocalProjection(const GeoOrigin& origin)
    : origin_(origin), cartesian_(std::make_unique<GeographicLib::LocalCartesian>(origin.lat_deg, origin.lon_deg, origin.alt_m)) {}

LocalProjection::~LocalProjection() = default;

Vec2 LocalProjection::to_local(double lat_deg, double lon_deg) const {
  double x = 0, y = 0, z = 0;
  cartesian_->Forward(lat_deg, lon_deg, origin_.alt_m, x, y, z);
  return {x, y};
}

GeoOrigin LocalProjection::to_wgs84(Vec2 east_north_m) const {
  GeoOrigin out;
  // The point on the tangent plane at the origin's height.
  cartesian_->Reverse(east_north_m.x, east_north_m.y, 0.0, out.lat_deg, out.lon_deg, out.alt_m);
  return out;
}

}  // namespace rowpilot::maps
