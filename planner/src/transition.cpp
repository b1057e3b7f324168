#include "rowpilot/planner/transition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "ompl_steering.hpp"
#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot::planner {

std::string_view to_string(TransitionFamily f) noexcept { return name_of(kTransitionFamilies, f); }

std::optional<HeadlandMode> parse_headland_mode(std::string_view name) noexcept { return value_of(kHeadlandModes, name); }

HeadlandMode headland_mode_named(std::string_view name, std::string_view what) { return value_named(kHeadlandModes, name, what); }

std::string_view to_string(HeadlandMode m) noexcept { return name_of(kHeadlandModes, m); }

namespace {

bool allowed(TransitionFamily f, HeadlandMode m) {
  switch (m) {
    case HeadlandMode::automatic:
      return true;
    case HeadlandMode::uturn:
      return f == TransitionFamily::uturn || f == TransitionFamily::fishtail || f == TransitionFamily::ompl ||
             f == TransitionFamily::guided;
    case HeadlandMode::crab:
      return f == TransitionFamily::crab;
    case HeadlandMode::pivot:
      return f == TransitionFamily::pivot;
  }
  return false;
}

Vec2 dir(double a) { return {std::cos(a), std::sin(a)}; }
Vec2 xy(const Pose2& p) { return {p.x_m, p.y_m}; }

Primitive straight(double length, DrivingDirection d) {
  Primitive p;
  p.kind = PrimitiveKind::straight;
  p.direction = d;
  p.length_m = length;
  return p;
}

Primitive pivot(double turn) {
  Primitive p;
  p.kind = PrimitiveKind::pivot;
  p.turn_rad = turn;
  return p;
}

Primitive crab(double length, double crab_rad, DrivingDirection d) {
  Primitive p;
  p.kind = PrimitiveKind::crab;
  p.direction = d;
  p.length_m = length;
  p.crab_rad = crab_rad;
  return p;
}

void push_nonzero(Maneuver& m, const Primitive& p) {
  if (p.kind == PrimitiveKind::pivot ? std::abs(p.turn_rad) > 1e-9 : p.length_m > 1e-9) m.primitives.push_back(p);
}

// A candidate's maneuver before costing.
struct Draft {
  TransitionFamily family;
  std::string variant;
  Maneuver maneuver;
  bool enters_reversed;
};

// How far a candidate first drives straight out of the exit lane and last
// drives straight into the entry lane: not at all, and far enough to clear the rows.
std::vector<std::pair<double, double>> runouts(const TransitionRequest& r, const MotionModel& model, double margin) {
  const Geometry& g = model.profile().geometry;
  const double fallback = std::hypot(0.5 * g.footprint_length_m, 0.5 * g.footprint_width_m) + margin;
  const double a = r.exit_clear_m.value_or(fallback);
  const double b = r.entry_clear_m.value_or(fallback);
  if (a < 1e-9 && b < 1e-9) return {{0.0, 0.0}};
  return {{0.0, 0.0}, {a, b}};
}

std::string runout_text(const std::pair<double, double>& e) {
  if (e.first < 1e-9 && e.second < 1e-9) return "no run-out";
  return "run-out " + fixed(e.first, 2) + "/" + fixed(e.second, 2) + " m";
}

// ---------------------------------------------------------------- crab joins that roll
//
// A crab maneuver rolls from straight wheels into its crab angle and back
// over crab ramps (MotionModel::crab_ramp), so that the robot need not stop
// where the wheels pass straight. Their geometry in the heading's frame
// (x along the heading, y to its left):

// Where a ramp from straight wheels to crab angle c ends, from (0, 0).
Vec2 ramp_offset(const MotionModel& model, double c) {
  const Primitive ramp = model.crab_ramp(0.0, c, DrivingDirection::forward);
  return xy(advance({0.0, 0.0, 0.0}, ramp, ramp.length_m));
}

// A shift sideways by `lateral` with the heading kept: ramp to a crab angle
// (the limit, or less where the ramps alone shift far enough), crab, ramp
// back to straight wheels. The ramp back ends as far on as the ramp out,
// its angles in reverse order: it moves by the same offset.
struct Shift {
  double crab_rad = 0.0, leg_m = 0.0, along_m = 0.0;
};
Shift crab_shift(const MotionModel& model, double lateral, double cmax) {
  const double side = lateral >= 0.0 ? 1.0 : -1.0, want = std::abs(lateral);
  Shift sh;
  if (want < 1e-9) return sh;
  double c = cmax;
  if (2.0 * ramp_offset(model, cmax).y > want) {
    double lo = 0.0, hi = cmax;  // the ramps' sideways offset grows with the angle they reach
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (2.0 * ramp_offset(model, mid).y > want ? hi : lo) = mid;
    }
    c = lo;
  }
  const Vec2 r = ramp_offset(model, c);
  sh.crab_rad = side * c;
  sh.leg_m = std::max(0.0, (want - 2.0 * r.y) / std::sin(c));
  sh.along_m = 2.0 * r.x + sh.leg_m * std::cos(c);
  return sh;
}
void push_shift(Maneuver& m, const MotionModel& model, const Shift& sh) {
  if (std::abs(sh.crab_rad) < 1e-12) return;
  push_nonzero(m, model.crab_ramp(0.0, sh.crab_rad, DrivingDirection::forward));
  push_nonzero(m, crab(sh.leg_m, sh.crab_rad, DrivingDirection::forward));
  push_nonzero(m, model.crab_ramp(sh.crab_rad, 0.0, DrivingDirection::forward));
}

