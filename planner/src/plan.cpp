#include "rowpilot/planner/plan.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <tuple>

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

// What blocks a footprint centred at p: the nearest of the field's
// features, or, when none is within `reach_m` (the footprint's half
// diagonal and its margins) and the field has an OctoMap, its voxels.
Blocker blocker_near(const maps::Field& field, Vec2 p, double reach_m = INFINITY) {
  namespace bg = boost::geometry;
  using Kind = Blocker::Kind;
  const maps::Point q = maps::to_point(p);
  double best = bg::distance(q, maps::ring_line(field.boundary.outer()));
  Blocker b{Kind::boundary, "the field boundary"};
  for (const maps::Obstacle& o : field.obstacles) {
    const double d = bg::distance(q, o.shape);
    if (d < best) best = d, b = {maps::is_anchor(o) ? Kind::anchor : Kind::obstacle, maps::describe(o)};
  }
  for (const maps::NoGoZone& z : field.no_go) {
    const double d = bg::distance(q, z.shape);
    if (d < best) best = d, b = {Kind::no_go_zone, "no-go zone '" + z.id + "'"};
  }
  for (const maps::Row& r : field.rows) {
    const double d = maps::canopy_distance_m(r, p);
    if (d < best) best = d, b = {Kind::row, "row '" + r.id + "'"};
  }
  if (field.octomap_path && best > reach_m)
    return {Kind::octomap, "the OctoMap's voxels above the ground clearance (" + *field.octomap_path + ")"};
  return b;
}

// The free pose nearest `p` (within 30 m): the centres of the grid's cells
// in order of their distance from p, each facing along `lane_heading`, then
// against it, then at every eighth of a turn from `p`'s own heading.
std::optional<Pose2> free_pose_near(const Pose2& p, double lane_heading_rad, const FootprintChecker& checker) {
  constexpr double kReachM = 30.0;
  std::vector<double> headings{lane_heading_rad, wrap_to_pi(lane_heading_rad + kPi)};
  for (int k = 0; k < 8; ++k) headings.push_back(wrap_to_pi(p.yaw_rad + k * kPi / 4.0));
  for (const double h : headings) {
    if (checker.free({p.x_m, p.y_m, h})) return Pose2{p.x_m, p.y_m, h};
  }
  const maps::DistanceField& df = checker.distance_field();
  const maps::GridSpec& g = df.spec();
  std::vector<std::pair<double, std::size_t>> cells;
  for (int iy = 0; iy < g.height; ++iy) {
    for (int ix = 0; ix < g.width; ++ix) {
      const Vec2 c = g.centre(ix, iy);
      const double d = std::hypot(c.x - p.x_m, c.y - p.y_m);
      // A free footprint has at least half its width of room at its centre.
      if (d <= kReachM && df.at(ix, iy) >= checker.half_width_m()) cells.push_back({d, g.index(ix, iy)});
    }
  }
  std::sort(cells.begin(), cells.end());
  for (const auto& [d, i] : cells) {
    const Vec2 c =
        g.centre(static_cast<int>(i % static_cast<std::size_t>(g.width)), static_cast<int>(i / static_cast<std::size_t>(g.width)));
    for (const double h : headings) {
      if (checker.free({c.x, c.y, h})) return Pose2{c.x, c.y, h};
    }
  }
  return std::nullopt;
}

// A turn on the spot by `turn_rad`, CCW +.
Primitive pivot_by(double turn_rad) {
  Primitive p;
  p.kind = PrimitiveKind::pivot;
  p.turn_rad = turn_rad;
  return p;
}

// The line from `from_m` along it on.
maps::Polyline from_on(const maps::Polyline& line, double from_m) {
  maps::Polyline out{maps::to_point(maps::sample_at(line, from_m).point)};
  double s = 0.0;
  for (std::size_t i = 1; i < line.size(); ++i) {
    s += (maps::to_vec(line[i]) - maps::to_vec(line[i - 1])).norm();
    if (s > from_m + 1e-9) out.push_back(line[i]);
  }
  return out;
}

// A lane's samples in the direction of travel (`along` its centre line or
// against it), from `from_m` along that way on.
void append_lane(Trajectory& t, const maps::Lane& lane, bool along, bool flipped, const MotionModel& model, double spacing,
                 double lane_speed, int lane_id, SegmentKind kind = SegmentKind::lane, double from_m = 0.0) {
  maps::Polyline line;
  if (from_m > 0.0) {
    maps::Polyline way = lane.centre;
    if (!along) std::reverse(way.begin(), way.end());
    line = maps::resample(from_on(way, from_m), spacing);
    // From where the robot is: within a centimetre of the line (end_pivot).
    if (!t.samples.empty()) line.front() = maps::Point{t.samples.back().x_m, t.samples.back().y_m};
  } else {
    line = maps::resample(lane.centre, spacing);
    if (!along) std::reverse(line.begin(), line.end());
  }
  const std::size_t n = line.size();
  std::vector<double> s(n, 0.0), heading(n), curvature(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 tan = maps::vertex_tangent(line, i);
    heading[i] = direction_of(tan.y, tan.x);
    if (i > 0) s[i] = s[i - 1] + (maps::to_vec(line[i]) - maps::to_vec(line[i - 1])).norm();
  }
  // Menger's curvature with the headings along the neighbours' chord: between
  // samples the heading turns by what the curvature says, also at the
  // polyline's corners (half of each corner on either side).
  // At the ends, what agrees with the end intervals' turns (0 where the line
  // is straight there; where the robot starts off the line's first point, the
  // turn onto it).
  double max_k = 0.0;
  for (std::size_t i = 1; i + 1 < n; ++i) {
    curvature[i] = menger_curvature(maps::to_vec(line[i - 1]), maps::to_vec(line[i]), maps::to_vec(line[i + 1]));
    max_k = std::max(max_k, std::abs(curvature[i]));
  }
  // From where the robot stands (a transition's end, or off the line after
  // a turn on the spot), its own heading: where that is not the line's, the
  // wheels re-steer at rest to the curvature that turns it onto the line.
  const bool joined = !t.samples.empty();
  if (joined) heading[0] = flipped ? wrap_to_pi(t.samples.back().heading_rad + kPi) : t.samples.back().heading_rad;
  if (n >= 3) {
    const auto chord = [&](std::size_t a) { return (maps::to_vec(line[a + 1]) - maps::to_vec(line[a])).norm(); };
    curvature[0] = end_curvature(angle_diff(heading[1], heading[0]), chord(0), curvature[1]);
    curvature[n - 1] = end_curvature(angle_diff(heading[n - 1], heading[n - 2]), chord(n - 2), curvature[n - 2]);
  }
  if (joined && std::abs(curvature[0] - t.samples.back().curvature_1pm) >= kSameSettingCurvature_1pm) {
    Primitive onto;
    onto.kind = PrimitiveKind::arc;
    onto.direction = flipped ? DrivingDirection::reverse : DrivingDirection::forward;
    onto.curvature_1pm = curvature[0];
    const WheelAngles none{};
    pause(t, model.resteer_time_s(none, model.wheel_angles(onto, none).value_or(none)), &onto);
  }
  const VehicleProfile& p = model.profile();
  const double v =
      std::min({lane_speed, p.mode_limits.counter_phase_mps, std::sqrt(model.limits().max_lateral_accel_mps2 / std::max(max_k, 1e-9))});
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
    q.kind = kind;
    q.lane_id = lane_id;
    t.samples.push_back(q);
  }
}

