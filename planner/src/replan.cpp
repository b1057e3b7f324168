#include "rowpilot/planner/replan.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/planner/sweep.hpp"
#include "time_parametrization.hpp"

namespace rowpilot::planner {

namespace {

// How straight the lane must run under a dodge, which keeps its heading: its
// samples within this of the line through the first, and of its heading.
constexpr double kStraightM = 0.01;
constexpr double kStraightRad = 2e-3;
// The crab angles a shift is tried at (at most the vehicle's), degrees.
constexpr std::array<double, 7> kCrabDeg{10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0};
// Run-ups tried before the shift when the plan's speed needs braking to
// the crab ramp's, m; and how far the shift is moved out from the obstacle
// when the footprint turning into it comes too close.
constexpr std::array<double, 4> kRunUpM{0.0, 1.0, 2.5, 5.0};
constexpr std::array<double, 4> kWidenM{0.0, 0.3, 0.8, 1.5};

// A lane sample a dodge may replace: driven forwards in counter-phase on
// straight wheels, in the lane `lane`.
bool plain_lane_sample(const TrajectorySample& s, int lane) {
  return s.kind == SegmentKind::lane && s.lane_id == lane && s.mode == SteeringMode::counter_phase &&
         s.direction == DrivingDirection::forward && std::abs(s.crab_rad) < 1e-9 && std::abs(s.curvature_1pm) < kSameSettingCurvature_1pm;
}

// The lane's frame at a sample: distances along and to the left of its heading.
struct LaneFrame {
  Vec2 origin, along, left;
  explicit LaneFrame(const TrajectorySample& s)
      : origin{s.x_m, s.y_m}, along{std::cos(s.heading_rad), std::sin(s.heading_rad)}, left{-along.y, along.x} {}
  [[nodiscard]] double station(const TrajectorySample& s) const noexcept { return (Vec2{s.x_m, s.y_m} - origin).dot(along); }
  [[nodiscard]] double lateral(const TrajectorySample& s) const noexcept { return (Vec2{s.x_m, s.y_m} - origin).dot(left); }
  [[nodiscard]] Pose2 at(double station_m, double lateral_m, double heading) const noexcept {
    const Vec2 p = origin + along * station_m + left * lateral_m;
    return {p.x, p.y, heading};
  }
};

// The sideways shift at crab angle `crab` (its sign the shift's) by `offset`:
// a ramp into the crab, a crab, a ramp out; nullopt when the two ramps alone
// shift further.
std::optional<Maneuver> shift(const MotionModel& model, double crab, double offset) {
  const Primitive in = model.crab_ramp(0.0, crab, DrivingDirection::forward);
  const Primitive out = model.crab_ramp(crab, 0.0, DrivingDirection::forward);
  const double ramps = std::abs(end_pose({}, Maneuver{{in, out}}).y_m);
  if (ramps > std::abs(offset)) return std::nullopt;
  Primitive crabbing;
  crabbing.kind = PrimitiveKind::crab;
  crabbing.crab_rad = crab;
  crabbing.length_m = (std::abs(offset) - ramps) / std::sin(std::abs(crab));
  return Maneuver{{in, crabbing, out}};
}

// The shortest shift (along the lane) by `offset`: at the crab angle that
// gives it, or for an offset the smallest angle's ramps overshoot, at the
// angle whose ramps alone give it (found by bisection).
std::optional<Maneuver> shortest_shift(const MotionModel& model, double offset) {
  const double sign = offset >= 0.0 ? 1.0 : -1.0;
  std::optional<Maneuver> best;
  double best_x = std::numeric_limits<double>::infinity();
  for (const double deg : kCrabDeg) {
    const double crab = deg_to_rad(deg);
    if (crab > model.max_crab_rad()) break;
    if (auto m = shift(model, sign * crab, offset)) {
      const double x = end_pose({}, *m).x_m;
      if (x < best_x) best_x = x, best = std::move(m);
    }
  }
  if (best) return best;
  double lo = 1e-3, hi = std::min(deg_to_rad(kCrabDeg.front()), model.max_crab_rad());
  for (int i = 0; i < 40; ++i) {
    const double mid = 0.5 * (lo + hi);
    const Maneuver ramps{
        {model.crab_ramp(0.0, sign * mid, DrivingDirection::forward), model.crab_ramp(sign * mid, 0.0, DrivingDirection::forward)}};
    (std::abs(end_pose({}, ramps).y_m) > std::abs(offset) ? hi : lo) = mid;
  }
  const double crab = sign * lo;
  Maneuver ramps{{model.crab_ramp(0.0, crab, DrivingDirection::forward), model.crab_ramp(crab, 0.0, DrivingDirection::forward)}};
  if (std::abs(std::abs(end_pose({}, ramps).y_m) - std::abs(offset)) > 0.005) return std::nullopt;
  return ramps;
}

Maneuver mirrored(const Maneuver& m) {
  Maneuver r = m;
  for (Primitive& p : r.primitives) p.crab_rad = -p.crab_rad, p.crab_end_rad = -p.crab_end_rad;
  return r;
}

Primitive straight(double length_m) {
  Primitive p;
  p.kind = PrimitiveKind::straight;
  p.length_m = length_m;
  return p;
}

// The maneuver's samples after `from` (which `out` ends with), every
// `spacing` or closer, each like `from` but for its pose, mode and crab.
void append_rolled(std::vector<TrajectorySample>& out, const Maneuver& m, double spacing) {
  const TrajectorySample like = out.back();
  Pose2 at = like.pose();
  for (const Primitive& p : m.primitives) {
    if (p.length_m <= 0.0) continue;
    const int n = std::max(1, static_cast<int>(std::ceil(p.length_m / spacing)));
    for (int k = 1; k <= n; ++k) {
      const double u = p.length_m * k / n;
      const Pose2 pose = advance(at, p, u);
      TrajectorySample q = like;
      q.x_m = pose.x_m, q.y_m = pose.y_m, q.heading_rad = pose.yaw_rad;
      q.mode = p.mode();
      q.crab_rad = p.crab_at(u);
      q.curvature_1pm = 0.0;
      out.push_back(q);
    }
    at = advance(at, p, p.length_m);
  }
}

std::string side_of(double offset) { return offset >= 0.0 ? "left" : "right"; }

}  // namespace

Replanner::Replanner(const maps::FieldLayout& layout, const VehicleProfile& vehicle, const DodgeOptions& options)
    : distance_(layout.distance),
      low_crop_(layout.low_crop),
      checker_(*distance_, vehicle.geometry, layout.clearance_margin_m, low_crop_),
      model_(vehicle, options.limits),
      vehicle_(vehicle),
      options_(options),
      margin_(options.obstacle_margin_m.value_or(vehicle.safety.obstacle_margin_m)),
      lanes_(layout.lanes) {}

DodgeResult Replanner::dodge(const Trajectory& plan, std::size_t earliest, std::size_t blocked,
                             const std::vector<maps::LiveObstacle>& obstacles) const {
  const auto& S = plan.samples;
  DodgeResult result;
  const auto refuse = [&](std::string why) {
    result.why_not = std::move(why);
    return result;
  };
  if (blocked >= S.size() || obstacles.empty()) return refuse("nothing blocks the plan there");
  const TrajectorySample& hit = S[blocked];
  const int lane = hit.lane_id;
  if (hit.kind != SegmentKind::lane || lane < 0) return refuse("it blocks a " + std::string(to_string(hit.kind)) + ", not a lane");
  const std::string lane_name = static_cast<std::size_t>(lane) < plan.lanes.size() ? "'" + plan.lanes[static_cast<std::size_t>(lane)] + "'"
                                                                                   : "#" + std::to_string(lane);
  if (!plain_lane_sample(hit, lane)) return refuse("lane " + lane_name + " is not driven forwards on straight wheels there");

  // The stretch of the lane around the blocked sample that a dodge may replace.
  std::size_t first = blocked, last = blocked;
  while (first > 0 && plain_lane_sample(S[first - 1], lane) && S[first].speed_mps > 0.0) --first;
  while (last + 1 < S.size() && plain_lane_sample(S[last + 1], lane) && S[last].speed_mps > 0.0) ++last;
  first = std::max(first, std::min(earliest, blocked));

  const Geometry& geometry = vehicle_.geometry;
  const double reach = 0.5 * std::hypot(geometry.footprint_length_m, geometry.footprint_width_m);
  // The new samples no further apart than the plan's own there (at most 0.1 m).
  const double spacing = blocked > 0 ? std::clamp(std::abs(S[blocked].s_m - S[blocked - 1].s_m), 0.02, 0.1) : 0.1;
  const double sweep_slack = 0.5 * spacing;
  const auto obstacle_clear = [&](const Pose2& pose, double within, const maps::LiveObstacle** by = nullptr) {
    for (const maps::LiveObstacle& o : obstacles) {
      if (std::hypot(pose.x_m - o.centre.x, pose.y_m - o.centre.y) > reach + o.radius_m + within) continue;
      if (maps::obstacle_clearance(o, geometry, pose) < within) {
        if (by != nullptr) *by = &o;
        return false;
      }
    }
    return true;
  };

  // The run of blocked samples from `blocked` on, in the frame of the lane there.
  const LaneFrame frame(hit);
  const maps::LiveObstacle* obstacle = nullptr;
  obstacle_clear(hit.pose(), margin_ + sweep_slack, &obstacle);
  if (obstacle == nullptr) return refuse("sample " + std::to_string(blocked) + " is clear of every obstacle");
  const double blocked_from = 0.0;  // the frame's origin
  double blocked_to = 0.0;
  for (std::size_t i = blocked; i <= last; ++i) {
    if (obstacle_clear(S[i].pose(), margin_ + sweep_slack)) {
      // Clear here; blocked again within a footprint's length: one obstacle group.
      bool again = false;
      for (std::size_t j = i + 1; j <= last && frame.station(S[j]) < frame.station(S[i]) + geometry.footprint_length_m; ++j) {
        if (!obstacle_clear(S[j].pose(), margin_ + sweep_slack)) again = true;
      }
      if (!again) break;
    }
    blocked_to = frame.station(S[i]);
  }

  // The smallest sideways offset, either side, at which the footprint passes
  // the whole blocked run clear of the obstacles and of the rows.
  const double heading = hit.heading_rad;
  const auto pass_clear = [&](double offset) {
    for (double st = blocked_from - spacing; st <= blocked_to + spacing + 1e-9; st += 0.5 * spacing) {
      const Pose2 pose = frame.at(st, offset, heading);
      if (checker_.clearance(pose) < 0.0 || !obstacle_clear(pose, margin_ + sweep_slack)) return false;
    }
    return true;
  };
  // No further than the lane's corridor: the room its centre line has before the footprint meets a row.
  const double room = static_cast<std::size_t>(lane) < lanes_.size() ? lanes_[static_cast<std::size_t>(lane)].corridor_half_width_m
                                                                     : geometry.footprint_width_m;
  const double toward = (obstacle->centre - frame.origin).dot(frame.left);  // which side the obstacle stands
  std::optional<double> offset;
  for (double d = options_.offset_step_m; d <= room + 1e-9 && !offset; d += options_.offset_step_m) {
    // Away from the obstacle first.
    for (const double side : toward >= 0.0 ? std::array<double, 2>{-1.0, 1.0} : std::array<double, 2>{1.0, -1.0}) {
      if (pass_clear(side * d)) {
        offset = side * d;
        break;
      }
    }
  }
  if (!offset) {
    return refuse("lane " + lane_name + " leaves no room beside '" + obstacle->id + "': no sideways offset up to " + fixed(room, 2) +
                  " m (its corridor) passes it " + fixed(margin_, 2) + " m clear without touching the rows");
  }
  const std::optional<Maneuver> in = shortest_shift(model_, *offset);
  if (!in) return refuse("no crab shift of " + fixed(*offset, 2) + " m within the steering's limits");
  const Maneuver out = mirrored(*in);
  const double shift_m = end_pose({}, *in).x_m;
  const double earliest_station = frame.station(S[std::max(first, std::min(earliest, S.size() - 1))]);

  std::string last_why;
  for (const double widen : kWidenM) {
    for (const double run_up : kRunUpM) {
      // Leave the lane's line at a sample, so that the shift is done by the blocked run.
      const double leave_by = blocked_from - widen - shift_m - run_up;
      std::size_t a = blocked;
      while (a > first && frame.station(S[a]) > leave_by) --a;
      if (frame.station(S[a]) > leave_by + 1e-9 || a < earliest) {
        if (!last_why.empty()) return refuse(last_why);  // what a tighter dodge met
        return refuse("'" + obstacle->id + "' is too close: the dodge needs " + fixed(blocked_from - leave_by, 2) + " m before it, " +
                      fixed(std::max(0.0, blocked_from - earliest_station), 2) + " m are left");
      }
      std::size_t c = blocked;
      while (c < last && frame.station(S[c]) < blocked_to + widen + shift_m) ++c;
      if (frame.station(S[c]) < blocked_to + widen + shift_m - 1e-9) {
        return refuse("no room to shift back before lane " + lane_name + " ends");
      }
      // The lane must run straight under it: the dodge keeps its heading.
      const LaneFrame chord(S[a]);
      bool straight_lane = true;
      for (std::size_t i = a; i <= c && straight_lane; ++i) {
        straight_lane =
            std::abs(chord.lateral(S[i])) <= kStraightM && std::abs(angle_diff(S[i].heading_rad, S[a].heading_rad)) <= kStraightRad;
      }
      if (!straight_lane) return refuse("lane " + lane_name + " bends under the dodge");
      const double along = chord.station(S[c]);
      const double middle = along - run_up - 2.0 * shift_m;
      Maneuver m;
      if (run_up > 0.0) m.primitives.push_back(straight(run_up));
      m.primitives.insert(m.primitives.end(), in->primitives.begin(), in->primitives.end());
      m.primitives.push_back(straight(middle));
      m.primitives.insert(m.primitives.end(), out.primitives.begin(), out.primitives.end());

      // Clear of the rows and of every obstacle all along.
      bool clear = true;
      Pose2 worst{};
      for_each_pose(S[a].pose(), m, 0.5 * spacing, reach, [&](const Pose2& pose, std::size_t) {
        if (clear && (checker_.clearance(pose) < 0.0 || !obstacle_clear(pose, margin_ + sweep_slack))) clear = false, worst = pose;
      });
      if (!clear) {
        last_why = "the shift comes within " + fixed(margin_, 2) + " m of an obstacle or touches a row at (" + fixed(worst.x_m, 2) + ", " +
                   fixed(worst.y_m, 2) + ")";
        break;  // shift further from it
      }
      std::vector<TrajectorySample> stretch{S[a]};
      append_rolled(stretch, m, spacing);
      const TrajectorySample& end = S[c];
      if (std::hypot(stretch.back().x_m - end.x_m, stretch.back().y_m - end.y_m) > 2.0 * kStraightM) {
        return refuse("the dodge does not come back onto lane " + lane_name);
      }
      {
        TrajectorySample& back = stretch.back();
        back.x_m = end.x_m, back.y_m = end.y_m, back.heading_rad = end.heading_rad;
        back.mode = end.mode, back.crab_rad = end.crab_rad, back.curvature_1pm = end.curvature_1pm;
      }
      double lane_speed = 0.0;
      for (std::size_t i = a; i <= c; ++i) lane_speed = std::max(lane_speed, S[i].speed_mps);
      if (!smoothing::time_rolled(stretch, model_, lane_speed, S[a].speed_mps, end.speed_mps)) {
        last_why = "the crab ramps need the robot slower than the plan at the lane's speed";
        continue;  // a longer run-up
      }

      Splice sp;
      Trajectory& t = sp.trajectory;
      t.vehicle = plan.vehicle;
      t.origin_lat_deg = plan.origin_lat_deg;
      t.origin_lon_deg = plan.origin_lon_deg;
      t.field = plan.field;
      t.lanes = plan.lanes;
      t.skipped_lanes = plan.skipped_lanes;
      t.samples.reserve(S.size() + stretch.size());
      t.samples.insert(t.samples.end(), S.begin(), S.begin() + static_cast<std::ptrdiff_t>(a));
      t.samples.insert(t.samples.end(), stretch.begin(), stretch.end());
      const double dt = stretch.back().t_s - end.t_s, ds = stretch.back().s_m - end.s_m;
      for (std::size_t i = c + 1; i < S.size(); ++i) {
        TrajectorySample q = S[i];
        q.t_s += dt;
        q.s_m += ds;
        t.samples.push_back(q);
      }
      sp.first = a + 1;
      sp.rejoin = a + stretch.size() - 1;
      sp.rejoin_old = c;
      sp.offset_m = *offset;
      sp.crab_rad = in->primitives.front().crab_end_rad;
      sp.ahead_m = std::max(0.0, frame.station(S[a]) + run_up - earliest_station);
      sp.length_m = stretch.back().s_m - stretch.front().s_m;
      sp.delay_s = dt;
      sp.obstacle = obstacle->id;
      sp.text = "dodging '" + obstacle->id + "' " + fixed(std::abs(*offset), 2) + " m to the " + side_of(*offset) + " in lane " +
                lane_name + ": a crab shift at " + fixed(rad_to_deg(std::abs(sp.crab_rad)), 0) + " deg, " + fixed(middle, 2) +
                " m past it and back, " + fixed(sp.length_m, 2) + " m from " + fixed(sp.ahead_m, 2) + " m on, " + fixed(dt, 2) + " s later";
      result.splice = std::move(sp);
      return result;
    }
  }
  return refuse(last_why);
}

}  // namespace rowpilot::planner
