#include "smoothing_pieces.hpp"

#include <algorithm>
#include <cmath>

#include "rowpilot/core/angles.hpp"

namespace rowpilot::planner::smoothing {

Piece sub_piece(const Piece& p, std::size_t from, std::size_t to) {
  Piece q = p;
  q.stops.clear();
  q.stop_before = false;
  q.rolls_in = false;
  q.poses.assign(p.poses.begin() + static_cast<std::ptrdiff_t>(from), p.poses.begin() + static_cast<std::ptrdiff_t>(to) + 1);
  q.crab.assign(p.crab.begin() + static_cast<std::ptrdiff_t>(from), p.crab.begin() + static_cast<std::ptrdiff_t>(to) + 1);
  return q;
}

std::vector<Piece> split_at_stops(const Piece& p) {
  std::vector<Piece> out;
  std::size_t from = 0;
  std::vector<std::size_t> cuts = p.stops;
  cuts.push_back(p.poses.size() - 1);
  for (const std::size_t to : cuts) {
    if (to <= from) continue;
    Piece q = sub_piece(p, from, to);
    q.stop_before = out.empty() ? p.stop_before : true;
    out.push_back(std::move(q));
    from = to;
  }
  return out;
}

bool same_pose(const Pose2& a, const Pose2& b) {
  return std::abs(a.x_m - b.x_m) < 1e-9 && std::abs(a.y_m - b.y_m) < 1e-9 && std::abs(angle_diff(a.yaw_rad, b.yaw_rad)) < 1e-9;
}
bool same_pose(const TrajectorySample& a, const TrajectorySample& b) { return same_pose(a.pose(), b.pose()); }

std::vector<Piece> pieces_of(const Trajectory& t) {
  std::vector<Piece> out;
  for (std::size_t i = 1; i < t.samples.size(); ++i) {
    const TrajectorySample &a = t.samples[i - 1], &b = t.samples[i];
    if (same_pose(a, b)) continue;  // a stop
    const bool pivot = b.mode == SteeringMode::pivot;
    const bool extends = !out.empty() && !pivot && !out.back().pivot && out.back().mode == b.mode && out.back().direction == b.direction &&
                         out.back().kind == b.kind && out.back().lane_id == b.lane_id && same_pose(out.back().poses.back(), a.pose());
    const bool stopped_at_a = i >= 2 && same_pose(t.samples[i - 2], a);
    if (!extends) {
      Piece p;
      p.pivot = pivot, p.mode = b.mode, p.direction = b.direction, p.kind = b.kind, p.lane_id = b.lane_id;
      p.stop_before = stopped_at_a;
      p.poses.push_back(a.pose());
      // The crab angle at the piece's first pose: the sample's own there (a
      // crab ramp starts from straight wheels, a crab after a stop from the
      // angle it re-steered to); a counter-phase piece has none.
      p.crab.push_back(b.mode == SteeringMode::crab && a.mode == SteeringMode::crab ? a.crab_rad : 0.0);
      out.push_back(std::move(p));
    } else if (stopped_at_a) {
      out.back().stops.push_back(out.back().poses.size() - 1);  // drove through a planned stop
    }
    out.back().poses.push_back(b.pose());
    out.back().crab.push_back(b.mode == SteeringMode::crab ? b.crab_rad : 0.0);
  }
  return out;
}

// ---------------------------------------------------------------- geometry

double seg(const Pose2& a, const Pose2& b) { return std::hypot(b.x_m - a.x_m, b.y_m - a.y_m); }

void derive_headings(Piece& p) {
  const std::size_t n = p.poses.size();
  if (p.mode == SteeringMode::crab || n < 3) return;
  const double flip = p.direction == DrivingDirection::reverse ? kPi : 0.0;
  const auto xy = [&](std::size_t i) { return Vec2{p.poses[i].x_m, p.poses[i].y_m}; };
  const auto half_arc = [](double k, double chord) { return std::asin(std::clamp(0.5 * k * chord, -1.0, 1.0)); };
  std::vector<double> yaw(n);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const Vec2 u = xy(i) - xy(i - 1), v = xy(i + 1) - xy(i);
    const double k = menger_curvature(xy(i - 1), xy(i), xy(i + 1));
    const double from_u = direction_of(u.y, u.x) + half_arc(k, u.norm());
    const double from_v = direction_of(v.y, v.x) - half_arc(k, v.norm());
    yaw[i] = from_u + 0.5 * angle_diff(from_v, from_u);
  }
  for (std::size_t i = 1; i + 1 < n; ++i) p.poses[i].yaw_rad = wrap_to_pi(yaw[i] + flip);
}

std::vector<double> arc_lengths(const Piece& p) {
  std::vector<double> s(p.poses.size(), 0.0);
  for (std::size_t i = 1; i < s.size(); ++i) s[i] = s[i - 1] + seg(p.poses[i - 1], p.poses[i]);
  return s;
}