// An arm: a ramp from straight wheels to crab angle c, then a crab leg at c,
// reaching `target` (ahead, to one side). The angle that puts the leg's line
// through the target, by bisection: the steeper the leg, the further it
// passes to that side. Nothing when even the limit passes short of it.
struct Arm {
  double crab_rad = 0.0, leg_m = 0.0;
};
std::optional<Arm> crab_arm(const MotionModel& model, Vec2 target, double cmax) {
  if (target.x <= 0.0) return std::nullopt;
  const double side = target.y >= 0.0 ? 1.0 : -1.0;
  if (std::abs(target.y) < 1e-12) return Arm{0.0, target.x};
  const auto short_of = [&](double c) { return side * dir(side * c).cross(target - ramp_offset(model, side * c)) > 0.0; };
  if (short_of(cmax)) return std::nullopt;
  double lo = 0.0, hi = cmax;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (short_of(mid) ? lo : hi) = mid;
  }
  const double c = side * hi;
  const double leg = dir(c).dot(target - ramp_offset(model, c));
  if (leg < 0.0) return std::nullopt;
  return Arm{c, leg};
}

// Round something straight ahead (a post between two pieces of one lane):
// shift out sideways, drive past, shift back in, heading kept, all forwards,
// the next lane entered forwards. The detour's width is tried from 0.5 m to
// 3 m either side of the entry's line, each shift either rolled into and
// out of (crab ramps: no stop, a longer way) or at the crab limit from
// straight wheels re-steered at rest (the shortest way, stopping at each
// end of each shift).
void dodge_drafts(const TransitionRequest& r, const MotionModel& model, std::vector<Draft>& out) {
  const double h = r.from.yaw_rad;
  const double cmax = 0.97 * model.max_crab_rad();
  if (cmax < deg_to_rad(5.0) || std::abs(angle_diff(r.to_heading_rad, h)) > deg_to_rad(1.0)) return;
  const Vec2 fwd = dir(h), left = dir(h + kPi / 2);
  const Vec2 ab = r.to_point - xy(r.from);
  const double lat = ab.dot(left), lon = ab.dot(fwd);
  if (lon <= 0.0) return;
  for (const bool rolled : {true, false}) {
    for (const double width : {0.5, 1.0, 1.5, 2.0, 3.0}) {
      for (const double side : {1.0, -1.0}) {
        const double out_lat = lat + side * width;  // the detour's line, relative to the exit
        Maneuver m;
        if (rolled) {
          const Shift away = crab_shift(model, out_lat, cmax), back = crab_shift(model, lat - out_lat, cmax);
          const double past = lon - away.along_m - back.along_m;
          if (past < 0.0) continue;
          push_shift(m, model, away);
          push_nonzero(m, straight(past, DrivingDirection::forward));
          push_shift(m, model, back);
        } else {
          const double leg1_lon = std::abs(out_lat) / std::tan(cmax), leg2_lon = std::abs(out_lat - lat) / std::tan(cmax);
          const double past = lon - leg1_lon - leg2_lon;
          if (past < 0.0) continue;
          push_nonzero(m, crab(std::hypot(leg1_lon, out_lat), wrap_to_pi(direction_of(out_lat, leg1_lon)), DrivingDirection::forward));
          push_nonzero(m, straight(past, DrivingDirection::forward));
          push_nonzero(
              m, crab(std::hypot(leg2_lon, lat - out_lat), wrap_to_pi(direction_of(lat - out_lat, leg2_lon)), DrivingDirection::forward));
        }
        out.push_back(
            {TransitionFamily::crab,
             "dodge " + fixed(width, 1) + " m to the " + (side > 0 ? "left" : "right") + (rolled ? ", rolled" : "") + ", enter forwards", m,
             false});
      }
    }
  }
}

