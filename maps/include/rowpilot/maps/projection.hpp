#pragma once
// WGS84 <-> local east-north-up metres on the tangent plane at an origin
// (GeographicLib::LocalCartesian, exact ellipsoidal formulas).

#include <memory>

#include "rowpilot/core/geometry.hpp"
#include "rowpilot/maps/field.hpp"

namespace GeographicLib {
class LocalCartesian;
}

namespace rowpilot::maps {

class LocalProjection {
 public:
  explicit LocalProjection(const GeoOrigin& origin);
  ~LocalProjection();
  LocalProjection(const LocalProjection&) = delete;
  LocalProjection& operator=(const LocalProjection&) = delete;

  // East/north metres of a WGS84 point (height ignored: fields are planar here).
  [[nodiscard]] Vec2 to_local(double lat_deg, double lon_deg) const;
  [[nodiscard]] GeoOrigin to_wgs84(Vec2 east_north_m) const;
  [[nodiscard]] const GeoOrigin& origin() const noexcept { return origin_; }

 private:
  GeoOrigin origin_;
  std::unique_ptr<GeographicLib::LocalCartesian> cartesian_;
};

}  // namespace rowpilot::maps
