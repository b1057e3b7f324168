#include "rowpilot/planner/plan.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "ompl_steering.hpp"
#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot::planner {
namespace {

Primitive physical(Primitive p, bool flipped) {
  if (flipped) p.direction = p.direction == DrivingDirection::forward ? DrivingDirection::reverse : DrivingDirection::forward;
  return p;
}

double heading_of(const Pose2& travel, bool flipped) { return flipped ? wrap_to_pi(travel.yaw_rad + kPi) : travel.yaw_rad; }

// Repeats the last sample `pause_s` later, at rest, with the wheels set for
// the next primitive (a stop to re-steer); nullptr: straight, for a lane.
void pause(Trajectory& t, double pause_s, const Primitive* next) {
  if (t.samples.empty() || pause_s <= 0.0) return;
  TrajectorySample s = t.samples.back();
  s.t_s += pause_s;
  s.speed_mps = 0.0;
  s.yaw_rate_radps = 0.0;
  s.mode = next ? next->mode() : SteeringMode::counter_phase;
  s.curvature_1pm = next ? next->curvature_1pm : 0.0;
  s.crab_rad = next ? next->crab_rad : 0.0;
  if (next) s.direction = next->direction;
  t.samples.push_back(s);
}

std::string blocker_near(const maps::Field& field, Vec2 p) {
  namespace bg = boost::geometry;
  const maps::Point q = maps::to_point(p);
  double best = bg::distance(q, maps::ring_line(field.boundary.outer()));
  std::string what = "the field boundary";
  for (const maps::Obstacle& o : field.obstacles) {
    const double d = bg::distance(q, o.shape);
    if (d < best) best = d, what = "obstacle '" + o.id + "'";
  }
  for (const maps::NoGoZone& z : field.no_go) {
    const double d = bg::distance(q, z.shape);
    if (d < best) best = d, what = "no-go zone '" + z.id + "'";
  }
  for (const maps::Row& r : field.rows) {
    const double d = bg::distance(q, r.line) - 0.5 * r.width_m;
    if (d < best) best = d, what = "row '" + r.id + "'";
  }
  return what;
}

// The pose nearest `p` (along the line to `towards`) where the footprint is free.
std::optional<Pose2> free_pose_near(const Pose2& p, Vec2 towards, const FootprintChecker& checker) {
  const Vec2 d = towards - Vec2{p.x_m, p.y_m};
  const double len = d.norm();
  if (len < 1e-9) return checker.free(p) ? std::optional<Pose2>(p) : std::nullopt;
  for (double u = 0.0; u <= std::min(len, 30.0); u += 0.1) {
    const Pose2 q{p.x_m + d.x / len * u, p.y_m + d.y / len * u, p.yaw_rad};
    if (checker.free(q)) return q;
  }
  return std::nullopt;
}

void append_lane(Trajectory& t, const maps::Lane& lane, bool along, bool flipped, const MotionModel& model, double spacing,
                 double lane_speed, int lane_id) {
  maps::Polyline line = maps::resample(lane.centre, spacing);
  if (!along) std::reverse(line.begin(), line.end());
  const std::size_t n = line.size();
  std::vector<double> s(n, 0.0), heading(n), curvature(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 tan = maps::vertex_tangent(line, i);
    heading[i] = direction_of(tan.y, tan.x);
    if (i > 0) s[i] = s[i - 1] + (maps::to_vec(line[i]) - maps::to_vec(line[i - 1])).norm();
  }
  double max_k = 0.0;
  for (std::size_t i = 1; i + 1 < n; ++i) {
    curvature[i] = angle_diff(heading[i + 1], heading[i - 1]) / std::max(1e-9, s[i + 1] - s[i - 1]);
    max_k = std::max(max_k, std::abs(curvature[i]));
  }
  const VehicleProfile& p = model.profile();
  const double v = std::min({lane_speed, p.mode_limits.counter_phase_mps,
                             std::sqrt(model.limits().max_lateral_accel_mps2 / std::max(max_k, 1e-9))});
  const RestToRest tz{s.back(), v, p.drive.max_accel_mps2};
  const double t0 = t.samples.empty() ? 0.0 : t.samples.back().t_s;
  const double s0 = t.samples.empty() ? 0.0 : t.samples.back().s_m;
  for (std::size_t i = t.samples.empty() ? 0 : 1; i < n; ++i) {
    TrajectorySample q;
    q.t_s = t0 + tz.time_at(s[i]);
    q.s_m = s0 + s[i];
    q.x_m = line[i].x();
    q.y_m = line[i].y();
    q.heading_rad = flipped ? wrap_to_pi(heading[i] + kPi) : heading[i];
    q.curvature_1pm = curvature[i];
    q.speed_mps = tz.speed_at(s[i]);
    q.yaw_rate_radps = q.speed_mps * q.curvature_1pm;
    q.direction = flipped ? DrivingDirection::reverse : DrivingDirection::forward;
    q.mode = SteeringMode::counter_phase;
    q.kind = SegmentKind::lane;
    q.lane_id = lane_id;
    t.samples.push_back(q);
  }
}

std::string failure_message(const PlannedTransition& pt, double available_depth_m) {
  std::string m = pt.from + " -> " + pt.to + ": no transition fits";
  if (pt.plan.candidates.empty()) return m + ": " + pt.plan.reason;
  std::string tried;
  double shallowest = std::numeric_limits<double>::infinity();
  for (const Candidate& c : pt.plan.candidates) {
    tried += "\n  " + std::string(to_string(c.family)) + " (" + c.variant + "): " + c.why_not;
    if (c.family != TransitionFamily::ompl) shallowest = std::min(shallowest, c.depth_m);
  }
  m += "; tried:" + tried;
  if (std::isfinite(available_depth_m) && std::isfinite(shallowest) && shallowest > available_depth_m) {
    m += "\n  the headland at " + pt.from + "'s end is " + fixed(available_depth_m, 2) + " m deep; the shallowest candidate needs " +
         fixed(shallowest, 2) + " m (" + fixed(shallowest - available_depth_m, 2) + " m too narrow)";
  }
  return m;
}

}  // namespace

