#include "rowpilot/planner/smoother.hpp"

#include <ceres/ceres.h>
#include <ceres/cubic_interpolation.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot::planner {
namespace {

// ---------------------------------------------------------------- pieces
//
// A trajectory is a sequence of pieces: a run (one mode, one direction, one
// kind, one lane; counter-phase or crab) or a pivot. The robot stops between
// pieces unless the later one `rolls_in`: driven into from the earlier
// without stopping, the wheels turning on the move (a smoothed join, or a
// join the plan drives through). It also stops wherever the samples repeat a
// pose inside a piece, unless that piece is smoothed.

struct Piece {
  bool pivot = false;
  SteeringMode mode = SteeringMode::counter_phase;
  DrivingDirection direction = DrivingDirection::forward;
  SegmentKind kind = SegmentKind::lane;
  int lane_id = -1;
  std::vector<Pose2> poses;  // at least two
  std::vector<double> crab;  // per pose (crab runs)
  std::vector<std::size_t> stops;  // indices of poses where the planner stopped inside the piece
  bool stop_before = false;        // the plan stops at the first pose before driving the piece
  bool rolls_in = false;
};

// Poses [from, to] of a piece, as a piece of its own without planned stops.
Piece sub_piece(const Piece& p, std::size_t from, std::size_t to) {
  Piece q = p;
  q.stops.clear();
  q.stop_before = false;
  q.rolls_in = false;
  q.poses.assign(p.poses.begin() + static_cast<std::ptrdiff_t>(from), p.poses.begin() + static_cast<std::ptrdiff_t>(to) + 1);
  q.crab.assign(p.crab.begin() + static_cast<std::ptrdiff_t>(from), p.crab.begin() + static_cast<std::ptrdiff_t>(to) + 1);
  return q;
}

// The piece cut at its planned stops, for a run that stays as planned.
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

// A stop between two stretches of the same mode, direction, kind and lane
// (the planner's re-steer between an arc and a straight) does not end a
// piece: driving through it is what smoothing is for. A change of any of
// those, or a pivot, does.
std::vector<Piece> pieces_of(const Trajectory& t) {
  std::vector<Piece> out;
  for (std::size_t i = 1; i < t.samples.size(); ++i) {
    const TrajectorySample &a = t.samples[i - 1], &b = t.samples[i];
    if (same_pose(a, b)) continue;  // a stop
    const bool pivot = b.mode == SteeringMode::pivot;
    const bool extends = !out.empty() && !pivot && !out.back().pivot && out.back().mode == b.mode &&
                         out.back().direction == b.direction && out.back().kind == b.kind && out.back().lane_id == b.lane_id &&
                         same_pose(out.back().poses.back(), a.pose());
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

// Headings of a run's poses from its points: the tangent at each point of
// the circle through it and its neighbours (the mean of what each chord
// says: its direction, turned by half the arc it spans), exact on an arc
// however unevenly the points are spaced, and along the neighbours' chord
// for even spacing; reversed when driving backwards. The given headings
// stay at the ends; crab runs keep their heading.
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

// Signed curvature at each pose: Menger's (the circle through the pose and
// its neighbours, exact for points on an arc) inside; at the ends, what
// makes the end interval's heading change agree with its curvature; for a
// run of two points 2 sin(dtheta/2) / chord (exact on an arc too). Crab
// runs: 0.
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

// The crab angle of the wheels where a piece starts (or ends): a crab run's
// own; a counter-phase run's when it is straight there (its end curvature
// within kSameSettingCurvature_1pm of 0), a crab at 0; none otherwise.
std::optional<double> crab_at_end(const Piece& p, bool back) {
  if (p.pivot) return std::nullopt;
  if (p.mode == SteeringMode::crab) return back ? p.crab.back() : p.crab.front();
  if (p.mode != SteeringMode::counter_phase) return std::nullopt;
  const std::vector<double> k = curvatures(p, arc_lengths(p));
  if (std::abs(back ? k.back() : k.front()) < kSameSettingCurvature_1pm) return 0.0;
  return std::nullopt;
}

// Whether the robot can drive from `a` into `b` without stopping: in the
// same direction, meeting in one pose, and either both counter-phase runs
// (the wheels turn as it rolls) or with the wheels keeping their angles
// across the joint (a crab ramp from or to straight wheels, or between crab
// runs at one angle). A reversal, a pivot or a jump of the wheels stops it.
bool linkable(const Piece& a, const Piece& b) {
  if (a.pivot || b.pivot || a.direction != b.direction || !same_pose(a.poses.back(), b.poses.front())) return false;
  if (a.mode == SteeringMode::counter_phase && b.mode == SteeringMode::counter_phase) return true;
  const std::optional<double> out = crab_at_end(a, true), in = crab_at_end(b, false);
  return out && in && std::abs(*out - *in) < 1e-6;
}

// As planned, the robot rolls from one piece into the next where it can and
// the plan did not stop there.
void roll_where_planned(std::vector<Piece>& pieces) {
  for (std::size_t i = 1; i < pieces.size(); ++i) {
    pieces[i].rolls_in = linkable(pieces[i - 1], pieces[i]) && !pieces[i].stop_before;
  }
}

Primitive primitive_at(const Piece& p, double curvature, double crab) {
  return setting_primitive(p.pivot ? SteeringMode::pivot : p.mode, p.direction, curvature, crab);
}

// The wheel setting of a primitive; a curvature a hair beyond the limit (from
// the sampling of a planned arc at the limit) is taken at the limit, so that
// every re-steer is counted.
WheelAngles setting(const MotionModel& model, Primitive q, const WheelAngles& current) {
  if (const auto a = model.wheel_angles(q, current)) return *a;
  if (q.kind == PrimitiveKind::arc) {
    const double k_max = 1.0 / model.min_turning_radius_m();
    q.curvature_1pm = std::clamp(q.curvature_1pm, -k_max, k_max);
    if (const auto a = model.wheel_angles(q, current)) return *a;
  }
  return current;
}

// ---------------------------------------------------------------- time

// The speed profile of a drive from rest to rest under per-point speed caps
// and the acceleration limit (a forward and a backward pass), and the times.
struct Timing {
  std::vector<double> v, t;
};

Timing speed_profile(const std::vector<double>& cap, const std::vector<double>& s, double a) {
  const std::size_t n = s.size();
  Timing tm;
  tm.v.assign(n, 0.0);
  tm.t.assign(n, 0.0);
  for (std::size_t i = 1; i + 1 < n; ++i) tm.v[i] = cap[i];
  for (std::size_t i = 1; i < n; ++i) tm.v[i] = std::min(tm.v[i], std::sqrt(tm.v[i - 1] * tm.v[i - 1] + 2 * a * (s[i] - s[i - 1])));
  tm.v[n - 1] = 0.0;
  for (std::size_t i = n - 1; i-- > 0;) tm.v[i] = std::min(tm.v[i], std::sqrt(tm.v[i + 1] * tm.v[i + 1] + 2 * a * (s[i + 1] - s[i])));
  tm.v[0] = 0.0;
  for (std::size_t i = 1; i < n; ++i) {
    const double ds = s[i] - s[i - 1], vm = tm.v[i - 1] + tm.v[i];
    // Both ends at rest over a single interval (a drive of two points): a triangle at the acceleration limit.
    tm.t[i] = tm.t[i - 1] + (vm > 1e-12 ? 2.0 * ds / vm : 2.0 * std::sqrt(ds / a));
  }
  return tm;
}

// The steering acceleration at each point of a timed drive, the worst wheel's
// (rad/s^2): the change of the wheel's rate from the interval before the point
// to the interval after it, over the mean of their durations. Each end is at
// rest, its wheels still: a rate of 0 over no time on the outside.
std::vector<double> steering_accels(const std::vector<WheelAngles>& angles, const std::vector<double>& t) {
  const std::size_t n = t.size();
  std::vector<double> acc(n, 0.0);
  const auto rate = [&](std::size_t i, std::size_t w) {  // over interval [i, i + 1]
    const double dt = t[i + 1] - t[i];
    return dt > 1e-12 ? (angles[i + 1][w] - angles[i][w]) / dt : 0.0;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const double before = i > 0 ? t[i] - t[i - 1] : 0.0, after = i + 1 < n ? t[i + 1] - t[i] : 0.0;
    const double h = 0.5 * (before + after);
    if (h <= 1e-12) continue;
    for (std::size_t w = 0; w < 4; ++w) {
      const double r0 = i > 0 ? rate(i - 1, w) : 0.0, r1 = i + 1 < n ? rate(i, w) : 0.0;
      acc[i] = std::max(acc[i], std::abs(r1 - r0) / h);
    }
  }
  return acc;
}

// The speed profile of a drive: a run of one mode and direction from rest to
// rest, which may join several pieces (`kind` per point: a lane's capped at
// the lane speed, a transition's at the transition speed, a transit's at
// its own cap if any). Per point, the mode's top speed and that cap, the
// lateral acceleration and the wheel speed limit; per interval,
// the steering rate; then the acceleration passes; then, wherever a wheel's
// steering would accelerate beyond its limit, the speeds around that point
// are lowered (the steering acceleration there falls with the square of the
// speed) and the passes run again.
// `s`: the drive's arc lengths; `at`: the wheel setting at each point (its
// mode, curvature and crab angle: drive_settings).
Timing time_run(const std::vector<double>& s, const std::vector<Primitive>& at, const std::vector<SegmentKind>& kind, const MotionModel& model,
                double lane_speed, WheelAngles& wheels, std::vector<WheelAngles>& angles_out) {
  const std::size_t n = s.size();
  const VehicleProfile& prof = model.profile();
  std::vector<double> cap(n);
  angles_out.assign(n, wheels);
  for (std::size_t i = 0; i < n; ++i) {
    const Primitive& q = at[i];
    cap[i] = model.top_speed(q, kind[i]);
    if (kind[i] == SegmentKind::lane) cap[i] = std::min(cap[i], lane_speed);
    wheels = setting(model, q, wheels);
    angles_out[i] = wheels;
  }
  // Steering rate: over each interval every wheel turns by at most rate * dt,
  // and dt >= ds / max(v_i, v_i+1): capping both ends by ds * rate / d(angle) suffices.
  const double rate = prof.steering.rate_max_radps;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    double turn = 0.0;
    for (std::size_t w = 0; w < 4; ++w) turn = std::max(turn, std::abs(angles_out[i + 1][w] - angles_out[i][w]));
    if (turn > 1e-12) {
      const double c = (s[i + 1] - s[i]) * rate / turn;
      cap[i] = std::min(cap[i], c);
      cap[i + 1] = std::min(cap[i + 1], c);
    }
  }
  const double a = prof.drive.max_accel_mps2;
  const double steer_accel = prof.steering.accel_max_radps2;
  Timing tm = speed_profile(cap, s, a);
  for (int round = 0; round < 100; ++round) {
    const std::vector<double> acc = steering_accels(angles_out, tm.t);
    bool lowered = false;
    for (std::size_t i = 0; i < n; ++i) {
      if (acc[i] <= steer_accel) continue;
      const double f = std::min(0.9, std::sqrt(steer_accel / acc[i]));
      for (std::size_t j = i > 0 ? i - 1 : 0; j <= std::min(i + 1, n - 1); ++j) cap[j] = std::min(cap[j], tm.v[j] * f);
      lowered = true;
    }
    if (!lowered) break;
    tm = speed_profile(cap, s, a);
  }
  return tm;
}

// A pivot's samples after `start`: rest to rest in angle at the pivot rate
// and the wheels' acceleration, from time t0.
void append_pivot(Trajectory& out, const Piece& p, const TrajectorySample& start, double t0, const MotionModel& model) {
  std::vector<double> ang(p.poses.size(), 0.0);
  for (std::size_t i = 1; i < p.poses.size(); ++i) ang[i] = ang[i - 1] + std::abs(angle_diff(p.poses[i].yaw_rad, p.poses[i - 1].yaw_rad));
  const double turned = ang.back();
  const double w = model.profile().mode_limits.pivot_yaw_rate_radps;
  const double acc = pivot_yaw_accel_radps2(model.profile());
  const double sign = angle_diff(p.poses.back().yaw_rad, p.poses.front().yaw_rad) >= 0 ? 1.0 : -1.0;
  const RestToRest profile{turned, w, acc};
  for (std::size_t i = 1; i < p.poses.size(); ++i) {
    const double tt = profile.time_at(ang[i]), vv = profile.speed_at(ang[i]);
    TrajectorySample r = start;
    r.x_m = p.poses[i].x_m, r.y_m = p.poses[i].y_m, r.heading_rad = p.poses[i].yaw_rad;
    r.t_s = t0 + tt;
    r.speed_mps = 0.0;
    r.yaw_rate_radps = i + 1 == p.poses.size() ? 0.0 : sign * vv;
    out.samples.push_back(r);
  }
}

// Pieces [first, last) driven as one: their poses joined (each join once),
// and for each point the piece it belongs to (a join: the earlier).
struct Drive {
  Piece path;
  std::vector<std::size_t> owner;
};

// Each point's curvature and wheel setting along a drive: the curvatures of
// each stretch of one mode taken on its own (curvatures(); a crab stretch
// has none, and a counter-phase one rolls into or out of it straight), and
// at a joint the earlier piece's setting (where modes meet, the wheels are
// straight on both sides, within kSameSettingCurvature_1pm).
std::vector<double> drive_curvatures(const std::vector<Piece>& pieces, const Drive& d) {
  const Piece& p = d.path;
  std::vector<double> k(p.poses.size(), 0.0);
  std::size_t from = 0;
  while (from + 1 < p.poses.size()) {
    const SteeringMode mode = pieces[d.owner[from + 1]].mode;
    std::size_t to = from + 1;
    while (to + 1 < p.poses.size() && pieces[d.owner[to + 1]].mode == mode) ++to;
    if (mode == SteeringMode::counter_phase) {
      Piece stretch = sub_piece(p, from, to);
      stretch.mode = mode;
      const std::vector<double> ks = curvatures(stretch, arc_lengths(stretch));
      // A joint a crab run owns (rolling out of it) keeps its crab setting: no curvature.
      for (std::size_t i = from; i <= to; ++i) {
        if (pieces[d.owner[i]].mode == SteeringMode::counter_phase) k[i] = ks[i - from];
      }
    }
    from = to;
  }
  return k;
}

std::vector<Primitive> drive_settings(const std::vector<Piece>& pieces, const Drive& d, const std::vector<double>& k) {
  std::vector<Primitive> at(k.size());
  for (std::size_t i = 0; i < k.size(); ++i) at[i] = primitive_at(pieces[d.owner[i]], k[i], d.path.crab[i]);
  return at;
}

Drive join_pieces(const std::vector<Piece>& pieces, std::size_t first, std::size_t last) {
  Drive d;
  d.path = pieces[first];
  d.path.stops.clear();
  d.owner.assign(d.path.poses.size(), first);
  for (std::size_t j = first + 1; j < last; ++j) {
    d.path.poses.insert(d.path.poses.end(), pieces[j].poses.begin() + 1, pieces[j].poses.end());
    d.path.crab.insert(d.path.crab.end(), pieces[j].crab.begin() + 1, pieces[j].crab.end());
    d.owner.insert(d.owner.end(), pieces[j].poses.size() - 1, j);
  }
  return d;
}

// Builds the trajectory from pieces: each drive (a piece and those that roll
// in after it) timed from rest to rest, and a stop sample before it wherever
// the wheels must re-steer.
Trajectory assemble(const Trajectory& like, const std::vector<Piece>& pieces, const MotionModel& model, double lane_speed) {
  Trajectory out;
  out.vehicle = like.vehicle;
  out.origin_lat_deg = like.origin_lat_deg;
  out.skipped_lanes = like.skipped_lanes;
  out.origin_lon_deg = like.origin_lon_deg;
  WheelAngles wheels{};
  double t0 = like.samples.empty() ? 0.0 : like.samples.front().t_s;
  double s0 = like.samples.empty() ? 0.0 : like.samples.front().s_m;
  const auto push = [&](TrajectorySample q) { out.samples.push_back(q); };
  for (std::size_t first = 0; first < pieces.size();) {
    std::size_t last = first + 1;
    while (!pieces[first].pivot && last < pieces.size() && pieces[last].rolls_in && !pieces[last].pivot) ++last;
    const Drive d = join_pieces(pieces, first, last);
    const Piece& p = d.path;
    const std::vector<double> s = arc_lengths(p);
    const std::vector<double> k = p.pivot ? curvatures(p, s) : drive_curvatures(pieces, d);
    // The re-steer stop before the drive: from the wheels as they are to its first setting.
    const Primitive start_setting = primitive_at(p, k.front(), p.crab.front());
    const WheelAngles target = setting(model, start_setting, wheels);
    const double pause = model.resteer_time_s(wheels, target);
    TrajectorySample q;
    q.x_m = p.poses[0].x_m, q.y_m = p.poses[0].y_m, q.heading_rad = p.poses[0].yaw_rad;
    q.mode = p.mode, q.direction = p.direction, q.kind = p.kind, q.lane_id = p.lane_id;
    q.curvature_1pm = p.pivot ? 0.0 : k.front();
    q.crab_rad = p.crab.front();
    q.s_m = s0;
    q.t_s = t0;
    if (out.samples.empty()) push(q);  // the very first pose
    if (pause > 0.0) {
      t0 += pause;
      q.t_s = t0;
      push(q);
    }
    if (p.pivot) {
      append_pivot(out, p, q, t0, model);
      t0 = out.samples.back().t_s;
      wheels = target;
      first = last;
      continue;
    }
    std::vector<SegmentKind> kind(d.owner.size());
    for (std::size_t i = 0; i < kind.size(); ++i) kind[i] = pieces[d.owner[i]].kind;
    std::vector<WheelAngles> angles;
    const Timing tm = time_run(s, drive_settings(pieces, d, k), kind, model, lane_speed, wheels, angles);
    for (std::size_t i = 1; i < p.poses.size(); ++i) {
      const Piece& of = pieces[d.owner[i]];
      TrajectorySample r = q;
      r.mode = of.mode, r.direction = of.direction, r.kind = of.kind, r.lane_id = of.lane_id;
      r.x_m = p.poses[i].x_m, r.y_m = p.poses[i].y_m, r.heading_rad = p.poses[i].yaw_rad;
      r.s_m = s0 + s[i];
      r.t_s = t0 + tm.t[i];
      r.speed_mps = tm.v[i];
      r.curvature_1pm = k[i];
      r.crab_rad = p.crab[i];
      r.yaw_rate_radps = r.speed_mps * r.curvature_1pm;
      push(r);
    }
    t0 = out.samples.back().t_s;
    s0 = out.samples.back().s_m;
    first = last;
  }
  // Back to straight wheels at the end, as the planner leaves them.
  if (!out.samples.empty()) {
    const double pause = model.resteer_time_s(wheels, WheelAngles{});
    if (pause > 0.0) {
      TrajectorySample r = out.samples.back();
      r.t_s += pause;
      r.mode = SteeringMode::counter_phase, r.curvature_1pm = 0.0, r.crab_rad = 0.0, r.speed_mps = 0.0, r.yaw_rate_radps = 0.0;
      push(r);
    }
  }
  return out;
}

// ---------------------------------------------------------------- cost terms
//
// Points p_i = (x_i, y_i) of one run; ds is the planned spacing.

// Even spacing: (|p_{i+1} - p_i| - ds) / ds. Without it the points slide
// along the path and bunch, and discrete curvature over bunched points is noise.
struct Spacing {
  double w, ds;
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    const T dx = b[0] - a[0], dy = b[1] - a[1];
    r[0] = T(w / ds) * (ceres::sqrt(dx * dx + dy * dy + T(1e-18)) - T(ds));
    return true;
  }
};

// Discrete (Menger) curvature at b: the circle through a, b, c.
template <typename T>
T curvature_at(const T* a, const T* b, const T* c) {
  const T ux = b[0] - a[0], uy = b[1] - a[1], vx = c[0] - b[0], vy = c[1] - b[1];
  const T wx = ux + vx, wy = uy + vy;
  const T denom = ceres::sqrt((ux * ux + uy * uy) * (vx * vx + vy * vy) * (wx * wx + wy * wy) + T(1e-24));
  return T(2) * (ux * vy - uy * vx) / denom;
}

template <typename T>
T hinge(const T& x) {
  return x > T(0) ? x : T(0);
}

// max(0, |k| - k_max): the mode's curvature limit.
struct CurvatureLimit {
  double w, k_max;
  template <typename T>
  bool operator()(const T* a, const T* b, const T* c, T* r) const {
    r[0] = T(w) * hinge(ceres::abs(curvature_at(a, b, c)) - T(k_max));
    return true;
  }
};

// Smoothness: k(c) - k(b), the change of curvature between neighbours
// (continuous curvature is what the steering can follow; second differences
// of the points would instead pull every bend straight).
struct CurvatureChange {
  double w;
  template <typename T>
  bool operator()(const T* a, const T* b, const T* c, const T* d, T* r) const {
    r[0] = T(w) * (curvature_at(b, c, d) - curvature_at(a, b, c));
    return true;
  }
};

// max(0, |k(c) - k(b)| / ds - rate_max): the curvature rate the steering
// follows at the planned speed.
struct CurvatureRate {
  double w, inv_ds, rate_max;
  template <typename T>
  bool operator()(const T* a, const T* b, const T* c, const T* d, T* r) const {
    r[0] = T(w) * hinge(ceres::abs(curvature_at(b, c, d) - curvature_at(a, b, c)) * T(inv_ds) - T(rate_max));
    return true;
  }
};

// The heading at the start of a window that starts at rest: the tangent at
// the first point a of the circle through it and its two neighbours b and c
// (the chord a -> b turned back by half the arc it spans) equals the start
// heading (hx, hy). The first point is held and its neighbours are free to
// lie on the arc of the curvature there, so that the wheels, set to that
// curvature standing, drive the first interval as the poses turn.
struct StartHeading {
  double w, hx, hy;
  template <typename T>
  bool operator()(const T* a, const T* b, const T* c, T* r) const {
    const T ux = b[0] - a[0], uy = b[1] - a[1];
    const T chord = ceres::sqrt(ux * ux + uy * uy + T(1e-18));
    const T half = ceres::asin(T(0.5) * curvature_at(a, b, c) * chord);
    const T chord_dir = ceres::atan2(T(hx) * uy - T(hy) * ux, T(hx) * ux + T(hy) * uy);  // from the heading
    r[0] = T(w) * (chord_dir - half);
    return true;
  }
};

// p_i - p0_i: stay near the planned path.
struct Deviation {
  double w, x0, y0;
  template <typename T>
  bool operator()(const T* p, T* r) const {
    r[0] = T(w) * (p[0] - T(x0));
    r[1] = T(w) * (p[1] - T(y0));
    return true;
  }
};

// max(0, distance from the planned point - half width): the lane corridor.
struct Corridor {
  double w, x0, y0, half_width;
  template <typename T>
  bool operator()(const T* p, T* r) const {
    const T dx = p[0] - T(x0), dy = p[1] - T(y0);
    r[0] = T(w) * hinge(ceres::sqrt(dx * dx + dy * dy + T(1e-18)) - T(half_width));
    return true;
  }
};

using Interpolator = ceres::BiCubicInterpolator<ceres::Grid2D<double, 1>>;

// Clearance of the footprint's covering circles at b, the heading along
// a -> c (a counter-phase run) or fixed (crab): max(0, target - (d - radius))
// per circle, d from the distance field's bicubic interpolation.
struct Clearance {
  const Interpolator* field;
  const maps::GridSpec* grid;
  const std::vector<Vec2>* circles;
  double w, radius, target;
  double fixed_heading;  // NaN: along the path
  // Dynamic: as many residuals as circles; parameters a, b, c.
  template <typename T>
  bool operator()(T const* const* p, T* r) const {
    const T *a = p[0], *b = p[1], *c = p[2];
    T h = std::isnan(fixed_heading) ? ceres::atan2(c[1] - a[1], c[0] - a[0]) : T(fixed_heading);
    const T ch = ceres::cos(h), sh = ceres::sin(h);
    for (std::size_t k = 0; k < circles->size(); ++k) {
      const Vec2 o = (*circles)[k];
      const T x = b[0] + ch * o.x - sh * o.y, y = b[1] + sh * o.x + ch * o.y;
      const T row = (y - T(grid->origin_m.y)) / T(grid->resolution_m) - T(0.5);
      const T col = (x - T(grid->origin_m.x)) / T(grid->resolution_m) - T(0.5);
      T d;
      field->Evaluate(row, col, &d);
      r[k] = T(w) * hinge(T(target + radius) - d);
    }
    return true;
  }
};

// The poses of a piece at a uniform spacing near `spacing` (at least one
// interval), its end poses kept exactly. Tiny planned segments (a few
// millimetres of Reeds-Shepp) disappear, which matters because discrete
// curvature over them is noise.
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

// The corridor a lane piece keeps within, if the options give its lane's.
std::optional<double> corridor_of(const SmootherOptions& o, const Piece& p) {
  if (p.kind != SegmentKind::lane || p.lane_id < 0 || static_cast<std::size_t>(p.lane_id) >= o.corridor_half_width_m.size()) {
    return std::nullopt;
  }
  return o.corridor_half_width_m[static_cast<std::size_t>(p.lane_id)];
}

}  // namespace