// `clear_depth_m`: the headland a transition needs to leave the rows at
// all (the body clear of the canopies' ends before it turns or shifts, and
// its length again to do so), for saying how much is missing.
std::string failure_message(const PlannedTransition& pt, double available_depth_m, double clear_depth_m) {
  std::string m = pt.from + " -> " + pt.to + ": no transition fits";
  if (pt.plan.candidates.empty()) return m + ": " + pt.plan.reason;
  std::string tried;
  double shallowest = std::numeric_limits<double>::infinity();
  for (const Candidate& c : pt.plan.candidates) {
    tried += "\n  " + std::string(to_string(c.family)) + " (" + c.variant + "): " + c.why_not;
    if (c.family != TransitionFamily::ompl && c.family != TransitionFamily::guided) shallowest = std::min(shallowest, c.depth_m);
  }
  m += "; tried:" + tried;
  const double needed = std::max(shallowest, clear_depth_m);
  if (std::isfinite(available_depth_m) && std::isfinite(needed) && needed > available_depth_m) {
    m += "\n  the headland at " + pt.from + "'s end is " + fixed(available_depth_m, 2) + " m deep; " +
         (shallowest >= clear_depth_m ? "the shallowest candidate needs " : "leaving the rows to turn or shift needs about ") +
         fixed(needed, 2) + " m (" + fixed(needed - available_depth_m, 2) + " m too narrow)";
  }
  return m;
}

}  // namespace

void append_maneuver(Trajectory& t, const Pose2& from, const Maneuver& m, bool flipped, const MotionModel& model, double spacing,
                     int lane_id, SegmentKind kind) {
  const VehicleProfile& prof = model.profile();
  Pose2 at = from;
  WheelAngles wheels{};
  if (t.samples.empty()) {
    TrajectorySample s;
    s.x_m = from.x_m, s.y_m = from.y_m, s.heading_rad = heading_of(from, flipped);
    s.kind = kind;
    s.lane_id = lane_id;
    t.samples.push_back(s);
  }
  for (const Primitive& travel : m.primitives) {
    const Primitive p = physical(travel, flipped);
    const WheelAngles next = model.wheel_angles(p, wheels).value_or(wheels);
    pause(t, model.resteer_time_s(wheels, next), &p);
    wheels = model.wheel_angles(end_setting(p), next).value_or(next);
    const bool is_pivot = p.kind == PrimitiveKind::pivot;
    const double total = is_pivot ? std::abs(p.turn_rad) : p.length_m;
    const double reach = std::hypot(0.5 * prof.geometry.footprint_length_m, 0.5 * prof.geometry.footprint_width_m);
    // At least two steps, so the middle sample carries the peak speed.
    const int n = std::max(2, static_cast<int>(std::ceil(is_pivot ? total * reach / spacing : total / spacing)));
    const double a = is_pivot ? pivot_yaw_accel_radps2(prof) : prof.drive.max_accel_mps2;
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
      q.kind = kind;
      q.lane_id = lane_id;
      const double v = k == n ? 0.0 : tz.speed_at(u);
      if (is_pivot) {
        q.yaw_rate_radps = p.turn_rad >= 0.0 ? v : -v;
      } else {
        q.speed_mps = v;
        q.curvature_1pm = p.curvature_1pm;
        q.crab_rad = p.crab_at(u);
        q.yaw_rate_radps = v * p.curvature_1pm;
      }
      t.samples.push_back(q);
    }
    at = advance(at, travel, is_pivot ? 1.0 : p.length_m);
  }
  pause(t, model.resteer_time_s(wheels, WheelAngles{}), nullptr);
}