void append_maneuver(Trajectory& t, const Pose2& from, const Maneuver& m, bool flipped, const MotionModel& model, double spacing,
                     int lane_id) {
  const VehicleProfile& prof = model.profile();
  Pose2 at = from;
  WheelAngles wheels{};
  if (t.samples.empty()) {
    TrajectorySample s;
    s.x_m = from.x_m, s.y_m = from.y_m, s.heading_rad = heading_of(from, flipped);
    s.kind = SegmentKind::transition;
    s.lane_id = lane_id;
    t.samples.push_back(s);
  }
  for (const Primitive& travel : m.primitives) {
    const Primitive p = physical(travel, flipped);
    const WheelAngles next = model.wheel_angles(p, wheels).value_or(wheels);
    pause(t, model.resteer_time_s(wheels, next), &p);
    wheels = next;
    const bool is_pivot = p.kind == PrimitiveKind::pivot;
    const double total = is_pivot ? std::abs(p.turn_rad) : p.length_m;
    const double reach = std::hypot(0.5 * prof.geometry.footprint_length_m, 0.5 * prof.geometry.footprint_width_m);
    // At least two steps, so the middle sample carries the peak speed.
    const int n = std::max(2, static_cast<int>(std::ceil(is_pivot ? total * reach / spacing : total / spacing)));
    const double a = is_pivot ? prof.drive.max_accel_mps2 / prof.geometry.wheel_position(Wheel::fl).norm() : prof.drive.max_accel_mps2;
    const RestToRest tz{total, model.top_speed(p), a};
    const double t0 = t.samples.back().t_s, s0 = t.samples.back().s_m;
    for (int k = 1; k <= n; ++k) {
      const double u = total * k / n;
      const Pose2 pose = advance(at, travel, is_pivot ? u / total : u);
      TrajectorySample q;
      q.t_s = t0 + tz.time_at(u);
      q.s_m = is_pivot ? s0 : s0 + u;
      q.x_m = pose.x_m;
      q.y_m = pose.y_m;
      q.heading_rad = heading_of(pose, flipped);
      q.mode = p.mode();
      q.direction = p.direction;
      q.kind = SegmentKind::transition;
      q.lane_id = lane_id;
      const double v = k == n ? 0.0 : tz.speed_at(u);
      if (is_pivot) {
        q.yaw_rate_radps = p.turn_rad >= 0.0 ? v : -v;
      } else {
        q.speed_mps = v;
        q.curvature_1pm = p.curvature_1pm;
        q.crab_rad = p.crab_rad;
        q.yaw_rate_radps = v * p.curvature_1pm;
      }
      t.samples.push_back(q);
    }
    at = advance(at, travel, is_pivot ? 1.0 : p.length_m);
  }
  pause(t, model.resteer_time_s(wheels, WheelAngles{}), nullptr);
}