std::vector<double> curvatures(const Piece& p, const std::vector<double>& s) {
  (void)s;  // the chords are taken from the poses themselves
  const std::size_t n = p.poses.size();
  std::vector<double> k(n, 0.0);
  if (p.mode == SteeringMode::crab || n < 2) return k;
  // The heading turns with the direction of travel (reversing, it is that direction plus pi),
  // so the path's signed curvature is d heading / d s either way.
  const auto xy = [&](std::size_t i) { return Vec2{p.poses[i].x_m, p.poses[i].y_m}; };
  for (std::size_t i = 1; i + 1 < n; ++i) k[i] = menger_curvature(xy(i - 1), xy(i), xy(i + 1));
  const auto end_k = [&](std::size_t a, std::size_t b) {
    const double chord = seg(p.poses[a], p.poses[b]);
    return chord > 1e-12 ? 2.0 * std::sin(0.5 * angle_diff(p.poses[b].yaw_rad, p.poses[a].yaw_rad)) / chord : 0.0;
  };
  // Below a millimetre (a sliver of a planned curve) a turn is noise: the neighbour's, or none.
  const auto sliver = [&](std::size_t a, std::size_t b) { return seg(p.poses[a], p.poses[b]) < 1e-3; };
  if (n == 2) {
    k[0] = k[1] = sliver(0, 1) ? 0.0 : end_k(0, 1);
  } else {
    // At each end, the curvature with which the first (last) interval turns
    // the heading as much as the poses do, by the trapezoid of the two
    // samples' curvatures (the interval's own as 2 sin(dtheta/2) / chord):
    // on an arc (a planned one, or a smoothed run's start held on the
    // circle tangent to its heading), exactly the arc's; where the end's
    // neighbour lies on the end heading (a smoothed run coming to rest), 0.
    const auto end = [&](std::size_t a, std::size_t b, std::size_t neighbour) {
      return end_curvature(angle_diff(p.poses[b].yaw_rad, p.poses[a].yaw_rad), seg(p.poses[a], p.poses[b]), k[neighbour]);
    };
    k[0] = sliver(0, 1) ? k[1] : end(0, 1, 1);
    k[n - 1] = sliver(n - 2, n - 1) ? k[n - 2] : end(n - 2, n - 1, n - 2);
  }
  return k;
}

std::optional<double> crab_at_end(const Piece& p, bool back) {
  if (p.pivot) return std::nullopt;
  if (p.mode == SteeringMode::crab) return back ? p.crab.back() : p.crab.front();
  if (p.mode != SteeringMode::counter_phase) return std::nullopt;
  const std::vector<double> k = curvatures(p, arc_lengths(p));
  if (std::abs(back ? k.back() : k.front()) < kSameSettingCurvature_1pm) return 0.0;
  return std::nullopt;
}

bool linkable(const Piece& a, const Piece& b) {
  if (a.pivot || b.pivot || a.direction != b.direction || !same_pose(a.poses.back(), b.poses.front())) return false;
  if (a.mode == SteeringMode::counter_phase && b.mode == SteeringMode::counter_phase) return true;
  const std::optional<double> out = crab_at_end(a, true), in = crab_at_end(b, false);
  return out && in && std::abs(*out - *in) < 1e-6;
}

void roll_where_planned(std::vector<Piece>& pieces) {
  for (std::size_t i = 1; i < pieces.size(); ++i) {
    pieces[i].rolls_in = linkable(pieces[i - 1], pieces[i]) && !pieces[i].stop_before;
  }
}

Primitive primitive_at(const Piece& p, double curvature, double crab) {
  return setting_primitive(p.pivot ? SteeringMode::pivot : p.mode, p.direction, curvature, crab);
}

WheelAngles setting(const MotionModel& model, Primitive q, const WheelAngles& current) {
  if (const auto a = model.wheel_angles(q, current)) return *a;
  if (q.kind == PrimitiveKind::arc) {
    const double k_max = 1.0 / model.min_turning_radius_m();
    q.curvature_1pm = std::clamp(q.curvature_1pm, -k_max, k_max);
    if (const auto a = model.wheel_angles(q, current)) return *a;
  }
  return current;
}

std::vector<Pose2> uniform_poses(const Piece& p, double spacing) {
  const std::vector<double> s = arc_lengths(p);
  const double length = s.back();
  const std::size_t n = std::max<std::size_t>(2, static_cast<std::size_t>(std::ceil(length / spacing)) + 1);
  const double ds = length / static_cast<double>(n - 1);
  std::vector<Pose2> out(n, p.poses.front());
  std::size_t seg_i = 1;
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double at = ds * static_cast<double>(i);
    while (seg_i + 1 < s.size() && s[seg_i] < at) ++seg_i;
    const double span = s[seg_i] - s[seg_i - 1];
    const double f = span > 1e-12 ? (at - s[seg_i - 1]) / span : 0.0;
    out[i].x_m = p.poses[seg_i - 1].x_m + f * (p.poses[seg_i].x_m - p.poses[seg_i - 1].x_m);
    out[i].y_m = p.poses[seg_i - 1].y_m + f * (p.poses[seg_i].y_m - p.poses[seg_i - 1].y_m);
  }
  out.back() = p.poses.back();
  return out;
}

bool straight(const Piece& p) {
  for (std::size_t i = 1; i + 1 < p.poses.size(); ++i) {
    const Pose2 &a = p.poses[i - 1], &b = p.poses[i], &c = p.poses[i + 1];
    const double cross = (b.x_m - a.x_m) * (c.y_m - b.y_m) - (b.y_m - a.y_m) * (c.x_m - b.x_m);
    if (std::abs(cross) > 1e-9) return false;
  }
  return true;
}

}  // namespace rowpilot::planner::smoothing