void crab_drafts(const TransitionRequest& r, const MotionModel& model, double margin, std::vector<Draft>& out) {
  dodge_drafts(r, model, out);
  // The V-shift keeps the heading: the next lane is entered in reverse, so
  // its travel direction must be opposite to the exit's (parallel lanes).
  if (!r.allow_reverse_entry) return;
  if (std::abs(angle_diff(r.to_heading_rad + kPi, r.from.yaw_rad)) > deg_to_rad(1.0)) return;
  const double h = r.from.yaw_rad;
  const double cmax = 0.97 * model.max_crab_rad();
  if (cmax < deg_to_rad(5.0)) return;
  const Vec2 fwd = dir(h), left = dir(h + kPi / 2);
  const auto frame = [&](Vec2 v) { return Vec2{v.dot(fwd), v.dot(left)}; };
  for (const auto& e : runouts(r, model, margin)) {
    const Vec2 a = xy(r.from) + fwd * e.first;   // out of the exit lane
    const Vec2 b = r.to_point + fwd * e.second;  // out of the entry lane (its outward direction is the exit heading)
    const Vec2 ab = frame(b - a);
    const double reach = 0.5 * std::abs(ab.y) / std::tan(cmax);
    // Straight legs from straight wheels re-steered at rest: the V's apex
    // half the shift across, deep enough for both crab angles to stay
    // within the limit (the shallowest V).
    {
      const Vec2 apex = a + fwd * (std::max(0.0, ab.x) + reach) + left * (0.5 * ab.y);
      const Vec2 leg1 = apex - a, leg2 = b - apex;
      Maneuver m;
      push_nonzero(m, straight(e.first, DrivingDirection::forward));
      push_nonzero(m, crab(leg1.norm(), wrap_to_pi(direction_of(leg1.dot(left), leg1.dot(fwd))), DrivingDirection::forward));
      // Reversing with crab angle c moves along heading + c + pi.
      push_nonzero(m, crab(leg2.norm(), wrap_to_pi(direction_of(leg2.dot(left), leg2.dot(fwd)) - kPi), DrivingDirection::reverse));
      push_nonzero(m, straight(e.second, DrivingDirection::reverse));
      out.push_back({TransitionFamily::crab, "V-shift, " + runout_text(e) + ", enter reversed", m, true});
    }
    // Rolled: each arm ramps from straight wheels, out of the exit forwards
    // and, driven back in reverse, into the entry; the apex at the first
    // depth (in 5 cm steps from the shallowest V's) both arms reach.
    std::optional<Arm> out_arm, in_arm;
    for (int step = 0; step <= 200 && !(out_arm && in_arm); ++step) {
      const Vec2 apex{std::max(0.0, ab.x) + reach + 0.05 * step, 0.5 * ab.y};
      out_arm = crab_arm(model, apex, cmax);
      in_arm = crab_arm(model, apex - ab, cmax);
    }
    if (!out_arm || !in_arm) continue;
    Maneuver m;
    push_nonzero(m, straight(e.first, DrivingDirection::forward));
    push_nonzero(m, model.crab_ramp(0.0, out_arm->crab_rad, DrivingDirection::forward));
    push_nonzero(m, crab(out_arm->leg_m, out_arm->crab_rad, DrivingDirection::forward));
    // Reversing with crab angle c moves along heading + c + pi: back down the entry's arm.
    push_nonzero(m, crab(in_arm->leg_m, in_arm->crab_rad, DrivingDirection::reverse));
    push_nonzero(m, model.crab_ramp(in_arm->crab_rad, 0.0, DrivingDirection::reverse));
    push_nonzero(m, straight(e.second, DrivingDirection::reverse));
    out.push_back({TransitionFamily::crab, "V-shift, rolled, " + runout_text(e) + ", enter reversed", m, true});
  }
}

void pivot_drafts(const TransitionRequest& r, const MotionModel& model, double margin, std::vector<Draft>& out) {
  if (!model.can_pivot()) return;
  const double h = r.from.yaw_rad;
  for (const bool reversed : {false, true}) {
    if (reversed && !r.allow_reverse_entry) continue;
    const double goal_heading = reversed ? wrap_to_pi(r.to_heading_rad + kPi) : r.to_heading_rad;
    for (const auto& e : runouts(r, model, margin)) {
      const Vec2 a = xy(r.from) + dir(h) * e.first;
      const Vec2 b = r.to_point - dir(r.to_heading_rad) * e.second;  // back out along the entry lane
      const Vec2 ab = b - a;
      Maneuver m;
      push_nonzero(m, straight(e.first, DrivingDirection::forward));
      double heading = h;
      if (ab.norm() > 1e-9) {
        // Face the far point forwards or backwards, whichever turns less.
        const double face = direction_of(ab.y, ab.x);
        const double turn_f = angle_diff(face, heading), turn_b = angle_diff(face + kPi, heading);
        const bool backwards = std::abs(turn_b) < std::abs(turn_f);
        push_nonzero(m, pivot(backwards ? turn_b : turn_f));
        heading = wrap_to_pi(heading + (backwards ? turn_b : turn_f));
        push_nonzero(m, straight(ab.norm(), backwards ? DrivingDirection::reverse : DrivingDirection::forward));
      }
      push_nonzero(m, pivot(angle_diff(goal_heading, heading)));
      push_nonzero(m, straight(e.second, reversed ? DrivingDirection::reverse : DrivingDirection::forward));
      out.push_back({TransitionFamily::pivot, runout_text(e) + ", enter " + (reversed ? "reversed" : "forwards"), m, reversed});
    }
  }
}

