#include "rowpilot/planner/replan.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <utility>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/planner/plan.hpp"
#include "rowpilot/planner/sweep.hpp"
#include "rowpilot/planner/transition.hpp"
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

// Which obstacle comes within a distance of the footprint at a pose, by
// the exact clearance after a quick test of their enclosing circles.
struct ObstacleProbe {
  const std::vector<maps::LiveObstacle>& obstacles;
  const Geometry& geometry;
  [[nodiscard]] const maps::LiveObstacle* first_within(const Pose2& pose, double within) const {
    const double reach = 0.5 * std::hypot(geometry.footprint_length_m, geometry.footprint_width_m);
    for (const maps::LiveObstacle& o : obstacles) {
      if (std::hypot(pose.x_m - o.centre.x, pose.y_m - o.centre.y) > reach + o.radius_m + within) continue;
      if (maps::obstacle_clearance(o, geometry, pose) < within) return &o;
    }
    return nullptr;
  }
};

// Where the run of blocked samples from `blocked` (to `last` at most) ends,
// along `frame`: obstacles less than a footprint's length apart are one.
double blocked_run_end(const std::vector<TrajectorySample>& S, std::size_t blocked, std::size_t last, const LaneFrame& frame,
                       const ObstacleProbe& probe, double within) {
  double to = 0.0;
  for (std::size_t i = blocked; i <= last; ++i) {
    if (probe.first_within(S[i].pose(), within) == nullptr) {
      bool again = false;  // blocked again within a footprint's length
      for (std::size_t j = i + 1; j <= last && frame.station(S[j]) < frame.station(S[i]) + probe.geometry.footprint_length_m; ++j) {
        if (probe.first_within(S[j].pose(), within) != nullptr) again = true;
      }
      if (!again) break;
    }
    to = frame.station(S[i]);
  }
  return to;
}

// The smallest sideways offset, in steps of `step` up to `room`, either
// side (away from `obstacle_at` first), at which the footprint along
// stations [run.first, run.second] of `frame`, every `every` metres, is
// `clear`.
std::optional<double> smallest_offset(const LaneFrame& frame, double heading, std::pair<double, double> run, double every, double room,
                                      double step, Vec2 obstacle_at, const std::function<bool(const Pose2&)>& clear) {
  const auto pass_clear = [&](double offset) {
    for (double st = run.first; st <= run.second + 1e-9; st += every) {
      if (!clear(frame.at(st, offset, heading))) return false;
    }
    return true;
  };
  const double toward = (obstacle_at - frame.origin).dot(frame.left);
  for (double d = step; d <= room + 1e-9; d += step) {
    for (const double side : toward >= 0.0 ? std::array<double, 2>{-1.0, 1.0} : std::array<double, 2>{1.0, -1.0}) {
      if (pass_clear(side * d)) return side * d;
    }
  }
  return std::nullopt;
}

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

// Obstacles stamped into a copy of the distance field, each grown by
// `grow_m`: every cell within `reach_m` of one takes its signed distance to
// the grown obstacle where that is smaller. Exact where a check can tell
// (the checks need no more than a footprint circle's radius and the margin
// of clearance); beyond reach_m a cell keeps its distance to the field's own
// obstacles, which may be larger than to the new one.
maps::DistanceField with_obstacles(const maps::DistanceField& field, const std::vector<maps::LiveObstacle>& obstacles, double grow_m,
                                   double reach_m) {
  maps::DistanceField out = field;
  const maps::GridSpec& g = field.spec();
  for (const maps::LiveObstacle& o : obstacles) {
    const double r = o.radius_m + grow_m + reach_m;
    const int x0 = static_cast<int>(std::floor((o.centre.x - r - g.origin_m.x) / g.resolution_m));
    const int y0 = static_cast<int>(std::floor((o.centre.y - r - g.origin_m.y) / g.resolution_m));
    const int x1 = static_cast<int>(std::ceil((o.centre.x + r - g.origin_m.x) / g.resolution_m));
    const int y1 = static_cast<int>(std::ceil((o.centre.y + r - g.origin_m.y) / g.resolution_m));
    for (int iy = std::max(y0, 0); iy <= std::min(y1, g.height - 1); ++iy) {
      for (int ix = std::max(x0, 0); ix <= std::min(x1, g.width - 1); ++ix) {
        const Vec2 c = g.centre(ix, iy);
        if (std::hypot(c.x - o.centre.x, c.y - o.centre.y) > r) continue;
        out.lower(ix, iy, maps::bg::distance(maps::Point{c.x, c.y}, o.shape) - grow_m);
      }
    }
  }
  return out;
}

