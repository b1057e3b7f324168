#include "time_parametrization.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/planner/smoother.hpp"

namespace rowpilot::planner {
namespace smoothing {
namespace {

// The speed profile of a drive from `v_first` to `v_last` (rest to rest by
// default) under per-point speed caps and the acceleration limit (a forward
// and a backward pass), and the times. The end speeds are kept even where
// the caps or the passes would lower them: the caller checks.
struct Timing {
  std::vector<double> v, t;
  bool ends_hold = true;  // the end speeds asked for are within the caps and the acceleration
};

Timing speed_profile(const std::vector<double>& cap, const std::vector<double>& s, double a, double v_first = 0.0, double v_last = 0.0) {
  const std::size_t n = s.size();
  Timing tm;
  tm.v.assign(n, 0.0);
  tm.t.assign(n, 0.0);
  for (std::size_t i = 1; i + 1 < n; ++i) tm.v[i] = cap[i];
  tm.v[0] = v_first;
  tm.v[n - 1] = v_last;
  for (std::size_t i = 1; i + 1 < n; ++i) tm.v[i] = std::min(tm.v[i], std::sqrt(tm.v[i - 1] * tm.v[i - 1] + 2 * a * (s[i] - s[i - 1])));
  for (std::size_t i = n - 1; i-- > 1;) tm.v[i] = std::min(tm.v[i], std::sqrt(tm.v[i + 1] * tm.v[i + 1] + 2 * a * (s[i + 1] - s[i])));
  for (std::size_t i = 1; i < n; ++i) {
    const double ds = s[i] - s[i - 1], vm = tm.v[i - 1] + tm.v[i];
    // Both ends at rest over a single interval (a drive of two points): a triangle at the acceleration limit.
    tm.t[i] = tm.t[i - 1] + (vm > 1e-12 ? 2.0 * ds / vm : 2.0 * std::sqrt(ds / a));
  }
  return tm;
}

}  // namespace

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

namespace {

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
Timing time_run(const std::vector<double>& s, const std::vector<Primitive>& at, const std::vector<SegmentKind>& kind,
                const MotionModel& model, double lane_speed, WheelAngles& wheels, std::vector<WheelAngles>& angles_out,
                double v_first = 0.0, double v_last = 0.0) {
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
  Timing tm = speed_profile(cap, s, a, v_first, v_last);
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
    tm = speed_profile(cap, s, a, v_first, v_last);
  }
  // Whether the end speeds held: each is within its cap, and the passes
  // (which leave the ends alone) reach it from the point beside it.
  const double reach_first = std::sqrt(tm.v[1] * tm.v[1] + 2 * a * (s[1] - s[0]));
  const double reach_last = std::sqrt(tm.v[n - 2] * tm.v[n - 2] + 2 * a * (s[n - 1] - s[n - 2]));
  tm.ends_hold = v_first <= std::min(cap[0], reach_first) + 1e-9 && v_last <= std::min(cap[n - 1], reach_last) + 1e-9;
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

}  // namespace

Trajectory assemble(const Trajectory& like, const std::vector<Piece>& pieces, const MotionModel& model, double lane_speed) {
  Trajectory out = without_samples(like);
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

bool time_rolled(std::vector<TrajectorySample>& samples, const MotionModel& model, double lane_speed, double v_first, double v_last) {
  const std::size_t n = samples.size();
  if (n < 2) return false;
  std::vector<double> s(n, 0.0);
  std::vector<Primitive> at(n);
  std::vector<SegmentKind> kind(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) s[i] = s[i - 1] + std::hypot(samples[i].x_m - samples[i - 1].x_m, samples[i].y_m - samples[i - 1].y_m);
    at[i] = setting_primitive(samples[i]);
    kind[i] = samples[i].kind;
  }
  WheelAngles wheels = setting(model, at.front(), WheelAngles{});
  std::vector<WheelAngles> angles;
  const Timing tm = time_run(s, at, kind, model, lane_speed, wheels, angles, v_first, v_last);
  if (!tm.ends_hold) return false;
  const double t0 = samples.front().t_s, s0 = samples.front().s_m;
  for (std::size_t i = 0; i < n; ++i) {
    TrajectorySample& q = samples[i];
    q.t_s = t0 + tm.t[i];
    q.s_m = s0 + s[i];
    q.speed_mps = tm.v[i];
    q.yaw_rate_radps = q.speed_mps * q.curvature_1pm;
  }
  return true;
}

std::vector<Piece> as_planned(const std::vector<Piece>& pieces) {
  std::vector<Piece> out;
  for (const Piece& p : pieces) {
    for (Piece& q : split_at_stops(p)) out.push_back(std::move(q));
  }
  roll_where_planned(out);
  return out;
}

}  // namespace smoothing

using namespace smoothing;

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
          for (std::size_t w = 0; w < 4; ++w)
            st.peak_steer_rate_radps[w] = std::max(st.peak_steer_rate_radps[w], std::abs((*a)[w] - (*prev)[w]) / dt);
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
      const std::vector<WheelAngles> a(angles.begin() + static_cast<std::ptrdiff_t>(first),
                                       angles.begin() + static_cast<std::ptrdiff_t>(last) + 1);
      const std::vector<double> tt(times.begin() + static_cast<std::ptrdiff_t>(first),
                                   times.begin() + static_cast<std::ptrdiff_t>(last) + 1);
      for (const double acc : steering_accels(a, tt)) st.peak_steer_accel_radps2 = std::max(st.peak_steer_accel_radps2, acc);
    }
    first = last + 1;
  }
  return st;
}

Trajectory time_parametrize(const Trajectory& t, const MotionModel& model, double lane_speed_mps) {
  validate(t);
  return assemble(t, as_planned(pieces_of(t)), model, lane_speed_mps);
}

}  // namespace rowpilot::planner