void curve_drafts(const TransitionRequest& r, const MotionModel& model, double margin, double radius, std::vector<Draft>& out) {
  const double tightest = model.min_turning_radius_m();
  const std::string wider = radius > tightest * 1.001 ? " at " + fixed(radius / tightest, 2) + "x the tightest radius" : "";
  for (const auto& e : runouts(r, model, margin)) {
    const Pose2 from = advance(r.from, straight(e.first, DrivingDirection::forward), e.first);
    for (const bool reversed : {false, true}) {
      if (reversed && !r.allow_reverse_entry) continue;
      // The pose where the run-in starts: back out of the entry lane along its direction.
      const Vec2 in = r.to_point - dir(r.to_heading_rad) * e.second;
      const Pose2 goal{in.x, in.y, reversed ? wrap_to_pi(r.to_heading_rad + kPi) : r.to_heading_rad};
      const DrivingDirection run_in = reversed ? DrivingDirection::reverse : DrivingDirection::forward;
      const std::string label = std::string(reversed ? "enter reversed" : "enter forwards") + ", " + runout_text(e);
      const auto wrap = [&](const Maneuver& core) {
        Maneuver m;
        push_nonzero(m, straight(e.first, DrivingDirection::forward));
        m.primitives.insert(m.primitives.end(), core.primitives.begin(), core.primitives.end());
        push_nonzero(m, straight(e.second, run_in));
        return m;
      };
      // Reversed entry arrives with the robot's back first: a forward-only curve cannot end reversing.
      if (!reversed)
        out.push_back({TransitionFamily::uturn, "Dubins" + wider + ", " + label, wrap(dubins_maneuver(from, goal, radius)), false});
      Maneuver rs = reeds_shepp_maneuver(from, goal, radius);
      const bool reverses = std::any_of(rs.primitives.begin(), rs.primitives.end(),
                                        [](const Primitive& p) { return p.direction == DrivingDirection::reverse; });
      if (reverses || reversed) out.push_back({TransitionFamily::fishtail, "Reeds-Shepp" + wider + ", " + label, wrap(rs), reversed});
    }
  }
}

// Every family's drafts, the curves on `curve_radius`.
std::vector<Draft> drafts(const TransitionRequest& r, const MotionModel& model, const TransitionOptions& o, double curve_radius) {
  std::vector<Draft> d;
  if (allowed(TransitionFamily::uturn, o.mode)) curve_drafts(r, model, o.clear_margin_m, curve_radius, d);
  if (allowed(TransitionFamily::crab, o.mode)) crab_drafts(r, model, o.clear_margin_m, d);
  if (allowed(TransitionFamily::pivot, o.mode)) pivot_drafts(r, model, o.clear_margin_m, d);
  return d;
}

Candidate evaluate(const TransitionRequest& r, Draft&& draft, const MotionModel& model, const FootprintChecker* checker,
                   const TransitionOptions& o, const TransitionContext& ctx) {
  Candidate c;
  c.family = draft.family;
  c.variant = std::move(draft.variant);
  c.maneuver = std::move(draft.maneuver);
  c.enters_reversed = draft.enters_reversed;
  c.length_m = c.maneuver.length_m();
  c.depth_m = headland_depth_m(r.from, c.maneuver, model.profile().geometry);
  const auto cost = model.cost(c.maneuver);
  if (!cost) {
    c.why_not = "a primitive is beyond the wheel-angle limits";
    return c;
  }
  c.time_s = cost->time_s;
  c.resteer_s = cost->resteer_s;
  c.stops = cost->stops;
  c.reverse_m = reversed_m(c.maneuver, r.back_leads) + (r.back_leads != c.enters_reversed ? r.lane_after_m : 0.0);
  c.score_s = c.time_s + o.reverse_cost_s_per_m * c.reverse_m;
  if (o.max_reverse_m) {
    const double reverse_m = longest_reverse_m(c.maneuver);
    if (reverse_m > *o.max_reverse_m + 1e-9) {
      c.breaks_reverse_policy = true;
      c.why_not = *o.max_reverse_m > 0.0
                      ? "reverses " + fixed(reverse_m, 2) + " m in one go; the reverse policy allows " + fixed(*o.max_reverse_m, 2) + " m"
                      : "reverses " + fixed(reverse_m, 2) + " m; the reverse policy allows none";
      return c;
    }
  }
  if (checker != nullptr) {
    const Sweep s = sweep(*checker, r.from, c.maneuver);
    if (!s.free) {
      c.why_not = "collides at (" + fixed(s.worst.x_m, 2) + ", " + fixed(s.worst.y_m, 2) + ") by " + fixed(-s.min_clearance_m, 2) + " m";
      if (ctx.describe_blocker) {
        c.blocker = ctx.describe_blocker({s.worst.x_m, s.worst.y_m});
        c.why_not += " with " + c.blocker->what;
      }
      if (checker->wheel_clearance(s.worst) < 0.0) c.why_not += " (a wheel on low crop: a straddled canopy or low OctoMap voxels)";
      return c;
    }
  }
  c.feasible = true;
  return c;
}