// The first lane sample after `i`, if any.
std::optional<std::size_t> next_lane_sample(const std::vector<TrajectorySample>& s, std::size_t i) {
  for (; i < s.size(); ++i) {
    if (s[i].kind == SegmentKind::lane) return i;
  }
  return std::nullopt;
}

// No replan, and why.
ReplanResult refused(std::string why) { return {std::nullopt, std::move(why)}; }

// A lane of the plan as messages name it: 'lane-037', or #37 when the plan has no lane list.
std::string lane_label(const Trajectory& plan, int lane) {
  return lane >= 0 && static_cast<std::size_t>(lane) < plan.lanes.size() ? "'" + plan.lanes[static_cast<std::size_t>(lane)] + "'"
                                                                         : "#" + std::to_string(lane);
}

// `plan` with samples [a, c] replaced by `stretch` (which starts at the
// plan's sample a, possibly changed, and ends where sample c is) and the
// samples after c shifted to follow it.
Splice splice(const Trajectory& plan, std::size_t a, std::size_t c, const std::vector<TrajectorySample>& stretch) {
  const auto& S = plan.samples;
  Splice sp;
  sp.trajectory = without_samples(plan);
  Trajectory& t = sp.trajectory;
  t.samples.reserve(S.size() + stretch.size());
  t.samples.insert(t.samples.end(), S.begin(), S.begin() + static_cast<std::ptrdiff_t>(a));
  t.samples.insert(t.samples.end(), stretch.begin(), stretch.end());
  const double dt = stretch.back().t_s - S[c].t_s, ds = stretch.back().s_m - S[c].s_m;
  for (std::size_t i = c + 1; i < S.size(); ++i) {
    TrajectorySample q = S[i];
    q.t_s += dt;
    q.s_m += ds;
    t.samples.push_back(q);
  }
  sp.first = stretch.front().speed_mps == S[a].speed_mps && stretch.front().t_s == S[a].t_s ? a + 1 : a;
  sp.rejoin = a + stretch.size() - 1;
  sp.rejoin_old = c;
  sp.length_m = stretch.back().s_m - stretch.front().s_m;
  sp.delay_s = dt;
  return sp;
}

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