std::vector<double> corridor_half_widths(const std::vector<maps::Lane>& lanes) {
  std::vector<double> out;
  out.reserve(lanes.size());
  for (const maps::Lane& l : lanes) out.push_back(l.corridor_half_width_m);
  return out;
}

PathStats path_stats(const Trajectory& t, const MotionModel& model, const FootprintChecker& checker) {
  PathStats st;
  st.steer_rate_limit_radps = model.profile().steering.rate_max_radps;
  st.length_m = t.length_m();
  st.duration_s = t.duration_s();
  st.min_clearance_m = std::numeric_limits<double>::infinity();
  st.steer_accel_limit_radps2 = model.profile().steering.accel_max_radps2;
  WheelAngles wheels{};
  std::optional<WheelAngles> prev;
  std::vector<WheelAngles> angles(t.samples.size());
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    const TrajectorySample& s = t.samples[i];
    st.min_clearance_m = std::min(st.min_clearance_m, checker.clearance(s.pose()));
    const bool moving = s.speed_mps > 0.0 || s.yaw_rate_radps != 0.0;
    if (moving) st.max_curvature_1pm = std::max(st.max_curvature_1pm, std::abs(s.curvature_1pm));
    // A stop: the robot comes to rest here (consecutive samples at rest count once).
    if (i > 0 && i + 1 < t.samples.size() && !moving) {
      const TrajectorySample& b = t.samples[i - 1];
      if (b.speed_mps > 0.0 || b.yaw_rate_radps != 0.0) ++st.stops;
    }
    if (i > 0) {
      const TrajectorySample& a = t.samples[i - 1];
      const double ds = s.s_m - a.s_m;
      if (ds > 1e-9 && a.mode == s.mode && a.direction == s.direction && (a.speed_mps > 0 || s.speed_mps > 0)) {
        st.max_curvature_rate_1pm2 = std::max(st.max_curvature_rate_1pm2, std::abs(s.curvature_1pm - a.curvature_1pm) / ds);
      }
    }
    // The wheels' setting for the sample's geometry (what they must hold or be turning to).
    const auto a = model.wheel_angles(setting_primitive(s), wheels);
    if (a) {
      if (prev && i > 0) {
        const double dt = s.t_s - t.samples[i - 1].t_s;
        if (dt > 1e-9) {
          for (std::size_t w = 0; w < 4; ++w) st.peak_steer_rate_radps[w] = std::max(st.peak_steer_rate_radps[w], std::abs((*a)[w] - (*prev)[w]) / dt);
        }
      }
      wheels = *a;
      prev = a;
    }
    angles[i] = wheels;
  }
  // The steering acceleration over each stretch driven without a stop (the
  // wheels still at its ends, where the robot is at rest).
  std::vector<double> times(t.samples.size());
  for (std::size_t i = 0; i < times.size(); ++i) times[i] = t.samples[i].t_s;
  for (std::size_t first = 0; first + 1 < t.samples.size();) {
    std::size_t last = first;
    while (last + 1 < t.samples.size() && !same_pose(t.samples[last], t.samples[last + 1])) ++last;
    if (last > first) {
      const std::vector<WheelAngles> a(angles.begin() + static_cast<std::ptrdiff_t>(first), angles.begin() + static_cast<std::ptrdiff_t>(last) + 1);
      const std::vector<double> tt(times.begin() + static_cast<std::ptrdiff_t>(first), times.begin() + static_cast<std::ptrdiff_t>(last) + 1);
      for (const double acc : steering_accels(a, tt)) st.peak_steer_accel_radps2 = std::max(st.peak_steer_accel_radps2, acc);
    }
    first = last + 1;
  }
  return st;
}