void rank(std::vector<Candidate>& cs) {
  std::stable_sort(cs.begin(), cs.end(), [](const Candidate& a, const Candidate& b) {
    if (a.feasible != b.feasible) return a.feasible;
    return a.score_s < b.score_s;
  });
}

}  // namespace

RunOuts runout_depths(const FootprintChecker& checker, const TransitionRequest& r, double max_m) {
  const double step = 0.5 * checker.distance_field().spec().resolution_m;
  const Vec2 out_a = dir(r.from.yaw_rad), out_b = dir(r.to_heading_rad) * -1.0;
  // Lanes side by side (their ends may be staggered): both run out to one
  // line across them, beyond the further end; otherwise both by as much.
  const bool side_by_side = out_a.dot(out_b) > std::cos(deg_to_rad(10.0));
  const double sa = xy(r.from).dot(out_a), sb = r.to_point.dot(out_a);
  const double base = side_by_side ? std::max(sa, sb) : 0.0;
  for (double e = 0.0; e <= max_m; e += step) {
    const double ea = side_by_side ? base + e - sa : e;
    const double eb = side_by_side ? (base + e - sb) / out_b.dot(out_a) : e;
    if (ea > max_m || eb > max_m) break;
    const Vec2 a = xy(r.from) + out_a * ea, b = r.to_point + out_b * eb;
    const Vec2 ab = b - a;
    const int n = std::max(1, static_cast<int>(std::ceil(ab.norm() / step)));
    bool free = true;
    for (int k = 0; k <= n && free; ++k) {
      const Vec2 p = a + ab * (static_cast<double>(k) / n);
      free = checker.free({p.x, p.y, r.from.yaw_rad});
    }
    if (free) return {ea, eb, true};
  }
  return {0.0, 0.0, false};
}

std::optional<double> turn_clear_depth_m(const FootprintChecker& checker, const Pose2& pose, double max_m) {
  const maps::DistanceField& df = checker.distance_field();
  const double need = checker.half_diagonal_m() + checker.margin_m();
  const Vec2 out = dir(pose.yaw_rad);
  // Over low crop the wheels, too, must stay clear all round the turn.
  const auto wheels_clear = [&](Vec2 at) {
    if (!checker.low_crop()) return true;
    constexpr int kYaws = 24;  // over half a turn: the wheels stand symmetric
    for (int k = 0; k < kYaws; ++k) {
      if (checker.wheel_clearance({at.x, at.y, pose.yaw_rad + k * kPi / kYaws}) < 0.0) return false;
    }
    return true;
  };
  for (double e = 0.0; e <= max_m; e += 0.5 * df.spec().resolution_m) {
    const Vec2 at = xy(pose) + out * e;
    if (df.bilinear(at) >= need && wheels_clear(at)) return e;
  }
  return std::nullopt;
}

namespace {

// The shortest time to turn the heading by `turn` (rad) with the wheels
// straight before and after. Rolling: on an arc of curvature k the yaw rate
// is v k with v <= sqrt(a_lat / k), so at most sqrt(a_lat k); the curvature
// starts and ends at 0 and changes no faster than the steering rate over the
// smallest wheel-angle sensitivity d(delta)/dk of the exact kinematics
// allows (c, 1/m per s). Bang-bang is fastest: k ramps at c up to k_max (or
// less, for a small turn), holds, and ramps down; over a ramp of T s the
// heading turns sqrt(a_lat c) (2/3) T^1.5. On the spot: the wheels re-steer
// to the pivot setting and back at rest, and the pivot runs rest to rest.
double turn_lower_bound_s(double turn, const MotionModel& model) {
  if (turn <= 0.0) return 0.0;
  const VehicleProfile& prof = model.profile();
  const double a_lat = model.limits().max_lateral_accel_mps2;
  const double k_max = 1.0 / model.min_turning_radius_m();
  constexpr int kSteps = 50;
  double sensitivity = std::numeric_limits<double>::infinity();
  std::optional<WheelAngles> prev;
  for (int i = 0; i <= kSteps; ++i) {
    Primitive arc;
    arc.kind = PrimitiveKind::arc;
    arc.curvature_1pm = k_max * i / kSteps;
    const std::optional<WheelAngles> w = model.wheel_angles(arc, prev.value_or(WheelAngles{}));
    if (!w) continue;
    if (prev) {
      double fastest = 0.0;
      for (std::size_t j = 0; j < 4; ++j) fastest = std::max(fastest, std::abs((*w)[j] - (*prev)[j]));
      sensitivity = std::min(sensitivity, fastest / (k_max / kSteps));
    }
    prev = w;
  }
  double rolling = std::numeric_limits<double>::infinity();
  if (std::isfinite(sensitivity) && sensitivity > 0.0) {
    const double c = prof.steering.rate_max_radps / sensitivity;
    const auto ramp_turn = [&](double t) { return std::sqrt(a_lat * c) * (2.0 / 3.0) * std::pow(t, 1.5); };
    const double t_full = k_max / c;  // one ramp to the tightest curvature
    if (2.0 * ramp_turn(t_full) >= turn) {
      rolling = 2.0 * std::pow(0.5 * turn / (std::sqrt(a_lat * c) * 2.0 / 3.0), 2.0 / 3.0);
    } else {
      rolling = 2.0 * t_full + (turn - 2.0 * ramp_turn(t_full)) / std::sqrt(a_lat * k_max);
    }
  }
  if (!model.can_pivot()) return rolling;
  Primitive pivot;
  pivot.kind = PrimitiveKind::pivot;
  pivot.turn_rad = turn;
  const std::optional<WheelAngles> set = model.wheel_angles(pivot, {});
  if (!set) return rolling;
  const double on_spot = 2.0 * model.resteer_time_s({}, *set) + model.drive_time_s(pivot);
  return std::min(rolling, on_spot);
}

}  // namespace