Plan plan_field(const maps::Field& field, const maps::FieldLayout& layout, const maps::DistanceField& distance,
                const VehicleProfile& vehicle, const PlanOptions& o) {
  if (layout.lanes.empty()) throw_infeasible("the field has no lanes to drive");
  if (!(o.sample_spacing_m > 0.0 && o.sample_spacing_m <= 5.0)) throw_bad_input("sample spacing must be in (0, 5] m");
  if (!(o.lane_speed_mps > 0.0)) throw_bad_input("lane speed must be positive");
  seed_ompl(o.seed);
  const MotionModel model(vehicle, o.limits);
  const FootprintChecker checker(distance, vehicle.geometry, o.clearance_margin_m);
  TransitionOptions topt = o.transition;
  if (!topt.describe_blocker) topt.describe_blocker = [&field](Vec2 p) { return blocker_near(field, p); };

  Plan plan;
  // Start and end: given, or the first entrance moved inwards until the footprint is free.
  const Vec2 centre = [&] {
    maps::Point c{0.0, 0.0};
    boost::geometry::centroid(field.boundary, c);
    return maps::to_vec(c);
  }();
  std::optional<Pose2> start = o.start;
  if (!start && !field.entrances.empty()) {
    const Vec2 e = field.entrances.front();
    const Vec2 in = centre - e;
    start = free_pose_near({e.x, e.y, direction_of(in.y, in.x)}, centre, checker);
  }
  if (start && !checker.free(*start)) {
    throw_infeasible("the start pose (" + fixed(start->x_m, 2) + ", " + fixed(start->y_m, 2) + ") is not free: the footprint touches " +
                     blocker_near(field, {start->x_m, start->y_m}));
  }
  const std::vector<std::vector<std::size_t>> blocks = lane_blocks(field, layout);
  const Pose2 route_from = start ? *start : lane_ends(layout.lanes[blocks.front().front()], true).entry;
  const HeadlandMode mode = o.transition.mode;
  plan.route = order_lanes(layout, blocks, route_from, o.pattern, [&](const Pose2& exit, const Pose2& entry) {
    TransitionRequest r{exit, {entry.x_m, entry.y_m}, entry.yaw_rad, true, ""};
    return estimate_transition_time(r, model, mode);
  });

  // The transitions in order: start -> first lane, lane -> lane, last lane -> end.
  std::vector<PlannedTransition> todo;
  const auto lane_name = [&](std::size_t i) { return layout.lanes[plan.route[i].lane].id; };
  if (start) {
    const LaneEnds first = lane_ends(layout.lanes[plan.route.front().lane], plan.route.front().along);
    todo.push_back({"start", lane_name(0), {*start, {first.entry.x_m, first.entry.y_m}, first.entry.yaw_rad, true, "start -> " + lane_name(0)}, {}});
  }
  for (std::size_t i = 0; i + 1 < plan.route.size(); ++i) {
    const LaneEnds a = lane_ends(layout.lanes[plan.route[i].lane], plan.route[i].along);
    const LaneEnds b = lane_ends(layout.lanes[plan.route[i + 1].lane], plan.route[i + 1].along);
    todo.push_back({lane_name(i), lane_name(i + 1), {a.exit, {b.entry.x_m, b.entry.y_m}, b.entry.yaw_rad, true, lane_name(i) + " -> " + lane_name(i + 1)}, {}});
  }
  // Run-outs: how far out of the lanes the robot must drive before it can cross between them.
  for (PlannedTransition& pt : todo) {
    if (pt.from == "start") {
      const Pose2 out{pt.request.to_point.x, pt.request.to_point.y, wrap_to_pi(pt.request.to_heading_rad + kPi)};
      pt.request.exit_clear_m = 0.0;
      const double e = turn_clear_depth_m(checker, out);
      pt.request.entry_clear_m = e < 10.0 ? e : 0.0;
    } else {
      // No free crossing within 10 m: no run-out variants (the candidates without one still say why they fail).
      const double e = runout_depth_m(checker, pt.request);
      pt.request.exit_clear_m = pt.request.entry_clear_m = e < 10.0 ? e : 0.0;
    }
  }
  std::optional<Pose2> end = o.end ? o.end : start;
  if (end) {
    const LaneEnds last = lane_ends(layout.lanes[plan.route.back().lane], plan.route.back().along);
    todo.push_back({lane_name(plan.route.size() - 1), "end", {last.exit, {end->x_m, end->y_m}, end->yaw_rad, true, lane_name(plan.route.size() - 1) + " -> end"}, {}});
    const double e = turn_clear_depth_m(checker, last.exit);
    todo.back().request.exit_clear_m = e < 10.0 ? e : 0.0;
    todo.back().request.entry_clear_m = 0.0;
  }

  Trajectory& traj = plan.trajectory;
  traj.vehicle = vehicle.name;
  if (field.origin) traj.origin_lat_deg = field.origin->lat_deg, traj.origin_lon_deg = field.origin->lon_deg;
  bool flipped = false;
  std::size_t ti = 0;
  const auto run_transition = [&](PlannedTransition& pt, bool travel_flipped, int lane_id, double available_depth) {
    // A transit from the start leaves in the robot's own frame; one from a lane, in its travel frame.
    pt.plan = plan_transition(pt.request, model, &checker, topt);
    if (o.progress) o.progress(++ti, todo.size());
    if (!pt.plan.chosen) throw_infeasible(failure_message(pt, available_depth));
    const Candidate& c = pt.plan.candidates[*pt.plan.chosen];
    append_maneuver(traj, pt.request.from, c.maneuver, travel_flipped, model, o.sample_spacing_m, lane_id);
    return c.enters_reversed;
  };
  std::size_t next = 0;
  if (start) {
    flipped = run_transition(todo[next], false, static_cast<int>(plan.route.front().lane), std::numeric_limits<double>::infinity());
    ++next;
  }
  for (std::size_t i = 0; i < plan.route.size(); ++i) {
    const LaneVisit& v = plan.route[i];
    const maps::Lane& lane = layout.lanes[v.lane];
    append_lane(traj, lane, v.along, flipped, model, o.sample_spacing_m, o.lane_speed_mps, static_cast<int>(v.lane));
    if (next < todo.size()) {
      const int to_lane = i + 1 < plan.route.size() ? static_cast<int>(plan.route[i + 1].lane) : -1;
      const double depth = v.along ? lane.headland_depth_end_m : lane.headland_depth_start_m;
      flipped = flipped != run_transition(todo[next], flipped, to_lane, depth);
      ++next;
    }
  }
  plan.transitions = std::move(todo);
  plan.start = start.value_or(route_from);
  plan.end = end.value_or(traj.samples.back().pose());
  validate(traj);
  return plan;
}

}  // namespace rowpilot::planner