std::vector<Piece> as_planned(const std::vector<Piece>& pieces) {
  std::vector<Piece> out;
  for (const Piece& p : pieces) {
    for (Piece& q : split_at_stops(p)) out.push_back(std::move(q));
  }
  roll_where_planned(out);
  return out;
}

Trajectory time_parametrize(const Trajectory& t, const MotionModel& model, double lane_speed_mps) {
  validate(t);
  return assemble(t, as_planned(pieces_of(t)), model, lane_speed_mps);
}

namespace {

// The curvature the smoother aims for and the limits it checks against.
struct CurvatureBounds {
  double k_max = 0.0;     // the tightest radius through the exact kinematics
  double k_target = 0.0;  // 3 % inside it, so that the result lands within it
  double rate_max_radps = 0.0;  // the steering's
  double sensitivity = 1e-3;    // of the fastest wheel angle to curvature, rad per 1/m

  explicit CurvatureBounds(const MotionModel& model) {
    k_max = 1.0 / model.capabilities().min_radius_counter_phase_m;
    k_target = 0.97 * k_max;
    // The fastest wheel angle's sensitivity to curvature, through the exact
    // kinematics, at the tightest turn (where it is largest).
    Primitive a, b;
    a.kind = b.kind = PrimitiveKind::arc;
    a.curvature_1pm = 0.95 * k_max;
    b.curvature_1pm = 0.95 * k_max - 0.01;
    const auto wa = model.wheel_angles(a, {}), wb = model.wheel_angles(b, {});
    if (wa && wb) {
      for (std::size_t w = 0; w < 4; ++w) sensitivity = std::max(sensitivity, std::abs((*wa)[w] - (*wb)[w]) / 0.01);
    }
    rate_max_radps = model.profile().steering.rate_max_radps;
  }
  // The curvature rate (1/m per m) the steering follows at this speed.
  [[nodiscard]] double rate_limit(double speed_mps) const { return rate_max_radps / (sensitivity * std::max(speed_mps, 0.05)); }
};

// Counter-phase runs with a bend, long enough to bend smoothly; the rest stay as planned.
bool worth_smoothing(const Piece& p) {
  return !p.pivot && p.mode == SteeringMode::counter_phase && p.poses.size() >= 6 && !straight(p) && arc_lengths(p).back() >= 0.5;
}

// A lane run the steering already follows at the lane speed, so smoothing
// has nothing to give: no planned stop inside (it starts and ends at rest,
// where the wheels take its end curvatures), a curvature within the
// tightest turn's, and between its interior points no change of curvature
// faster than the steering follows (a curved row drawn as a fine polyline
// or an arc; a polyline's corners are not followed and are smoothed).
bool followable_as_planned(const Piece& p, const CurvatureBounds& b, double lane_speed_mps) {
  if (p.kind != SegmentKind::lane || !p.stops.empty()) return false;
  const std::vector<double> s = arc_lengths(p);
  const std::vector<double> k = curvatures(p, s);
  const double limit = b.rate_limit(lane_speed_mps);
  for (std::size_t i = 1; i + 1 < k.size(); ++i) {
    if (std::abs(k[i]) > b.k_target) return false;
    if (i >= 2 && std::abs(k[i] - k[i - 1]) > limit * (s[i] - s[i - 1])) return false;
  }
  return true;
}

// ---------------------------------------------------------------- windows
//
// What is smoothed is a window: consecutive linkable pieces smoothed as one
// path, so that the robot rolls from each into the next with continuous
// curvature. A long piece with nothing to smooth (a straight or followable
// lane) is an anchor: it stays as planned, and only its last and first
// metre join the windows after and before it, so that a transition is
// smoothed together with the ends of the lanes it joins and the curvature
// ramps up as the robot leaves one row and down as it enters the next.

constexpr double kAnchorMin_m = 3.0;  // an anchor is at least this long ...
constexpr double kEdge_m = 1.0;       // ... and lends this much of each end to a window

enum class Role { anchor, edge, member, solo };

struct Part {
  Piece piece;
  Role role = Role::solo;
};

// The index of the first pose at arc length >= at.
std::size_t index_at(const std::vector<double>& s, double at) {
  return static_cast<std::size_t>(std::lower_bound(s.begin(), s.end(), at) - s.begin());
}

// The pieces as parts: anchors split into their edges next to a window and
// their body; pieces a window may take are members; crab runs and pivots solo.
std::vector<Part> parts_of(const std::vector<Piece>& pieces, const std::vector<bool>& to_smooth) {
  const auto material = [&](std::size_t i) { return !pieces[i].pivot && pieces[i].mode == SteeringMode::counter_phase; };
  std::vector<bool> anchor(pieces.size());
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    anchor[i] = material(i) && !to_smooth[i] && pieces[i].stops.empty() && arc_lengths(pieces[i]).back() >= kAnchorMin_m;
  }
  const auto window_side = [&](std::size_t i, std::size_t j) { return material(j) && !anchor[j] && linkable(pieces[std::min(i, j)], pieces[std::max(i, j)]); };
  std::vector<Part> out;
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    const Piece& p = pieces[i];
    if (!anchor[i]) {
      out.push_back({p, material(i) ? Role::member : Role::solo});
      continue;
    }
    const std::vector<double> s = arc_lengths(p);
    const std::size_t last = p.poses.size() - 1;
    const std::size_t head = i > 0 && window_side(i, i - 1) ? std::max<std::size_t>(1, index_at(s, kEdge_m)) : 0;
    const std::size_t tail = i + 1 < pieces.size() && window_side(i, i + 1) ? std::min(last - 1, index_at(s, s.back() - kEdge_m)) : last;
    if (head >= tail) {  // too coarse a polyline to cut: the whole piece stays as planned
      out.push_back({p, Role::anchor});
      continue;
    }
    if (head > 0) {
      out.push_back({sub_piece(p, 0, head), Role::edge});
      out.back().piece.stop_before = p.stop_before;
    }
    out.push_back({sub_piece(p, head, tail), Role::anchor});
    if (head == 0) out.back().piece.stop_before = p.stop_before;
    if (tail < last) out.push_back({sub_piece(p, tail, last), Role::edge});
  }
  return out;
}