TransitionBound transition_lower_bound(const TransitionRequest& r, const MotionModel& model, double end_speed_mps) {
  TransitionBound b;
  const double out = r.exit_clear_m.value_or(0.0), in = r.entry_clear_m.value_or(0.0);
  const Vec2 a = xy(r.from) + dir(r.from.yaw_rad) * out;
  const Vec2 c = r.to_point - dir(r.to_heading_rad) * in;
  b.distance_m = out + (c - a).norm() + in;
  Primitive straight, crab;
  straight.kind = PrimitiveKind::straight;
  crab.kind = PrimitiveKind::crab;
  const double v_top = std::max(model.top_speed(straight), model.top_speed(crab));
  const double v_end = std::min(std::max(end_speed_mps, 0.0), v_top);
  const double acc = model.profile().drive.max_accel_mps2;
  // From v_end up to at most v_top and back to v_end over the distance.
  const double peak = std::min(v_top, std::sqrt(v_end * v_end + acc * b.distance_m));
  const double ramp_m = (peak * peak - v_end * v_end) / acc;  // both ramps
  b.drive_s = 2.0 * (peak - v_end) / acc + (peak > 1e-12 ? std::max(0.0, b.distance_m - ramp_m) / peak : 0.0);
  b.turn_rad = std::abs(angle_diff(r.to_heading_rad, r.from.yaw_rad));
  if (r.allow_reverse_entry) b.turn_rad = std::min(b.turn_rad, std::abs(angle_diff(r.to_heading_rad + kPi, r.from.yaw_rad)));
  b.turn_s = turn_lower_bound_s(b.turn_rad, model);
  b.time_s = std::max(b.drive_s, b.turn_s);
  return b;
}

double headland_depth_m(const Pose2& from, const Maneuver& m, const Geometry& g) {
  const Vec2 out = dir(from.yaw_rad);
  const double hl = 0.5 * g.footprint_length_m, hw = 0.5 * g.footprint_width_m;
  double depth = -1e300;
  for_each_pose(from, m, 0.02, std::hypot(hl, hw), [&](const Pose2& p, std::size_t) {
    // The footprint's furthest extent along `out`: centre plus the rectangle's support.
    const double c = std::cos(p.yaw_rad), s = std::sin(p.yaw_rad);
    const double support = hl * std::abs(c * out.x + s * out.y) + hw * std::abs(-s * out.x + c * out.y);
    depth = std::max(depth, (Vec2{p.x_m, p.y_m} - xy(from)).dot(out) + support);
  });
  return depth;
}

