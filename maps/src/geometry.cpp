#include "rowpilot/maps/geometry.hpp"

#include <algorithm>
#include <cmath>

#include "rowpilot/core/angles.hpp"

namespace rowpilot::maps {

double length_m(const Polyline& line) { return static_cast<double>(bg::length(line)); }

PolylineSample sample_at(const Polyline& line, double s_m) {
  if (line.empty()) return {};
  double remaining = std::max(0.0, s_m);
  // The end of the last segment of non-zero length, for s beyond the end (and
  // for lines that end in repeated vertices).
  PolylineSample last{to_vec(line.front()), {1.0, 0.0}};
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const Vec2 a = to_vec(line[i]), b = to_vec(line[i + 1]);
    const double seg = (b - a).norm();
    if (!(seg > 0.0)) continue;
    const Vec2 t = (b - a) * (1.0 / seg);
    if (remaining <= seg) return {a + t * remaining, t};
    remaining -= seg;
    last = {b, t};
  }
  return last;
}

Polyline resample(const Polyline& line, double step_m) {
  const double total = length_m(line);
  if (line.size() < 2 || !(total > 0.0) || !(step_m > 0.0)) return line;
  const auto n = static_cast<std::size_t>(std::ceil(total / step_m));
  const double step = total / static_cast<double>(n);
  // One forward pass over the segments.
  Polyline out;
  out.reserve(n + 1);
  out.push_back(line.front());
  double seg_start = 0.0;  // arc length at the start of segment i
  std::size_t i = 0;
  for (std::size_t k = 1; k < n; ++k) {
    const double s = step * static_cast<double>(k);
    while (i + 1 < line.size()) {
      const double seg = (to_vec(line[i + 1]) - to_vec(line[i])).norm();
      if (s <= seg_start + seg && seg > 0.0) {
        const double u = (s - seg_start) / seg;
        out.push_back(to_point(to_vec(line[i]) + (to_vec(line[i + 1]) - to_vec(line[i])) * u));
        break;
      }
      seg_start += seg;
      ++i;
    }
  }
  out.push_back(line.back());
  return out;
}

Projection project(const Polyline& line, Vec2 p) {
  Projection best;
  best.distance_m = INFINITY;
  double s = 0.0;
  if (line.size() == 1) return {to_vec(line.front()), 0.0, (to_vec(line.front()) - p).norm()};
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const Vec2 a = to_vec(line[i]), b = to_vec(line[i + 1]);
    const Vec2 ab = b - a;
    const double seg2 = ab.dot(ab);
    const double u = seg2 > 0.0 ? std::clamp((p - a).dot(ab) / seg2, 0.0, 1.0) : 0.0;
    const Vec2 q = a + ab * u;
    const double d = (p - q).norm();
    const double seg = std::sqrt(seg2);
    if (d < best.distance_m) best = {q, s + u * seg, d};
    s += seg;
  }
  return best;
}

Vec2 vertex_tangent(const Polyline& line, std::size_t k) {
  if (line.size() < 2) return {1.0, 0.0};
  const Vec2 prev = to_vec(line[k == 0 ? 0 : k - 1]);
  const Vec2 next = to_vec(line[k + 1 >= line.size() ? line.size() - 1 : k + 1]);
  const Vec2 t = next - prev;
  const double n = t.norm();
  return n > 0.0 ? t * (1.0 / n) : Vec2{1.0, 0.0};
}

Polyline offset_polyline(const Polyline& line, double d_m) {
  Polyline out;
  out.reserve(line.size());
  for (std::size_t i = 0; i < line.size(); ++i) {
    const Vec2 t = vertex_tangent(line, i);
    out.push_back(to_point(to_vec(line[i]) + Vec2{-t.y, t.x} * d_m));
  }
  return out;
}

namespace {

template <typename Geometry>
MultiPolygon buffer_impl(const Geometry& g, double distance_m) {
  namespace strategy = bg::strategy::buffer;
  MultiPolygon out;
  const strategy::distance_symmetric<double> distance(distance_m);
  const strategy::join_miter join(2.0);
  const strategy::end_flat end_flat;
  const strategy::point_circle point(16);
  const strategy::side_straight side;
  bg::buffer(g, out, distance, side, join, end_flat, point);
  return out;
}

}  // namespace

MultiPolygon buffer(const MultiPolygon& area, double distance_m) { return buffer_impl(area, distance_m); }
MultiPolygon buffer(const Polygon& area, double distance_m) { return buffer_impl(MultiPolygon{area}, distance_m); }
MultiPolygon band(const Polyline& line, double half_width_m) { return buffer_impl(line, half_width_m); }

MultiPolygon disc_band(const Polyline& line, double radius_m) {
  namespace strategy = bg::strategy::buffer;
  // Boost places the arcs' vertices on the circle, so the polygon lies inside
  // the true band by up to r (1 - cos(pi / n)): buffer by r / cos(pi / n) so
  // that it contains it.
  constexpr int kPointsPerCircle = 36;
  const double r = radius_m / std::cos(kPi / kPointsPerCircle);
  MultiPolygon out;
  if (line.size() == 1 || (line.size() >= 2 && !(length_m(line) > 0.0))) {
    out.push_back(circle(to_vec(line.front()), radius_m, kPointsPerCircle));
    return out;
  }
  bg::buffer(line, out, strategy::distance_symmetric<double>(r), strategy::side_straight(), strategy::join_round(kPointsPerCircle),
             strategy::end_round(kPointsPerCircle), strategy::point_circle(kPointsPerCircle));
  return out;
}

Polygon circle(Vec2 centre, double radius_m, int segments) {
  Polygon out;
  // Vertices on a circle of radius r / cos(pi/n) so the polygon contains the circle.
  const double r = radius_m / std::cos(kPi / segments);
  for (int k = 0; k <= segments; ++k) {
    const double a = 2.0 * kPi * (k % segments) / segments;
    out.outer().push_back({centre.x + r * std::cos(a), centre.y + r * std::sin(a)});
  }
  return out;
}

}  // namespace rowpilot::maps