struct Window {
  std::size_t first = 0, last = 0;  // parts [first, last)
  bool from_anchor = false, into_anchor = false;  // rolls in from / out into an anchor
  Piece path;                                     // the parts joined and resampled
  std::vector<std::size_t> ends;                  // the index in `path` of each part's last pose
  std::vector<double> ds;                         // per interval: its planned length
  std::vector<std::optional<double>> corridor;    // per pose: the lane corridor it keeps within
  std::vector<double> speed;                      // per pose: the speed planned there
  // Points held at each end: three on an anchor's path; at rest, at the
  // start the first point (its heading a StartHeading term: the robot sets
  // its wheels to the first curvature standing), at the end two, the second
  // to last on the end heading (the wheels straighten over the last interval
  // as the robot comes to rest).
  [[nodiscard]] std::size_t held_front() const { return from_anchor ? 3 : 1; }
  [[nodiscard]] std::size_t held_back() const { return into_anchor ? 3 : 2; }
};

// The maximal runs of linkable edges and members.
std::vector<Window> windows_of(const std::vector<Part>& parts) {
  std::vector<Window> out;
  const auto takes = [&](std::size_t i) { return parts[i].role == Role::edge || parts[i].role == Role::member; };
  for (std::size_t i = 0; i < parts.size();) {
    if (!takes(i)) {
      ++i;
      continue;
    }
    Window w;
    w.first = i;
    w.last = i + 1;
    while (w.last < parts.size() && takes(w.last) && linkable(parts[w.last - 1].piece, parts[w.last].piece)) ++w.last;
    // An edge is cut from its anchor, and lies on its path.
    w.from_anchor = parts[w.first].role == Role::edge && w.first > 0 && parts[w.first - 1].role == Role::anchor;
    w.into_anchor = parts[w.last - 1].role == Role::edge && w.last < parts.size() && parts[w.last].role == Role::anchor;
    out.push_back(w);
    i = w.last;
  }
  return out;
}