ReplanResult Replanner::dodge(const Trajectory& plan, std::size_t earliest, std::size_t blocked,
                              const std::vector<maps::LiveObstacle>& obstacles) const {
  const auto& S = plan.samples;
  if (blocked >= S.size() || obstacles.empty()) return refused("nothing blocks the plan there");
  const TrajectorySample& hit = S[blocked];
  const int lane = hit.lane_id;
  if (hit.kind != SegmentKind::lane || lane < 0) return refused("it blocks a " + std::string(to_string(hit.kind)) + ", not a lane");
  const std::string lane_name = lane_label(plan, lane);
  if (!plain_lane_sample(hit, lane)) return refused("lane " + lane_name + " is not driven forwards on straight wheels there");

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
  const ObstacleProbe probe{obstacles, geometry};
  const auto obstacle_clear = [&](const Pose2& pose, double within) { return probe.first_within(pose, within) == nullptr; };

  // The run of blocked samples from `blocked` on, in the frame of the lane there.
  const LaneFrame frame(hit);
  const maps::LiveObstacle* obstacle = probe.first_within(hit.pose(), margin_ + sweep_slack);
  if (obstacle == nullptr) return refused("sample " + std::to_string(blocked) + " is clear of every obstacle");
  const double blocked_from = 0.0;  // the frame's origin
  const double blocked_to = blocked_run_end(S, blocked, last, frame, probe, margin_ + sweep_slack);

  // No further than the lane's corridor: the room its centre line has before the footprint meets a row.
  const double room = static_cast<std::size_t>(lane) < lanes_.size() ? lanes_[static_cast<std::size_t>(lane)].corridor_half_width_m
                                                                     : geometry.footprint_width_m;
  const std::optional<double> offset = smallest_offset(
      frame, hit.heading_rad, {blocked_from - spacing, blocked_to + spacing}, 0.5 * spacing, room, options_.offset_step_m, obstacle->centre,
      [&](const Pose2& pose) { return checker_.clearance(pose) >= 0.0 && obstacle_clear(pose, margin_ + sweep_slack); });
  if (!offset) {
    return refused("lane " + lane_name + " leaves no room beside '" + obstacle->id + "': no sideways offset up to " + fixed(room, 2) +
                   " m (its corridor) passes it " + fixed(margin_, 2) + " m clear without touching the rows");
  }
  const std::optional<Maneuver> in = shortest_shift(model_, *offset);
  if (!in) return refused("no crab shift of " + fixed(*offset, 2) + " m within the steering's limits");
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
        if (!last_why.empty()) return refused(last_why);  // what a tighter dodge met
        return refused("'" + obstacle->id + "' is too close: the dodge needs " + fixed(blocked_from - leave_by, 2) + " m before it, " +
                       fixed(std::max(0.0, blocked_from - earliest_station), 2) + " m are left");
      }
      std::size_t c = blocked;
      while (c < last && frame.station(S[c]) < blocked_to + widen + shift_m) ++c;
      if (frame.station(S[c]) < blocked_to + widen + shift_m - 1e-9) {
        return refused("no room to shift back before lane " + lane_name + " ends");
      }
      // The lane must run straight under it: the dodge keeps its heading.
      const LaneFrame chord(S[a]);
      bool straight_lane = true;
      for (std::size_t i = a; i <= c && straight_lane; ++i) {
        straight_lane =
            std::abs(chord.lateral(S[i])) <= kStraightM && std::abs(angle_diff(S[i].heading_rad, S[a].heading_rad)) <= kStraightRad;
      }
      if (!straight_lane) return refused("lane " + lane_name + " bends under the dodge");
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
        return refused("the dodge does not come back onto lane " + lane_name);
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

      Splice sp = splice(plan, a, c, stretch);
      const double dt = sp.delay_s;
      sp.offset_m = *offset;
      sp.crab_rad = in->primitives.front().crab_end_rad;
      sp.ahead_m = std::max(0.0, frame.station(S[a]) + run_up - earliest_station);
      sp.obstacle = obstacle->id;
      sp.text = "dodging '" + obstacle->id + "' " + fixed(std::abs(*offset), 2) + " m to the " + side_of(*offset) + " in lane " +
                lane_name + ": a crab shift at " + fixed(rad_to_deg(std::abs(sp.crab_rad)), 0) + " deg, " + fixed(middle, 2) +
                " m past it and back, " + fixed(sp.length_m, 2) + " m from " + fixed(sp.ahead_m, 2) + " m on, " + fixed(dt, 2) + " s later";
      return {std::move(sp), {}};
    }
  }
  return refused(last_why);
}