namespace {

// A search's outcome as a candidate: evaluated like the others when the
// search found a way, infeasible with its message when not. False when the
// deadline ran out (the plan fails loudly).
bool add_searched(TransitionPlan& plan, const TransitionRequest& r, Draft&& d, bool found, const std::string& message, std::size_t checks,
                  bool timed_out, const MotionModel& model, const FootprintChecker& checker, const TransitionOptions& o,
                  const TransitionContext& ctx) {
  plan.ompl_collision_checks += checks;
  if (timed_out) {
    plan.timed_out = true;
    plan.reason = message;
    return false;
  }
  Candidate c = evaluate(r, std::move(d), model, &checker, o, ctx);
  if (!found) {
    c.feasible = false;
    c.why_not = message;
  }
  plan.candidates.push_back(std::move(c));
  return true;
}

// The steering an OMPL search steers with: Reeds-Shepp curves (with
// reversing), or Dubins curves (forwards only).
enum class Steering { reeds_shepp, dubins };

// What a search found: the steering of a way within the reverse policy, if
// any; `timed_out` when the deadline ran out (the plan fails loudly).
struct SearchOutcome {
  std::optional<Steering> found;
  bool timed_out = false;
};

// One search towards both ways of entering the next lane: on Reeds-Shepp
// steering, and when the reverse policy refuses its path (or allows no
// reversing at all), on Dubins steering; `only` restricts it to one.
SearchOutcome search_with(TransitionPlan& plan, const TransitionRequest& r, const MotionModel& model, const FootprintChecker& checker,
                          const TransitionOptions& o, const TransitionContext& ctx, OmplPlanner planner, std::size_t budget,
                          std::optional<Steering> only) {
  std::vector<Pose2> goals{{r.to_point.x, r.to_point.y, r.to_heading_rad}};
  if (r.allow_reverse_entry) goals.push_back({r.to_point.x, r.to_point.y, wrap_to_pi(r.to_heading_rad + kPi)});
  const bool never_reverse = o.max_reverse_m && *o.max_reverse_m <= 0.0;
  const std::string name = planner == OmplPlanner::rrt_star ? "RRT*" : "RRTConnect";
  for (const Steering steering : {Steering::reeds_shepp, Steering::dubins}) {
    const bool forward_only = steering == Steering::dubins;
    if (only && *only != steering) continue;
    if (never_reverse && !forward_only) continue;
    OmplSearch search{budget, o.seed, o.ompl_box_margin_m, ctx.deadline, forward_only, planner};
    if (planner == OmplPlanner::rrt_star) {
      // A transit through open headland keeps the curve headroom the smoother needs.
      search.seed = o.seed ^ 0x5bd1e995u;
      search.radius_scale = 1.0 + std::max(0.0, o.curve_headroom);
    }
    const OmplResult found = plan_with_ompl(r.from, goals, model, checker, search);
    const bool reversed = found.exact && found.goal == 1;
    Draft d{TransitionFamily::ompl,
            name + (forward_only ? " forwards only, " : ", ") +
                (found.exact ? (reversed ? "enter reversed" : "enter forwards") : "either entry"),
            found.maneuver, reversed};
    if (!add_searched(plan, r, std::move(d), found.exact, found.message, found.collision_checks, found.timed_out, model, checker, o, ctx)) {
      return {std::nullopt, true};
    }
    if (plan.candidates.back().feasible && !plan.candidates.back().breaks_reverse_policy) return {steering};
    if (!plan.candidates.back().breaks_reverse_policy) return {};
  }
  return {};
}

// RRTConnect, and for a transit RRT* when the way RRTConnect found is long
// (over 10 m) and either reverses or wanders (over 1.2 times the straight
// line plus a turn round): forwards only first, and on Reeds-Shepp steering
// only when no forward way is found. Its budget grows with the way's length
// (10,000 collision checks a metre) up to the option's.
bool search_with_ompl(TransitionPlan& plan, const TransitionRequest& r, const MotionModel& model, const FootprintChecker& checker,
                      const TransitionOptions& o, const TransitionContext& ctx) {
  const SearchOutcome found = search_with(plan, r, model, checker, o, ctx, OmplPlanner::rrt_connect, o.ompl_collision_checks, std::nullopt);
  if (found.timed_out) return false;
  if (!found.found || o.optimal_collision_checks == 0) return true;
  const Maneuver& first = plan.candidates.back().maneuver;
  const double way = first.length_m();
  const double straight = std::hypot(r.to_point.x - r.from.x_m, r.to_point.y - r.from.y_m);
  const bool wanders = way > 1.2 * straight + 2.0 * kPi * model.min_turning_radius_m();
  if (way < 10.0 || (!wanders && longest_reverse_m(first) <= 1.0)) return true;
  const std::size_t budget = std::min(o.optimal_collision_checks, static_cast<std::size_t>(10000.0 * way));
  const SearchOutcome forwards = search_with(plan, r, model, checker, o, ctx, OmplPlanner::rrt_star, budget, Steering::dubins);
  if (forwards.timed_out) return false;
  if (!forwards.found && found.found == Steering::reeds_shepp) {
    return !search_with(plan, r, model, checker, o, ctx, OmplPlanner::rrt_star, budget, Steering::reeds_shepp).timed_out;
  }
  return true;
}

// The guided transit, entering forwards, then in reverse, with a budget as
// large as the search's for all its segment searches together.
bool search_guided(TransitionPlan& plan, const TransitionRequest& r, const MotionModel& model, const FootprintChecker& checker,
                   const TransitionOptions& o, const TransitionContext& ctx) {
  for (const bool reversed : {false, true}) {
    if (reversed && !r.allow_reverse_entry) continue;
    const Pose2 goal{r.to_point.x, r.to_point.y, reversed ? wrap_to_pi(r.to_heading_rad + kPi) : r.to_heading_rad};
    const std::size_t budget = o.ompl_collision_checks;
    const GuidedResult g = guided_maneuver(r.from, goal, r.to_heading_rad, model, checker, std::min<std::size_t>(20000, budget), budget,
                                           o.seed * 4 + (reversed ? 3 : 2), ctx.deadline);
    Draft d{TransitionFamily::guided,
            "along the grid's shortest path, " + std::to_string(g.waypoints) + " waypoints, " +
                (reversed ? "enter reversed" : "enter forwards"),
            g.maneuver, reversed};
    if (!add_searched(plan, r, std::move(d), g.ok, g.message, g.collision_checks, g.timed_out, model, checker, o, ctx)) return false;
    if (plan.candidates.back().feasible) return true;
  }
  return true;
}

bool any_feasible(const TransitionPlan& plan) {
  return std::any_of(plan.candidates.begin(), plan.candidates.end(), [](const Candidate& c) { return c.feasible; });
}

}  // namespace