// The window's parts joined, as planned (for the worth-smoothing test and notes).
Piece joined(const std::vector<Part>& parts, const Window& w) {
  Piece p = parts[w.first].piece;
  for (std::size_t j = w.first + 1; j < w.last; ++j) {
    const Piece& q = parts[j].piece;
    p.poses.insert(p.poses.end(), q.poses.begin() + 1, q.poses.end());
    p.crab.insert(p.crab.end(), q.crab.begin() + 1, q.crab.end());
  }
  // The notes name the window by its first member: the transition, or the lane that needed smoothing.
  for (std::size_t j = w.first; j < w.last; ++j) {
    if (parts[j].role == Role::member) {
      p.kind = parts[j].piece.kind, p.lane_id = parts[j].piece.lane_id;
      break;
    }
  }
  return p;
}

// Fills the window's path: each part resampled on its own (so every join is
// a point), and where the window starts or ends at rest its second and
// second-to-last points placed along the end headings: at the end, holding
// two points holds position and heading; at the start, the solver's first
// guess (a StartHeading term holds the heading). Next to an anchor three
// points are held, all on the anchor's path: curvature continues from it.
void resample(Window& w, const std::vector<Part>& parts, const SmootherOptions& o, const MotionModel& model) {
  Piece& path = w.path;
  path = parts[w.first].piece;
  path.stops.clear();
  path.poses.clear();
  path.crab.clear();
  w.ends.clear();
  w.ds.clear();
  w.corridor.clear();
  w.speed.clear();
  for (std::size_t j = w.first; j < w.last; ++j) {
    const Piece& q = parts[j].piece;
    const std::vector<Pose2> u = uniform_poses(q, o.spacing_m);
    const std::optional<double> corridor = corridor_of(o, q);
    const double speed = std::min(q.kind == SegmentKind::lane ? o.lane_speed_mps : model.limits().speed_cap_mps(q.kind),
                                  model.profile().mode_limits.counter_phase_mps);
    for (std::size_t i = path.poses.empty() ? 0 : 1; i < u.size(); ++i) {
      if (!path.poses.empty()) w.ds.push_back(std::max(1e-3, seg(path.poses.back(), u[i])));
      path.poses.push_back(u[i]);
      path.crab.push_back(q.crab.front());
      w.corridor.push_back(corridor);
      w.speed.push_back(speed);
    }
    w.ends.push_back(path.poses.size() - 1);
  }
  const std::size_t n = path.poses.size();
  if (n < 5) return;
  const double flip = path.direction == DrivingDirection::reverse ? kPi : 0.0;
  const Pose2 a = path.poses.front(), b = path.poses.back();
  if (!w.from_anchor) {
    path.poses[1].x_m = a.x_m + w.ds.front() * std::cos(a.yaw_rad + flip);
    path.poses[1].y_m = a.y_m + w.ds.front() * std::sin(a.yaw_rad + flip);
  }
  if (!w.into_anchor) {
    path.poses[n - 2].x_m = b.x_m - w.ds.back() * std::cos(b.yaw_rad + flip);
    path.poses[n - 2].y_m = b.y_m - w.ds.back() * std::sin(b.yaw_rad + flip);
  }
}