ReplanResult Replanner::reconnect(const Trajectory& plan, std::size_t earliest, std::size_t blocked,
                                  const std::vector<maps::LiveObstacle>& obstacles) const {
  const auto& S = plan.samples;
  if (blocked >= S.size() || earliest >= blocked || obstacles.empty()) return refused("nothing blocks the plan there");
  const Geometry& geometry = vehicle_.geometry;
  const maps::LiveObstacle* obstacle = nullptr;
  for (const maps::LiveObstacle& o : obstacles) {
    if (obstacle == nullptr ||
        maps::obstacle_clearance(o, geometry, S[blocked].pose()) < maps::obstacle_clearance(*obstacle, geometry, S[blocked].pose()))
      obstacle = &o;
  }
  const std::string id = "'" + obstacle->id + "'";
  const auto lane_name = [&](int lane) { return lane_label(plan, lane); };
  if (S[blocked].kind == SegmentKind::lane) return refused("it blocks lane " + lane_name(S[blocked].lane_id));
  // To the next lane's entry, or to the plan's end.
  const std::optional<std::size_t> lane = next_lane_sample(S, blocked);
  const std::size_t to = lane.value_or(S.size() - 1);
  const TrajectorySample& target = S[to];
  if (target.direction != DrivingDirection::forward) return refused("lane " + lane_name(target.lane_id) + " is driven in reverse");
  const std::string to_name = lane ? "lane " + lane_name(target.lane_id) : std::string("the plan's end");

  // The obstacles in the distance field, grown so that a free footprint
  // keeps the margin from each (and the guard's half-sample sweep).
  constexpr double kSweepSlackM = 0.1;
  const double grow = std::max(0.0, margin_ + kSweepSlackM - checker_.margin_m());
  const maps::DistanceField stamped = with_obstacles(*distance_, obstacles, grow, checker_.half_diagonal_m() + 1.0);
  const maps::FootprintChecker checker(stamped, geometry, checker_.margin_m(), low_crop_);
  if (!checker.free(target.pose())) return refused(id + " stands where " + to_name + " begins: it waits there");
  // Where to stop and leave the plan: the first sample after the lane
  // before it (whose rest would be lost) and no earlier than the robot can
  // stop, free of the grown obstacles, driven forwards and not pivoting:
  // the earlier, the more room to go round.
  std::size_t after_lane = earliest;
  for (std::size_t i = earliest; i < blocked; ++i) {
    if (S[i].kind == SegmentKind::lane) after_lane = i + 1;
  }
  std::optional<std::size_t> stop;
  for (std::size_t i = after_lane; i < blocked && !stop; ++i) {
    const TrajectorySample& q = S[i];
    if (q.direction == DrivingDirection::forward && q.mode != SteeringMode::pivot && checker.free(q.pose())) stop = i;
  }
  if (!stop) {
    return refused("the robot cannot stop clear of " + id + " after its lane and before it (it stops where it can and waits)");
  }
  const std::size_t from = *stop;

  TransitionRequest request;
  request.from = S[from].pose();
  request.to_point = {target.x_m, target.y_m};
  request.to_heading_rad = target.heading_rad;
  request.allow_reverse_entry = false;  // the lane after is driven as planned
  request.label = "round " + id + " to " + to_name;
  request.exit_clear_m = 0.0;  // in the headland already
  if (lane)
    request.entry_clear_m = turn_clear_depth_m(checker, {target.x_m, target.y_m, wrap_to_pi(target.heading_rad + kPi)}).value_or(0.0);
  else
    request.entry_clear_m = 0.0;
  TransitionOptions topt;
  topt.ompl_collision_checks = options_.ompl_collision_checks;
  topt.seed = options_.seed;
  topt.max_reverse_m = vehicle_.driving.reverse_limit_m();
  topt.reverse_cost_s_per_m = vehicle_.driving.reverse_cost_s_per_m;
  const bool transit = S[blocked].kind == SegmentKind::transit;
  const MotionModel model = transit ? model_.for_transits() : model_;
  // A transit may cross the field: searched through the whole grid, and along its shortest way when that fails.
  if (transit) topt.ompl_box_margin_m = 0.0, topt.guided = true;
  TransitionPlan found = plan_transition(request, model, &checker, topt);
  if (!found.chosen && !transit) {  // as the planner retries a lane it cannot reach: the whole field, a larger budget, the guided way
    topt.ompl_box_margin_m = 0.0, topt.guided = true, topt.ompl_collision_checks = 10 * options_.ompl_collision_checks;
    found = plan_transition(request, model, &checker, topt);
  }
  if (!found.chosen) return refused("no way round " + id + " to " + to_name + ": " + found.reason);
  const Candidate& way = found.candidates[*found.chosen];

  // Its samples from the stop, at rest, to the target.
  Trajectory t;
  TrajectorySample start = S[from];
  start.speed_mps = 0.0, start.yaw_rate_radps = 0.0;
  t.samples.push_back(start);
  const double spacing = from + 1 < S.size() ? std::clamp(S[from + 1].s_m - S[from].s_m, 0.02, 0.1) : 0.1;
  append_maneuver(t, start.pose(), way.maneuver, false, model, spacing, target.lane_id, S[blocked].kind);
  std::vector<TrajectorySample> stretch = std::move(t.samples);
  if (std::hypot(stretch.back().x_m - target.x_m, stretch.back().y_m - target.y_m) > 0.02 ||
      std::abs(angle_diff(stretch.back().heading_rad, target.heading_rad)) > 0.01) {
    return refused("the way round " + id + " does not end where " + to_name + " begins");
  }
  stretch.back().x_m = target.x_m, stretch.back().y_m = target.y_m, stretch.back().heading_rad = target.heading_rad;
  // The lane after, from rest, until it meets the plan's speed (up to 30 m in).
  std::size_t c = to;
  if (lane && target.speed_mps > 0.0) {
    bool timed = false;
    for (double ahead = 5.0; ahead <= 30.0 && !timed; ahead += 5.0) {
      std::size_t k = to;
      while (k + 1 < S.size() && S[k + 1].kind == SegmentKind::lane && S[k + 1].s_m - S[to].s_m < ahead) ++k;
      std::vector<TrajectorySample> entry{S[to]};
      entry.front().t_s = stretch.back().t_s, entry.front().s_m = stretch.back().s_m;
      entry.insert(entry.end(), S.begin() + static_cast<std::ptrdiff_t>(to) + 1, S.begin() + static_cast<std::ptrdiff_t>(k) + 1);
      if (entry.size() < 2 || !smoothing::time_rolled(entry, model_, target.speed_mps > 0.0 ? S[k].speed_mps : 0.0, 0.0, S[k].speed_mps))
        continue;
      entry.front() = stretch.back();
      stretch.insert(stretch.end(), entry.begin() + 1, entry.end());
      c = k;
      timed = true;
    }
    if (!timed) return refused("the lane after the way round " + id + " cannot be driven into from rest");
  }
  // Checked against the obstacles themselves, with the margin.
  for (const TrajectorySample& q : stretch) {
    for (const maps::LiveObstacle& o : obstacles) {
      if (maps::obstacle_clearance(o, geometry, q.pose()) < margin_)
        return refused("the way round " + id + " comes within the margin of it");
    }
  }
  Splice sp = splice(plan, from, c, stretch);
  sp.dodge = false;
  sp.obstacle = obstacle->id;
  sp.ahead_m = std::max(0.0, S[from].s_m - S[earliest].s_m);
  sp.text = "replanned round " + id + " to " + to_name + ": " + std::string(to_string(way.family)) +
            (way.variant.empty() ? "" : " (" + way.variant + ")") + ", " + fixed(way.length_m, 2) + " m from a stop " +
            fixed(sp.ahead_m, 2) + " m on, " + fixed(sp.delay_s, 1) + " s " + (sp.delay_s >= 0.0 ? "later" : "sooner");
  return {std::move(sp), {}};
}

}  // namespace rowpilot::planner