TransitionPlan plan_transition(const TransitionRequest& r, const MotionModel& model, const FootprintChecker* checker,
                               const TransitionOptions& o, const TransitionContext& ctx) {
  TransitionPlan plan;
  const double tightest = model.min_turning_radius_m();
  const double wide = tightest * (1.0 + std::max(0.0, o.curve_headroom));
  for (Draft& d : drafts(r, model, o, wide)) plan.candidates.push_back(evaluate(r, std::move(d), model, checker, o, ctx));
  // The tightest curves when no wider one is free.
  const auto free_curve = [&plan] {
    return std::any_of(plan.candidates.begin(), plan.candidates.end(), [](const Candidate& c) {
      return c.feasible && (c.family == TransitionFamily::uturn || c.family == TransitionFamily::fishtail);
    });
  };
  if (wide > tightest && allowed(TransitionFamily::uturn, o.mode) && !free_curve()) {
    std::vector<Draft> tight;
    curve_drafts(r, model, o.clear_margin_m, tightest, tight);
    for (Draft& d : tight) plan.candidates.push_back(evaluate(r, std::move(d), model, checker, o, ctx));
  }
  const bool search = !any_feasible(plan) && checker != nullptr && o.use_ompl && allowed(TransitionFamily::ompl, o.mode) &&
                      (!ctx.may_search || ctx.may_search());
  if (search) {
    plan.used_ompl = true;
    if (!search_with_ompl(plan, r, model, *checker, o, ctx)) return plan;
    if (!any_feasible(plan) && o.guided && !search_guided(plan, r, model, *checker, o, ctx)) return plan;
  }
  rank(plan.candidates);
  if (plan.candidates.empty()) {
    plan.reason = "no family is allowed by the headland mode " + std::string(to_string(o.mode)) + " for this pair of lanes";
    if (o.mode == HeadlandMode::crab && !r.allow_reverse_entry) {
      plan.reason +=
          " (a crab shift between lanes driven in opposite directions enters the next one in reverse, which the reverse "
          "policy does not allow: --reverse anywhere)";
    }
    return plan;
  }
  const Candidate& best = plan.candidates.front();
  if (!best.feasible) {
    plan.reason = "every candidate fails";
    return plan;
  }
  plan.chosen = 0;
  plan.reason = std::string(to_string(best.family)) + " is the best free candidate (" + fixed(best.time_s, 2) + " s";
  if (best.reverse_m > 0.0) plan.reason += ", " + fixed(best.reverse_m, 1) + " m reversed";
  // The runner-up of another family, for the explanation.
  for (std::size_t i = 1; i < plan.candidates.size(); ++i) {
    const Candidate& c = plan.candidates[i];
    if (c.family == best.family) continue;
    if (c.feasible) {
      const double ahead = c.time_s - best.time_s;
      plan.reason += ", " +
                     (ahead >= 0.0 ? fixed(ahead, 2) + " s ahead of " + std::string(to_string(c.family))
                                   : fixed(-ahead, 2) + " s behind " + std::string(to_string(c.family)) + ", which reverses " +
                                         fixed(c.reverse_m, 1) + " m") +
                     "; needs " + fixed(best.depth_m, 2) + " m of headland against " + fixed(c.depth_m, 2) + " m";
    } else {
      plan.reason += "; " + std::string(to_string(c.family)) + " " + c.why_not;
    }
    break;
  }
  plan.reason += ")";
  return plan;
}

double estimate_transition_time(const TransitionRequest& r, const MotionModel& model, HeadlandMode mode) {
  TransitionOptions o;
  o.mode = mode;
  double best = std::numeric_limits<double>::infinity();
  for (Draft& d : drafts(r, model, o, model.min_turning_radius_m())) {
    if (const auto c = model.cost(d.maneuver)) best = std::min(best, c->time_s);
  }
  return best;
}

}  // namespace rowpilot::planner