// One Ceres problem over every window worth smoothing: each window's points
// are parameter blocks, its ends held.
class SmoothingProblem {
 public:
  SmoothingProblem(const MotionModel& model, const FootprintChecker& checker, const SmootherOptions& o)
      : model_(model), checker_(checker), o_(o), bounds_(model),
        grid_(checker.distance_field().values().data(), 0, checker.distance_field().spec().height, 0, checker.distance_field().spec().width),
        field_(grid_) {}

  [[nodiscard]] const CurvatureBounds& bounds() const noexcept { return bounds_; }

  // Adds the residuals of a resampled window; `pts` is its points' storage.
  void add_window(const Window& win, std::vector<std::array<double, 2>>& pts) {
    const Piece& r = win.path;
    const std::size_t n = r.poses.size();
    pts.resize(n);
    for (std::size_t i = 0; i < n; ++i) pts[i] = {r.poses[i].x_m, r.poses[i].y_m};
    const SmootherWeights& w = o_.weights;
    for (std::size_t i = 0; i < n; ++i) {
      problem_.AddParameterBlock(pts[i].data(), 2);
      problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<Deviation, 2, 2>(new Deviation{w.deviation, pts[i][0], pts[i][1]}), nullptr,
                                pts[i].data());
      if (const auto half = win.corridor[i]) {
        problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<Corridor, 1, 2>(new Corridor{w.corridor, pts[i][0], pts[i][1], *half}),
                                  nullptr, pts[i].data());
      }
    }
    for (std::size_t i = 0; i + 1 < n; ++i) {
      problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<Spacing, 1, 2, 2>(new Spacing{w.spacing, win.ds[i]}), nullptr, pts[i].data(),
                                pts[i + 1].data());
    }
    for (std::size_t i = 1; i + 1 < n; ++i) {
      double* a = pts[i - 1].data();
      double* b = pts[i].data();
      double* c = pts[i + 1].data();
      problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<CurvatureLimit, 1, 2, 2, 2>(new CurvatureLimit{w.curvature, bounds_.k_target}),
                                nullptr, a, b, c);
      // Clearance terms only where an obstacle is near enough to matter: the
      // deviation term keeps points within a few decimetres of the plan.
      if (checker_.clearance(r.poses[i]) <= 0.5) add_clearance(a, b, c);
      if (i + 2 < n) {
        double* d = pts[i + 2].data();
        const double ds = 0.5 * (win.ds[i - 1] + win.ds[i + 1]);
        problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<CurvatureChange, 1, 2, 2, 2, 2>(new CurvatureChange{w.smoothness}), nullptr,
                                  a, b, c, d);
        problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<CurvatureRate, 1, 2, 2, 2, 2>(
                                      new CurvatureRate{w.curvature_rate, 1.0 / ds, bounds_.rate_limit(win.speed[i])}),
                                  nullptr, a, b, c, d);
      }
    }
    // The ends are held: their positions and headings, and next to an anchor its curvature.
    for (std::size_t i = 0; i < win.held_front(); ++i) problem_.SetParameterBlockConstant(pts[i].data());
    for (std::size_t i = 0; i < win.held_back(); ++i) problem_.SetParameterBlockConstant(pts[n - 1 - i].data());
    const double flip = r.direction == DrivingDirection::reverse ? kPi : 0.0;
    if (!win.from_anchor) {
      const double h = r.poses.front().yaw_rad + flip;
      problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<StartHeading, 1, 2, 2, 2>(new StartHeading{w.start_heading, std::cos(h), std::sin(h)}),
                                nullptr, pts[0].data(), pts[1].data(), pts[2].data());
    }
  }

  // Solves (single-threaded: the same result on any machine); false when
  // Ceres' solution is not usable. `summary_line` gets the solver's summary.
  bool solve(std::string& summary_line) {
    if (problem_.NumResidualBlocks() == 0) return true;
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    so.max_num_iterations = o_.max_iterations;
    so.function_tolerance = 1e-8;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem_, &summary);
    summary_line = "Ceres: " + std::to_string(summary.iterations.size()) + " iterations, cost " + fixed(summary.initial_cost, 3) + " -> " +
                   fixed(summary.final_cost, 3) + (summary.IsSolutionUsable() ? "" : " (not usable: kept as planned)");
    return summary.IsSolutionUsable();
  }

  // Why a smoothed run cannot be taken (collision, a wheel beyond its range,
  // a kink, uneven points, leaving the corridor), or nothing when it can.
  // `before`: the run as resampled before smoothing.
  [[nodiscard]] std::optional<std::string> refusal(const Piece& candidate, const Window& before) const {
    const std::vector<double> s = arc_lengths(candidate);
    const std::vector<double> k = curvatures(candidate, s);
    for (std::size_t i = 0; i < candidate.poses.size(); ++i) {
      if (checker_.clearance(candidate.poses[i]) < 0.0) return "would collide";
      Primitive arc;
      arc.kind = PrimitiveKind::arc;
      arc.direction = candidate.direction;
      arc.curvature_1pm = k[i];
      if (!model_.wheel_angles(arc, {})) return "would need a wheel beyond its angle limit";
      // The headings must agree: no interval may turn faster than the tightest radius allows.
      if (i > 0 && std::abs(angle_diff(candidate.poses[i].yaw_rad, candidate.poses[i - 1].yaw_rad)) > bounds_.k_max * (s[i] - s[i - 1]) * 1.05 + 1e-9) {
        return "would kink (a heading step beyond the tightest turn)";
      }
      // Points stay about evenly spaced: a trajectory's samples are at most 1.5 spacings apart.
      if (i > 0 && s[i] - s[i - 1] > 1.4 * o_.spacing_m) return "would spread its points unevenly";
      const Pose2& planned = before.path.poses[i];
      if (before.corridor[i] && std::hypot(candidate.poses[i].x_m - planned.x_m, candidate.poses[i].y_m - planned.y_m) > *before.corridor[i]) {
        return "would leave the lane corridor";
      }
    }
    return std::nullopt;
  }

 private:
  void add_clearance(double* a, double* b, double* c) {
    const int nc = static_cast<int>(checker_.circle_centres().size());
    auto* clear = new ceres::DynamicAutoDiffCostFunction<Clearance>(
        new Clearance{&field_, &checker_.distance_field().spec(), &checker_.circle_centres(), o_.weights.clearance, checker_.circle_radius_m(),
                      checker_.margin_m() + o_.target_clearance_m, std::numeric_limits<double>::quiet_NaN()});
    clear->AddParameterBlock(2);
    clear->AddParameterBlock(2);
    clear->AddParameterBlock(2);
    clear->SetNumResiduals(nc);
    problem_.AddResidualBlock(clear, nullptr, a, b, c);
  }

  const MotionModel& model_;
  const FootprintChecker& checker_;
  const SmootherOptions& o_;
  CurvatureBounds bounds_;
  ceres::Grid2D<double, 1> grid_;
  Interpolator field_;
  ceres::Problem problem_;
};