namespace {

// SplitMix64 (Steele, Lea and Flood 2014): a well-mixed seed for each OMPL
// search from the plan's seed and the search's place in the plan.
std::uint64_t mix_seed(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Where the footprint's centre may go, as connected components of the grid.
// A free footprint contains the disc of half its width around its centre,
// so along any collision-free motion the centre stays where the distance
// field is at least that (less the field's accuracy): two poses in
// different components can never be joined, and the search is not tried.
class Reachability {
 public:
  Reachability(const maps::DistanceField& df, double threshold_m) : spec_(df.spec()), label_(spec_.size(), -1) {
    const std::vector<double>& d = df.values();
    const int w = spec_.width, h = spec_.height;
    std::vector<std::size_t> stack;
    int next = 0;
    for (std::size_t start = 0; start < d.size(); ++start) {
      if (label_[start] >= 0 || d[start] < threshold_m) continue;
      label_[start] = next;
      stack.push_back(start);
      while (!stack.empty()) {
        const std::size_t c = stack.back();
        stack.pop_back();
        const int cx = static_cast<int>(c % static_cast<std::size_t>(w)), cy = static_cast<int>(c / static_cast<std::size_t>(w));
        for (int ny = std::max(0, cy - 1); ny <= std::min(h - 1, cy + 1); ++ny) {
          for (int nx = std::max(0, cx - 1); nx <= std::min(w - 1, cx + 1); ++nx) {
            const std::size_t n = spec_.index(nx, ny);
            if (label_[n] >= 0 || d[n] < threshold_m) continue;
            label_[n] = next;
            stack.push_back(n);
          }
        }
      }
      ++next;
    }
  }
  // False only when both points lie in components and they differ.
  [[nodiscard]] bool may_connect(Vec2 a, Vec2 b) const noexcept {
    const int la = label_at(a), lb = label_at(b);
    return la < 0 || lb < 0 || la == lb;
  }

 private:
  int label_at(Vec2 p) const noexcept {
    const int ix = static_cast<int>(std::floor((p.x - spec_.origin_m.x) / spec_.resolution_m));
    const int iy = static_cast<int>(std::floor((p.y - spec_.origin_m.y) / spec_.resolution_m));
    return spec_.contains(ix, iy) ? label_[spec_.index(ix, iy)] : -1;
  }
  maps::GridSpec spec_;
  std::vector<int> label_;
};

// Where the robot is between lanes: the pose it leaves from (travel frame),
// whether its back leads, and what it just drove.
struct Cursor {
  Pose2 exit{};
  bool flipped = false;
  std::string name = "start";
  std::optional<LaneVisit> visit;  // the lane just driven
  std::size_t moves = 0;           // transitions committed when the robot got here
  // An out-and-back lane left forwards: the robot turned on the spot this
  // far before its blocked end, and retraces the lane from there.
  double retrace_from_m = 0.0;
};

// How a lane blocked at one end is left forwards: from its blocked end,
// back a little (within the reverse policy) to where the footprint can
// turn on the spot, and a pivot to face the way out.
struct EndPivot {
  double back_m = 0.0;
  Maneuver maneuver;  // travel frame, from the blocked end
  double time_s = 0.0;
};

class FieldPlanner {
 public:
  FieldPlanner(const maps::Field& field, const maps::FieldLayout& layout, const VehicleProfile& vehicle, const PlanOptions& o)
      : field_(field),
        layout_(layout),
        vehicle_(vehicle),
        o_(o),
        model_(vehicle, o.limits),
        transit_model_(model_.for_transits()),
        policy_(o.driving.value_or(vehicle.driving)),
        checker_(layout.checker(vehicle.geometry)),
        deadline_(o.time_limit_s > 0.0 ? Deadline(o.time_limit_s) : Deadline()) {
    topt_ = o.transition;
    topt_.max_reverse_m = policy_.reverse_limit_m();
    topt_.reverse_cost_s_per_m = policy_.reverse_cost_s_per_m;
    context_.deadline = &deadline_;
    const double reach =
        std::hypot(checker_.half_length_m() + checker_.end_overhang_m(), checker_.half_width_m() + checker_.side_overhang_m()) +
        checker_.margin_m() + 0.05;
    context_.describe_blocker = [this, reach](Vec2 p) { return blocker_near(field_, p, reach); };
  }

  // context_ refers to this planner: it is neither copied nor moved.
  FieldPlanner(const FieldPlanner&) = delete;
  FieldPlanner& operator=(const FieldPlanner&) = delete;

  Plan run() {
    plan_.driving = policy_;
    plan_.regions = lane_regions(field_, layout_);
    if (o_.lanes) {  // only the lanes asked for, in regions that keep one
      for (Region& r : plan_.regions) {
        std::erase_if(r.lanes, [&](std::size_t lane) { return std::find(o_.lanes->begin(), o_.lanes->end(), lane) == o_.lanes->end(); });
      }
      std::erase_if(plan_.regions, [](const Region& r) { return r.lanes.empty(); });
    }
    for (std::size_t r = 0; r < plan_.regions.size(); ++r) {
      for (std::size_t lane : plan_.regions[r].lanes) region_of_[lane] = r;
    }
    const std::optional<Pose2> start = start_pose();
    const Pose2 route_from = start ? *start : lane_ends(layout_.lanes[plan_.regions.front().lanes.front()], true).entry;
    const HeadlandMode mode = o_.transition.mode;
    const std::vector<LaneVisit> route =
        order_lanes(layout_, plan_.regions, route_from, o_.pattern, [&](const Pose2& exit, const Pose2& entry) {
          TransitionRequest r{exit, {entry.x_m, entry.y_m}, entry.yaw_rad, !policy_.lanes_forwards(), ""};
          return estimate_transition_time(r, model_, mode);
        });
    end_ = o_.end ? o_.end : start;
    total_ = route.size();
    Trajectory& traj = plan_.trajectory;
    traj.vehicle = vehicle_.name;
    traj.field = field_.name;
    for (const maps::Lane& lane : layout_.lanes) traj.lanes.push_back(lane.id);
    if (field_.origin) traj.origin_lat_deg = field_.origin->lat_deg, traj.origin_lon_deg = field_.origin->lon_deg;

    std::deque<LaneVisit> queue(route.begin(), route.end());
    Cursor at;
    if (start) {
      at.exit = *start;
    } else {
      // No start: the plan begins at the first lane's entry.
      const LaneVisit first = queue.front();
      queue.pop_front();
      drive_lane(at, first);
    }
    bool on_route = true;
    drive_queue(at, queue, on_route);
    retry_deferred(at);
    if (plan_.route.empty()) {
      std::string why;
      for (const Deferred& d : deferred_) why += "\n  " + d.reason;
      throw_infeasible("no lane can be reached from the start (" + fixed(route_from.x_m, 2) + ", " + fixed(route_from.y_m, 2) + "):" + why);
    }
    for (const Deferred& d : deferred_) plan_.skipped.push_back({d.visit.lane, d.reason});
    if (!plan_.skipped.empty() && !o_.allow_partial)
      throw Error(ErrorKind::infeasible, unreachable_message(), {"PlanOptions::allow_partial"});
    if (end_) drive_to_end(at);
    for (const SkippedLaneReport& s : plan_.skipped) traj.skipped_lanes.push_back({layout_.lanes[s.lane].id, s.reason});
    plan_.start = start.value_or(route_from);
    plan_.end = end_.value_or(traj.samples.back().pose());
    validate(traj);
    return std::move(plan_);
  }

 private:
  struct Attempt {
    PlannedTransition pt;
    bool ok = false;
    bool pruned = false;  // no gap as wide as the footprint joins the two ends: not searched
    // A transit through another lane: the transition into it (pt), the lane
    // driven through, and the transition out of it to the target.
    std::optional<LaneVisit> via;
    std::optional<PlannedTransition> after;
    // The robot first reverses through the lane just driven, to where it
    // entered it (back_cursor), and the transition starts there.
    bool backed = false;
    // Or it first turns on the spot near the lane's end and retraces it
    // forwards (turned_cursor).
    bool turned = false;
  };
  struct Deferred {
    LaneVisit visit;
    std::string reason;
    std::size_t moves = 0;  // where the robot was when it was left
  };

  std::optional<Pose2> start_pose() {
    const Vec2 centre = [&] {
      maps::Point c{0.0, 0.0};
      boost::geometry::centroid(field_.boundary, c);
      return maps::to_vec(c);
    }();
    std::optional<Pose2> start = o_.start;
    if (!start && !field_.entrances.empty()) {
      const Vec2 e = field_.entrances.front();
      const Vec2 in = centre - e;
      start = free_pose_near({e.x, e.y, direction_of(in.y, in.x)}, lane_ends(layout_.lanes.front(), true).entry.yaw_rad, checker_);
      if (!start) {
        throw_infeasible("no free pose within 30 m of the entrance (" + fixed(e.x, 2) + ", " + fixed(e.y, 2) + "): the footprint touches " +
                         blocker_near(field_, e).what);
      }
    }
    if (start && !checker_.free(*start)) {
      throw_infeasible("the start pose (" + fixed(start->x_m, 2) + ", " + fixed(start->y_m, 2) + ") is not free: the footprint touches " +
                       blocker_near(field_, {start->x_m, start->y_m}).what);
    }
    return start;
  }

  std::string lane_label(std::size_t lane) const {
    const maps::Lane& l = layout_.lanes[lane];
    std::string rows = l.kind == maps::LaneKind::straddle ? "over row '" + l.left_row + "'"
                       : l.kind == maps::LaneKind::edge   ? "beside row '" + (l.left_row.empty() ? l.right_row : l.left_row) + "'"
                                                          : "between rows '" + l.right_row + "' and '" + l.left_row + "'";
    return l.id + " (" + rows + ")";
  }

  // A transition from `at` into a lane visit (or, without one, to the end
  // pose). A failure is remembered: the same attempt from the same place
  // (nothing committed since) is not searched again.
  Attempt attempt(const Cursor& at, const std::optional<LaneVisit>& to, std::size_t checks, double box_margin) {
    const auto key = std::make_tuple(at.moves, at.name, to ? to->lane : layout_.lanes.size(), to && to->along, checks, box_margin);
    if (const auto it = failed_.find(key); it != failed_.end()) return it->second;
    Attempt a = search(at, to, checks, box_margin);
    if (!a.ok) failed_.emplace(key, a);
    return a;
  }

  Attempt search(const Cursor& at, const std::optional<LaneVisit>& to, std::size_t checks, double box_margin) {
    Attempt a;
    PlannedTransition& pt = a.pt;
    pt.from = at.name;
    if (at.visit) pt.from_lane = at.visit->lane;
    if (to) pt.to_lane = to->lane;
    const bool to_end = !to;
    Pose2 entry{};
    if (to) {
      const maps::Lane& lane = layout_.lanes[to->lane];
      pt.to = lane.id;
      entry = lane_ends(lane, *to).entry;
    } else {
      pt.to = "end";
      entry = *end_;
    }
    pt.request = {at.exit, {entry.x_m, entry.y_m}, entry.yaw_rad, !policy_.lanes_forwards(), pt.from + " -> " + pt.to};
    pt.request.back_leads = at.flipped;
    if (to) pt.request.lane_after_m = maps::length_m(layout_.lanes[to->lane].centre);
    if (to && to->out_and_back && policy_.lanes_forwards() && !end_pivot(*to)) {
      // Into its blocked end and back out: its whole length backwards.
      const maps::Lane& lane = layout_.lanes[to->lane];
      pt.plan.reason = pt.to + " is blocked at one end, and the footprint cannot turn on the spot there or within " +
                       fixed(pivot_search_m(lane), 2) + " m of it (" + end_pivot_blocker(*to) +
                       "): it can only be left by reversing its whole length (" + fixed(maps::length_m(lane.centre), 1) +
                       " m), and the reverse policy drives lanes forwards";
      return a;
    }
    if (at.visit && at.visit->out_and_back) pt.retrace_lane = at.visit->lane;
    // Run-outs: how far out of the lanes the robot must drive before it can cross between them.
    if (!at.visit) {
      const Pose2 out{entry.x_m, entry.y_m, wrap_to_pi(entry.yaw_rad + kPi)};
      // Nowhere free to turn within 10 m: no run-out (the candidates still say why they fail).
      pt.request.exit_clear_m = 0.0;
      pt.request.entry_clear_m = turn_clear_depth_m(checker_, out).value_or(0.0);
    } else if (to_end) {
      pt.request.exit_clear_m = turn_clear_depth_m(checker_, at.exit).value_or(0.0);
      pt.request.entry_clear_m = 0.0;
    } else {
      // No free crossing within 10 m: no run-out variants (the candidates without one still say why they fail).
      const RunOuts e = runout_depths(checker_, pt.request);
      pt.request.exit_clear_m = e.exit_m;
      pt.request.entry_clear_m = e.entry_m;
    }
    TransitionOptions topt = topt_;
    // The headland mode restricts the transitions between lanes of one region.
    const bool between_lanes = at.visit && to && region_of_.at(at.visit->lane) == region_of_.at(to->lane);
    if (!between_lanes) topt.mode = HeadlandMode::automatic;
    topt.ompl_collision_checks = checks;
    topt.ompl_box_margin_m = box_margin;
    // The searches through the whole field (box_margin <= 0) also try the
    // guided transit along the grid's shortest path.
    topt.guided = box_margin <= 0.0;
    // A transit (not from lane to lane of one block) is also optimised.
    if (!between_lanes) topt.optimal_collision_checks = o_.transit_collision_checks;
    topt.seed = mix_seed(o_.seed ^ mix_seed(++searches_));
    // The components are labelled when a search is first considered (when
    // an analytic candidate fits, none is).
    TransitionContext ctx = context_;
    ctx.may_search = [&] {
      if (!reach_)
        reach_.emplace(*layout_.distance, 0.5 * vehicle_.geometry.footprint_width_m - 1.5 * layout_.distance->spec().resolution_m);
      a.pruned = !reach_->may_connect({at.exit.x_m, at.exit.y_m}, {entry.x_m, entry.y_m});
      return !a.pruned;
    };
    pt.transit = !between_lanes;
    pt.plan = plan_transition(pt.request, pt.transit ? transit_model_ : model_, &checker_, topt, ctx);
    plan_.ompl_collision_checks += pt.plan.ompl_collision_checks;
    if (pt.plan.timed_out || deadline_.expired()) {
      throw Error(ErrorKind::infeasible,
                  "time limit: planning took longer than " + fixed(deadline_.seconds(), 1) + " s (PlanOptions::time_limit_s), at " +
                      pt.request.label,
                  {"PlanOptions::time_limit_s"});
    }
    a.ok = pt.plan.chosen.has_value();
    return a;
  }

  std::string failure(const Attempt& a, const Cursor& at) const {
    double depth = std::numeric_limits<double>::infinity();
    if (at.visit) {
      const maps::Lane& l = layout_.lanes[at.visit->lane];
      const bool exits_at_end = at.visit->along != at.visit->out_and_back;
      depth = exits_at_end ? l.headland_depth_end_m : l.headland_depth_start_m;
    }
    // The body clear of the row ends (their canopies reach half a width
    // past the last plant) and its length again, each with the cover and margin.
    double half_canopy = 0.0;
    for (const maps::Row& r : field_.rows) half_canopy = std::max(half_canopy, 0.5 * r.width_m);
    const double clear = half_canopy + 2.0 * (checker_.half_length_m() + checker_.end_overhang_m() + checker_.margin_m());
    std::string m = failure_message(a.pt, depth, clear);
    if (a.pruned) m += "\n  no gap as wide as the footprint joins the two: not searched with OMPL";
    return m;
  }

  // The first search, and the second (the whole field, the guided transit)
  // when that fails: a leg of a transit through a corridor lane, and the
  // first two ways of by_any_way.
  Attempt leg(const Cursor& at, const std::optional<LaneVisit>& to) {
    Attempt a = attempt(at, to, o_.transition.ompl_collision_checks, o_.transition.ompl_box_margin_m);
    if (!a.ok && !a.pruned) a = attempt(at, to, o_.ompl_retry_collision_checks, 0.0);
    return a;
  }

  // A transit through another lane, as a corridor between headlands that
  // cannot be joined directly (an obstacle across the headland): the six
  // lanes whose ends make the shortest detour, tried in that order.
  Attempt attempt_via(const Cursor& at, const std::optional<LaneVisit>& to) {
    constexpr std::size_t kCorridors = 6;
    const Pose2 target = to ? lane_ends(layout_.lanes[to->lane], *to).entry : *end_;
    std::vector<std::pair<double, LaneVisit>> corridors;
    for (std::size_t l = 0; l < layout_.lanes.size(); ++l) {
      // The lane just driven may be the way back, too.
      if (to && l == to->lane) continue;
      for (const LaneVisit& v : visit_options(layout_, l)) {
        if (v.out_and_back || layout_.lanes[l].start == maps::LaneEnd::blocked) continue;
        const LaneEnds e = lane_ends(layout_.lanes[l], v);
        const double detour = std::hypot(e.entry.x_m - at.exit.x_m, e.entry.y_m - at.exit.y_m) + maps::length_m(layout_.lanes[l].centre) +
                              std::hypot(target.x_m - e.exit.x_m, target.y_m - e.exit.y_m);
        corridors.push_back({detour, v});
      }
    }
    std::stable_sort(corridors.begin(), corridors.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    Attempt none;
    for (std::size_t k = 0; k < std::min(kCorridors, corridors.size()); ++k) {
      const LaneVisit& via = corridors[k].second;
      Attempt in = leg(at, via);
      if (!in.ok) continue;
      Cursor inside = at;
      inside.exit = lane_ends(layout_.lanes[via.lane], via).exit;
      inside.flipped = at.flipped != in.pt.plan.candidates[*in.pt.plan.chosen].enters_reversed;
      inside.name = layout_.lanes[via.lane].id;
      inside.visit = via;
      Attempt out = leg(inside, to);
      if (!out.ok) continue;
      in.via = via;
      in.after = std::move(out.pt);
      return in;
    }
    return none;
  }

  // Where the robot is once it has reversed along the lane just driven to
  // where it entered it: the way it came is free, whatever blocks the exit.
  Cursor back_cursor(const Cursor& at) const {
    Cursor back = at;
    back.visit = LaneVisit{at.visit->lane, at.visit->along, true};
    back.exit = lane_ends(layout_.lanes[at.visit->lane], *back.visit).exit;
    back.flipped = !at.flipped;
    back.name = at.name + " (backed out)";
    return back;
  }

  // Where the robot is once it has turned on the spot near the end of the
  // lane just driven (end_pivot) and retraced it forwards to where it
  // entered it.
  Cursor turned_cursor(const Cursor& at) {
    Cursor back = at;
    back.visit = LaneVisit{at.visit->lane, at.visit->along, true};
    back.exit = lane_ends(layout_.lanes[at.visit->lane], *back.visit).exit;
    back.retrace_from_m = end_pivot(*at.visit)->back_m;
    back.name = at.name + " (turned round)";
    return back;
  }

  // The turn that starts turned_cursor's retrace.
  void append_end_pivot(const Cursor& at) {
    const maps::Lane& lane = layout_.lanes[at.visit->lane];
    append_maneuver(plan_.trajectory, lane_ends(lane, at.visit->along).exit, end_pivot(*at.visit)->maneuver, false, model_,
                    o_.sample_spacing_m, static_cast<int>(at.visit->lane));
  }

  // The detours when no transition fits: through another lane, or back
  // along the lane just driven: in reverse where the policy allows it,
  // forwards after a turn on the spot near its end where one fits.
  Attempt attempt_detour(const Cursor& at, const std::optional<LaneVisit>& to) {
    Attempt a = attempt_via(at, to);
    if (a.ok || !at.visit || at.visit->out_and_back) return a;
    if (!policy_.lanes_forwards()) {
      Attempt back = leg(back_cursor(at), to);
      back.backed = back.ok;
      if (back.ok) return back;
    }
    if (!at.flipped && end_pivot(*at.visit)) {
      Attempt turned = leg(turned_cursor(at), to);
      turned.turned = turned.ok;
      if (turned.ok) return turned;
    }
    return a;
  }

  // The visits of a lane, the preferred one first.
  std::vector<LaneVisit> visits(const Cursor& at, const LaneVisit& planned, bool on_route) {
    std::vector<LaneVisit> v = visit_options(layout_, planned.lane);
    if (v.size() == 2) {
      bool along_first = planned.along;
      if (!on_route) {
        // Off the route's order: enter at the end the estimate prefers from here.
        const auto cost = [&](const LaneVisit& x) {
          const Pose2 e = lane_ends(layout_.lanes[x.lane], x).entry;
          return estimate_transition_time({at.exit, {e.x_m, e.y_m}, e.yaw_rad, !policy_.lanes_forwards(), ""}, model_,
                                          HeadlandMode::automatic);
        };
        along_first = cost(v[0]) <= cost(v[1]);
      }
      if (v[0].along != along_first) std::swap(v[0], v[1]);
    }
    return v;
  }

  void drive_queue(Cursor& at, std::deque<LaneVisit>& queue, bool& on_route) {
    constexpr std::size_t kLookahead = 3;  // the next lane, and the two after it (a swap)
    while (!queue.empty()) {
      std::optional<Attempt> done;
      LaneVisit done_visit{};
      std::size_t taken = 0;
      std::optional<std::string> first_failure;
      // 1. the next lane from either end; 2. one of the two after it first.
      for (std::size_t k = 0; k < std::min(kLookahead, queue.size()) && !done; ++k) {
        const std::vector<LaneVisit> options = visits(at, queue[k], on_route);
        for (const LaneVisit& v : options) {
          Attempt a = attempt(at, v, o_.transition.ompl_collision_checks, o_.transition.ompl_box_margin_m);
          if (a.ok) {
            if (k > 0 || v.along != options.front().along) {
              plan_.notes.push_back(k > 0 ? lane_label(v.lane) + " driven before " + layout_.lanes[queue.front().lane].id +
                                                ", which cannot be reached from " + at.name + " here"
                                          : lane_label(v.lane) + " entered from its other end: the nearer entry cannot be reached from " +
                                                at.name);
            }
            done = std::move(a);
            done_visit = v;
            taken = k;
            break;
          }
          if (!first_failure) first_failure = failure(a, at);
        }
      }
      // 3. the next lane again, searched through the whole field with the larger budget.
      if (!done) {
        for (const LaneVisit& v : visits(at, queue.front(), on_route)) {
          Attempt a = attempt(at, v, o_.ompl_retry_collision_checks, 0.0);
          if (a.pruned) continue;
          if (a.ok) {
            plan_.notes.push_back(lane_label(v.lane) + " reached by a search through the whole field from " + at.name);
            done = std::move(a);
            done_visit = v;
            break;
          }
        }
      }
      // 4. the next lane through another lane, as a corridor.
      if (!done) {
        for (const LaneVisit& v : visits(at, queue.front(), on_route)) {
          Attempt a = attempt_detour(at, v);
          if (a.ok) {
            plan_.notes.push_back(lane_label(v.lane) + " reached from " + at.name +
                                  (a.backed   ? " by reversing back along it"
                                   : a.turned ? " by turning round near its end and driving back along it"
                                              : " through " + layout_.lanes[a.via->lane].id));
            done = std::move(a);
            done_visit = v;
            break;
          }
        }
      }
      if (!done) {
        // 5. left for later.
        plan_.notes.push_back(lane_label(queue.front().lane) + " cannot be reached from " + at.name + " now: left for later");
        deferred_.push_back({queue.front(), *first_failure, at.moves});
        queue.pop_front();
        on_route = false;
        continue;
      }
      if (taken > 0 || done_visit.along != queue[taken].along) on_route = false;
      queue.erase(queue.begin() + static_cast<std::ptrdiff_t>(taken));
      commit(at, std::move(*done), done_visit);
    }
  }

  // Lanes left for later, tried again from wherever the robot has got to
  // since (both ends, the larger search), until a pass reaches none.
  void retry_deferred(Cursor& at) {
    bool progress = true;
    while (progress && !deferred_.empty()) {
      progress = false;
      for (std::size_t d = 0; d < deferred_.size(); ++d) {
        if (deferred_[d].moves == at.moves) continue;  // tried from here already
        for (const LaneVisit& v : visits(at, deferred_[d].visit, false)) {
          Attempt a = by_any_way(at, v);
          if (a.ok) {
            plan_.notes.push_back(lane_label(v.lane) + " reached later, from " + at.name);
            deferred_.erase(deferred_.begin() + static_cast<std::ptrdiff_t>(d));
            commit(at, std::move(a), v);
            progress = true;
            break;
          }
        }
        if (progress) break;
        deferred_[d].moves = at.moves;
      }
    }
  }

  // Every way there in turn: the first search, the second through the
  // whole field (leg), then the detours.
  Attempt by_any_way(const Cursor& at, const std::optional<LaneVisit>& to) {
    Attempt a = leg(at, to);
    if (!a.ok) a = attempt_detour(at, to);
    return a;
  }

  void drive_to_end(Cursor& at) {
    Attempt a = by_any_way(at, std::nullopt);
    const std::string why = failure(a, at);
    if (!a.ok && !o_.end && policy_.lanes_forwards()) {
      // Back at the start by default: its heading faces into the field, and
      // with the lanes driven forwards the robot may have to arrive facing
      // out of it (the way it will leave).
      end_->yaw_rad = wrap_to_pi(end_->yaw_rad + kPi);
      // Forget the failed attempts at the end (their key's target lane is lanes.size()).
      std::erase_if(failed_, [this](const auto& kv) { return std::get<2>(kv.first) == layout_.lanes.size(); });
      a = by_any_way(at, std::nullopt);
      if (a.ok)
        plan_.notes.push_back("back at the start facing out of the field: its own heading cannot be reached from " + at.name + " forwards");
      else
        end_->yaw_rad = wrap_to_pi(end_->yaw_rad + kPi);
    }
    if (!a.ok) {
      if (!o_.allow_partial) throw_infeasible(why);
      plan_.notes.push_back("the plan ends after " + at.name + ": the end pose cannot be reached from there");
      return;
    }
    if (a.backed) plan_.notes.push_back("the end reached from " + at.name + " by reversing back along it");
    if (a.turned) plan_.notes.push_back("the end reached from " + at.name + " by turning round near its end and driving back along it");
    commit_attempt(at, std::move(a), -1);
  }

  // A transition, or a transit through a corridor lane and out of it.
  void commit_attempt(Cursor& at, Attempt&& a, int to_lane) {
    if (a.backed) at = back_cursor(at);
    if (a.turned) {
      append_end_pivot(at);
      at = turned_cursor(at);
    }
    a.pt.into_corridor = a.via.has_value();
    commit_transition(at, std::move(a.pt), to_lane);
    if (!a.via) return;
    const LaneVisit& via = *a.via;
    append_lane(plan_.trajectory, layout_.lanes[via.lane], via.along, at.flipped, model_, o_.sample_spacing_m, o_.lane_speed_mps, to_lane,
                SegmentKind::transition);
    at.exit = lane_ends(layout_.lanes[via.lane], via).exit;
    at.name = layout_.lanes[via.lane].id;
    at.visit = via;
    --at.moves;  // one move for the whole transit
    commit_transition(at, std::move(*a.after), to_lane);
  }

  // Appends a transition's samples (after the retrace of an out-and-back lane).
  void commit_transition(Cursor& at, PlannedTransition&& pt, int to_lane) {
    Trajectory& traj = plan_.trajectory;
    if (pt.retrace_lane) {
      const LaneVisit& v = *at.visit;
      append_lane(traj, layout_.lanes[v.lane], !v.along, at.flipped, model_, o_.sample_spacing_m, o_.lane_speed_mps, to_lane,
                  SegmentKind::transition, at.retrace_from_m);
    }
    const Candidate& c = pt.plan.candidates[*pt.plan.chosen];
    append_maneuver(traj, pt.request.from, c.maneuver, at.flipped, pt.transit ? transit_model_ : model_, o_.sample_spacing_m, to_lane,
                    pt.transit ? SegmentKind::transit : SegmentKind::transition);
    at.flipped = at.flipped != c.enters_reversed;
    plan_.transitions.push_back(std::move(pt));
    ++at.moves;
  }

  void commit(Cursor& at, Attempt&& a, const LaneVisit& v) {
    commit_attempt(at, std::move(a), static_cast<int>(v.lane));
    drive_lane(at, v);
  }

  void drive_lane(Cursor& at, const LaneVisit& v) {
    const maps::Lane& lane = layout_.lanes[v.lane];
    append_lane(plan_.trajectory, lane, v.along, at.flipped, model_, o_.sample_spacing_m, o_.lane_speed_mps, static_cast<int>(v.lane));
    plan_.route.push_back(v);
    if (o_.progress) o_.progress(plan_.route.size(), total_);
    at.retrace_from_m = 0.0;
    if (v.out_and_back) {
      // An out-and-back lane is left from where it was entered: forwards
      // after a pivot near its blocked end where one fits and reversing is
      // not allowed or costs more, else in reverse, the back leading.
      const std::optional<EndPivot> turn = at.flipped ? std::nullopt : end_pivot(v);
      const double reversing_s = policy_.reverse_cost_s_per_m * maps::length_m(lane.centre);
      if (turn && (policy_.lanes_forwards() || turn->time_s < reversing_s)) {
        at.visit = v;
        append_end_pivot(at);
        at.retrace_from_m = turn->back_m;
        plan_.notes.push_back(lane.id + " is blocked at one end: left forwards after a pivot " + fixed(turn->back_m, 2) + " m before it");
      } else {
        at.flipped = !at.flipped;
      }
    }
    at.exit = lane_ends(lane, v).exit;
    at.name = lane.id;
    at.visit = v;
  }

  // How far before a blocked end the robot may turn: as far as the reverse
  // policy lets it back (3 m where it allows any), within the lane.
  double pivot_search_m(const maps::Lane& lane) const {
    return std::clamp(policy_.reverse_limit_m().value_or(policy_.max_reverse_m), 0.0, maps::length_m(lane.centre));
  }

  // The nearest place to an out-and-back lane's blocked end where a pivot
  // fits (in 5 cm steps), or nullopt.
  std::optional<EndPivot> end_pivot(const LaneVisit& v) {
    const auto key = std::make_pair(v.lane, v.along);
    if (const auto it = end_pivots_.find(key); it != end_pivots_.end()) return it->second;
    std::optional<EndPivot> found;
    const maps::Lane& lane = layout_.lanes[v.lane];
    if (model_.can_pivot()) {
      const Pose2 end = lane_ends(lane, v.along).exit;
      const double limit = pivot_search_m(lane), len = maps::length_m(lane.centre);
      for (int k = 0; !found && k * 0.05 <= limit + 1e-9; ++k) {
        const double back = std::min(k * 0.05, limit);
        // Backing straight: no further than it stays within a centimetre of a curved lane.
        const Vec2 on_lane = maps::sample_at(lane.centre, v.along ? len - back : back).point;
        const Vec2 backed = Vec2{end.x_m, end.y_m} - Vec2{std::cos(end.yaw_rad), std::sin(end.yaw_rad)} * back;
        if ((on_lane - backed).norm() > 0.01) break;
        for (const double turn : {kPi, -kPi}) {
          EndPivot e;
          e.back_m = back;
          if (e.back_m > 0.0) e.maneuver.primitives.push_back({PrimitiveKind::straight, DrivingDirection::reverse, e.back_m});
          e.maneuver.primitives.push_back(pivot_by(turn));
          const auto cost = model_.cost(e.maneuver);
          if (!cost || !sweep(checker_, end, e.maneuver).free) continue;
          e.time_s = cost->time_s;
          found = std::move(e);
          break;
        }
      }
    }
    end_pivots_.emplace(key, found);
    return found;
  }

  // What keeps the footprint from turning at a blocked end, for messages.
  std::string end_pivot_blocker(const LaneVisit& v) const {
    if (!model_.can_pivot()) return "the profile cannot pivot";
    const maps::Lane& lane = layout_.lanes[v.lane];
    Maneuver m;
    m.primitives.push_back(pivot_by(kPi));
    const Sweep at_end = sweep(checker_, lane_ends(lane, v.along).exit, m);
    return "at the end it touches " + blocker_near(field_, {at_end.worst.x_m, at_end.worst.y_m}).what;
  }

  std::string unreachable_message() const {
    std::string m = std::to_string(plan_.skipped.size()) + " of " + std::to_string(layout_.lanes.size()) +
                    " lanes cannot be reached (PlanOptions::allow_partial plans the others):";
    for (const SkippedLaneReport& s : plan_.skipped) m += "\n" + lane_label(s.lane) + ": " + s.reason;
    return m;
  }

  const maps::Field& field_;
  const maps::FieldLayout& layout_;
  const VehicleProfile& vehicle_;
  const PlanOptions& o_;
  MotionModel model_;
  MotionModel transit_model_;  // model_.for_transits()
  DrivingPolicy policy_;
  FootprintChecker checker_;
  Deadline deadline_;
  std::optional<Reachability> reach_;  // built when a search is first considered
  TransitionOptions topt_;
  TransitionContext context_;  // the deadline and the blocker's names; each search adds may_search
  std::map<std::size_t, std::size_t> region_of_;
  std::map<std::pair<std::size_t, bool>, std::optional<EndPivot>> end_pivots_;  // by lane and way in
  std::optional<Pose2> end_;
  std::size_t total_ = 0;
  std::uint64_t searches_ = 0;
  std::vector<Deferred> deferred_;
  std::map<std::tuple<std::size_t, std::string, std::size_t, bool, std::size_t, double>, Attempt> failed_;
  Plan plan_;
};

}  // namespace

void PlanOptions::validate() const {
  require_option_in("PlanOptions::lane_speed_mps", lane_speed_mps, 0.0, 20.0, true, "m/s");
  limits.validate("PlanOptions::limits");
  require_option_in("PlanOptions::sample_spacing_m", sample_spacing_m, 0.0, 5.0, true, "m");
  constexpr double kMaxBudget = 1e8;
  require_option_in("PlanOptions::transition.ompl_collision_checks", static_cast<double>(transition.ompl_collision_checks), 1.0, kMaxBudget,
                    false, "collision checks");
  require_option_in("PlanOptions::ompl_retry_collision_checks", static_cast<double>(ompl_retry_collision_checks), 1.0, kMaxBudget, false,
                    "collision checks");
  require_option_in("PlanOptions::transit_collision_checks", static_cast<double>(transit_collision_checks), 0.0, kMaxBudget, false,
                    "collision checks", "0: no RRT*");
  require_option_in("PlanOptions::time_limit_s", time_limit_s, 0.0, 1e6, false, "s", "0: none");
  for (const auto& [key, pose] : {std::pair{"PlanOptions::start", start}, {"PlanOptions::end", end}}) {
    if (pose && !(std::isfinite(pose->x_m) && std::isfinite(pose->y_m) && std::isfinite(pose->yaw_rad))) {
      throw_bad_option(key, "must be finite (x_m, y_m, yaw_rad)");
    }
  }
}

Plan plan_field(const maps::Field& field, const maps::FieldLayout& layout, const VehicleProfile& vehicle, const PlanOptions& o) {
  o.validate();
  if (layout.lanes.empty() || !layout.distance) throw_infeasible("the field has no lanes to drive");
  if (o.lanes) {
    if (o.lanes->empty()) throw_bad_option("PlanOptions::lanes", "holds no lane to plan");
    for (std::size_t lane : *o.lanes) {
      if (lane >= layout.lanes.size()) {
        throw_bad_option("PlanOptions::lanes",
                         "names lane " + std::to_string(lane) + ", beyond the layout's " + std::to_string(layout.lanes.size()));
      }
    }
  }
  return FieldPlanner(field, layout, vehicle, o).run();
}

}  // namespace rowpilot::planner
