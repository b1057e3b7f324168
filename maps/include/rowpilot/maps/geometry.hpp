#pragma once
// Planar geometry of fields in the local east-north-up frame, metres.
// Boost.Geometry models: polygons are counter-clockwise and closed (the
// GeoJSON right-hand rule), so outer rings run CCW and holes CW.

#include <boost/geometry.hpp>
#include <boost/geometry/geometries/box.hpp>
#include <boost/geometry/geometries/linestring.hpp>
#include <boost/geometry/geometries/multi_linestring.hpp>
#include <boost/geometry/geometries/multi_polygon.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>

#include "rowpilot/core/geometry.hpp"

namespace rowpilot::maps {

namespace bg = boost::geometry;

using Point = bg::model::d2::point_xy<double>;
using Polyline = bg::model::linestring<Point>;
using MultiPolyline = bg::model::multi_linestring<Polyline>;
using Polygon = bg::model::polygon<Point, /*ClockWise=*/false, /*Closed=*/true>;
using MultiPolygon = bg::model::multi_polygon<Polygon>;
using Box = bg::model::box<Point>;

[[nodiscard]] inline Vec2 to_vec(const Point& p) noexcept { return {p.x(), p.y()}; }
[[nodiscard]] inline Point to_point(Vec2 v) noexcept { return {v.x, v.y}; }

// A polygon ring as a closed polyline (Boost.Geometry treats a ring as an area:
// distance to a ring is 0 inside it; distance to this is to its edge).
template <typename Ring>
[[nodiscard]] Polyline ring_line(const Ring& ring) {
  return Polyline(ring.begin(), ring.end());
}

// Length of a polyline, m.
[[nodiscard]] double length_m(const Polyline& line);

// The point at arc length s along a polyline (clamped to its ends) and the
// unit tangent there.
struct PolylineSample {
  Vec2 point;
  Vec2 tangent;
};
[[nodiscard]] PolylineSample sample_at(const Polyline& line, double s_m);

// Resample at a spacing of at most step_m, keeping both ends.
[[nodiscard]] Polyline resample(const Polyline& line, double step_m);

// Closest point on a polyline to p: the point, its arc length along the line,
// and the distance.
struct Projection {
  Vec2 point;
  double s_m = 0.0;
  double distance_m = 0.0;
};
[[nodiscard]] Projection project(const Polyline& line, Vec2 p);

// Unit tangent at vertex k, from its neighbours (one-sided at the ends).
[[nodiscard]] Vec2 vertex_tangent(const Polyline& line, std::size_t k);

// Parallel curve at signed lateral offset d_m (left of the direction is +),
// moving each vertex along its normal; adequate for gently curved rows.
[[nodiscard]] Polyline offset_polyline(const Polyline& line, double d_m);

// Polygons buffered by distance_m (negative shrinks) with mitred joins; the
// result is valid (bg::is_valid) and may have several parts.
[[nodiscard]] MultiPolygon buffer(const MultiPolygon& area, double distance_m);
[[nodiscard]] MultiPolygon buffer(const Polygon& area, double distance_m);
// A polyline widened to a band of half-width half_width_m with flat ends.
[[nodiscard]] MultiPolygon band(const Polyline& line, double half_width_m);
// Every point within radius_m of a polyline (round ends and joins: the
// line's Minkowski sum with a disc), as polygons that contain it.
[[nodiscard]] MultiPolygon disc_band(const Polyline& line, double radius_m);
// A circle as a polygon with `segments` sides circumscribing the true circle.
[[nodiscard]] Polygon circle(Vec2 centre, double radius_m, int segments = 32);

}  // namespace rowpilot::maps