// The note for a window kept as planned. A transition carries the lane it
// leads to; the last leads to none.
std::string kept_note(const Piece& kept, const std::string& why) {
  const std::string which =
      kept.lane_id >= 0 ? (kept.kind == SegmentKind::lane ? " of lane " : " into lane ") + std::to_string(kept.lane_id) : " to the end";
  return "a " + std::string(to_string(kept.kind)) + " run" + which + " kept as planned: smoothing " + why;
}

// The windows' pieces as smoothed (or, refused or not smoothed, as planned
// with their stops) and the anchors between, in order, each marked where the
// robot rolls into it.
std::vector<Piece> assemble_parts(const std::vector<Part>& parts, const std::vector<Window>& windows, const std::vector<std::optional<Piece>>& smoothed) {
  std::vector<Piece> out;
  std::vector<bool> rolled;  // set by a smoothed window, per output piece
  std::size_t wi = 0;
  for (std::size_t i = 0; i < parts.size();) {
    if (wi < windows.size() && windows[wi].first == i) {
      const Window& w = windows[wi];
      if (const auto& path = smoothed[wi]) {
        std::size_t from = 0;
        for (std::size_t j = w.first; j < w.last; ++j) {
          Piece q = parts[j].piece;
          const std::size_t to = w.ends[j - w.first];
          q.poses.assign(path->poses.begin() + static_cast<std::ptrdiff_t>(from), path->poses.begin() + static_cast<std::ptrdiff_t>(to) + 1);
          q.crab.assign(q.poses.size(), parts[j].piece.crab.front());
          q.stops.clear();
          out.push_back(std::move(q));
          rolled.push_back(j > w.first || w.from_anchor);
          from = to;
        }
      } else {
        for (std::size_t j = w.first; j < w.last; ++j) {
          for (Piece& q : split_at_stops(parts[j].piece)) {
            out.push_back(std::move(q));
            rolled.push_back(false);
          }
        }
      }
      i = w.last;
      // The anchor a smoothed window ends in is rolled into.
      if (smoothed[wi] && w.into_anchor && i < parts.size()) {
        const std::size_t at = out.size();
        for (Piece& q : split_at_stops(parts[i].piece)) {
          out.push_back(std::move(q));
          rolled.push_back(false);
        }
        rolled[at] = true;
        ++i;
      }
      ++wi;
      continue;
    }
    for (Piece& q : split_at_stops(parts[i].piece)) {
      out.push_back(std::move(q));
      rolled.push_back(false);
    }
    ++i;
  }
  roll_where_planned(out);
  for (std::size_t i = 0; i < out.size(); ++i) out[i].rolls_in = out[i].rolls_in || rolled[i];
  return out;
}

}  // namespace

void SmootherOptions::validate() const {
  require_option_in("SmootherOptions::lane_speed_mps", lane_speed_mps, 0.0, 20.0, true, "m/s");
  require_option_in("SmootherOptions::spacing_m", spacing_m, 0.0, 5.0, true, "m");
  require_option_in("SmootherOptions::target_clearance_m", target_clearance_m, 0.0, 1.0, false, "m");
  require_option_in("SmootherOptions::max_iterations", max_iterations, 1.0, 100000.0, false, "");
}

SmoothResult smooth(const Trajectory& planned, const MotionModel& model, const FootprintChecker& checker, const SmootherOptions& o) {
  o.validate();
  validate(planned);
  SmoothResult result;
  result.before = path_stats(planned, model, checker);
  const std::vector<Piece> pieces = pieces_of(planned);
  SmoothingProblem problem(model, checker, o);
  std::vector<bool> to_smooth(pieces.size());
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    to_smooth[i] = worth_smoothing(pieces[i]) && !followable_as_planned(pieces[i], problem.bounds(), o.lane_speed_mps);
  }
  const std::vector<Part> parts = parts_of(pieces, to_smooth);
  std::vector<Window> windows = windows_of(parts);
  result.runs_needing_none = static_cast<int>(std::count_if(parts.begin(), parts.end(), [](const Part& p) { return p.role == Role::anchor || p.role == Role::solo; }));
  std::vector<std::vector<std::array<double, 2>>> points(windows.size());
  std::vector<bool> optimised(windows.size(), false);
  for (std::size_t wi = 0; wi < windows.size(); ++wi) {
    Window& w = windows[wi];
    if (!worth_smoothing(joined(parts, w))) {
      ++result.runs_needing_none;
      continue;
    }
    resample(w, parts, o, model);
    if (w.path.poses.size() < w.held_front() + w.held_back() + 1) {
      ++result.runs_needing_none;
      continue;
    }
    optimised[wi] = true;
    problem.add_window(w, points[wi]);
  }
  const bool usable = problem.solve(result.solver);
  std::vector<std::optional<Piece>> smoothed(windows.size());
  const auto refuse = [&](std::size_t wi, const std::string& why) {
    ++result.runs_refused;
    ++result.refused_because[why];
    result.notes.push_back(kept_note(joined(parts, windows[wi]), why));
  };
  // Take each smoothed window only if the checks pass.
  for (std::size_t wi = 0; wi < windows.size(); ++wi) {
    if (!optimised[wi]) continue;
    if (!usable) {
      refuse(wi, "found no usable solution (Ceres)");
      continue;
    }
    Piece candidate = windows[wi].path;
    for (std::size_t i = 0; i < candidate.poses.size(); ++i) candidate.poses[i].x_m = points[wi][i][0], candidate.poses[i].y_m = points[wi][i][1];
    derive_headings(candidate);
    if (const auto why = problem.refusal(candidate, windows[wi])) {
      refuse(wi, *why);
    } else {
      smoothed[wi] = std::move(candidate);
      ++result.runs_smoothed;
    }
  }
  result.trajectory = assemble(planned, assemble_parts(parts, windows, smoothed), model, o.lane_speed_mps);
  validate(result.trajectory);
  result.after = path_stats(result.trajectory, model, checker);
  return result;
}

}  // namespace rowpilot::planner
