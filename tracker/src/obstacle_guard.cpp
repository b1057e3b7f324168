#include "rowpilot/tracker/obstacle_guard.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot::tracker {

namespace {

// The hold point for standing at sample h: in the first segment from `k`
// that runs on beyond h (one that ends at h is finished; the next, which
// starts there, is not started).
HoldPoint hold_for(const PathReference& path, std::size_t k, std::size_t h) {
  const auto& segments = path.segments();
  for (; k < segments.size(); ++k) {
    if (h < segments[k].last) return {k, std::max(h, segments[k].first)};
  }
  return {segments.size() - 1, segments.back().last};
}

// The first sample from `from` at least `ahead_m` further along the path (the last one if none is).
std::size_t sample_ahead(const PathReference& path, std::size_t from, double ahead_m) {
  const std::size_t n = path.trajectory().samples.size();
  const double target = path.distance_m(from) + ahead_m;
  std::size_t i = from;
  while (i + 1 < n && path.distance_m(i) < target) ++i;
  return i;
}

double mean_speed(const WheelStates& wheels) {
  double speed = 0.0;
  for (const WheelState& w : wheels) speed += 0.25 * std::abs(w.speed_mps);
  return speed;
}

// The dodge leaves the path at least this far beyond where the robot will be
// when the new path takes effect (its lag and two control periods on).
constexpr double kDodgeLeadM = 0.2;
// Replans tried one after another in one update (obstacles one behind another).
constexpr int kMaxReplans = 4;

}  // namespace

maps::Polygon plan_area(const planner::Trajectory& plan) {
  constexpr double kGrowM = 20.0;
  maps::Box box = maps::bg::make_inverse<maps::Box>();
  for (const planner::TrajectorySample& s : plan.samples) maps::bg::expand(box, maps::Point{s.x_m, s.y_m});
  maps::Polygon area;
  maps::bg::convert(maps::Box{{box.min_corner().x() - kGrowM, box.min_corner().y() - kGrowM},
                              {box.max_corner().x() + kGrowM, box.max_corner().y() + kGrowM}},
                    area);
  return area;
}

std::optional<ObstacleHazard> first_hazard(const PathReference& path, std::size_t segment, std::size_t from_sample,
                                           const std::vector<maps::LiveObstacle>& obstacles, const Geometry& geometry, double margin_m) {
  const auto& segments = path.segments();
  const auto& samples = path.trajectory().samples;
  if (obstacles.empty() || segment >= segments.size()) return std::nullopt;
  // Anything nearer the body origin than this may touch the footprint.
  const double reach = 0.5 * std::hypot(geometry.footprint_length_m, geometry.footprint_width_m);
  for (std::size_t k = segment; k < segments.size(); ++k) {
    const Segment& g = segments[k];
    for (std::size_t i = k == segment ? std::clamp(from_sample, g.first, g.last) : g.first; i <= g.last; ++i) {
      const planner::TrajectorySample& p = samples[i];
      // Half the way to the next sample, by position and by the footprint's corners turning.
      double sweep = 0.0;
      if (i < g.last) {
        const planner::TrajectorySample& q = samples[i + 1];
        sweep = 0.5 * (std::hypot(q.x_m - p.x_m, q.y_m - p.y_m) + reach * std::abs(angle_diff(q.heading_rad, p.heading_rad)));
      }
      const double within = margin_m + sweep;
      for (const maps::LiveObstacle& o : obstacles) {
        if (std::hypot(p.x_m - o.centre.x, p.y_m - o.centre.y) > reach + o.radius_m + within) continue;
        const double clearance = maps::obstacle_clearance(o, geometry, p.pose());
        if (clearance >= within) continue;
        ObstacleHazard h;
        h.obstacle = o.id;
        h.sample = i;
        h.clearance_m = clearance;
        const std::size_t start = std::clamp(from_sample, segments[segment].first, segments[segment].last);
        h.hold = hold_for(path, segment, i > start ? i - 1 : start);
        h.ahead_m = std::max(0.0, path.distance_m(h.hold.sample) - path.distance_m(start));
        return h;
      }
    }
  }
  return std::nullopt;
}

ObstacleGuard::ObstacleGuard(const VehicleProfile& profile, std::optional<maps::Polygon> boundary)
    : profile_(profile), set_(boundary ? maps::ObstacleSet(std::move(*boundary)) : maps::ObstacleSet()) {}

void ObstacleGuard::log(double t_s, std::string text) { events_.push_back({t_s, std::move(text)}); }

double ObstacleGuard::braking_distance_m(double speed_mps, double lag_s) const noexcept {
  return speed_mps * speed_mps / (2.0 * braking_decel_mps2(profile_)) + speed_mps * lag_s;
}

void ObstacleGuard::report(const maps::ObstacleReport& report, double now_s) {
  if (const auto why = set_.apply(report, now_s)) {
    ++counts_.refused;
    log(now_s, "refused: " + *why);
    return;
  }
  ++counts_.reported;
  log(now_s, "reported: " + maps::describe(report));
}

void ObstacleGuard::replan(PathTracker& tracker, double now_s, double speed_mps) {
  for (int tries = 0; hazard_ && replanner_ && tries < kMaxReplans; ++tries) {
    const PathReference& path = tracker.path();
    const planner::Trajectory& plan = path.trajectory();
    const double lead = speed_mps * (tracker.options().lag_s + 2.0 * tracker.options().dt_s) + kDodgeLeadM;
    planner::ReplanResult d = replanner_->dodge(plan, sample_ahead(path, tracker.sample(), lead), hazard_->sample, set_.obstacles());
    // Off the lanes: a new way from a stop the robot can still make before it.
    if (!d.splice && plan.samples[hazard_->sample].kind != planner::SegmentKind::lane) {
      const double braking = braking_distance_m(speed_mps, tracker.options().lag_s) + lead;
      d = replanner_->reconnect(plan, sample_ahead(path, tracker.sample(), braking), hazard_->sample, set_.obstacles());
    }
    if (d.splice && !tracker.replace_path(std::make_shared<const PathReference>(std::move(d.splice->trajectory)), d.splice->first)) {
      d.why_not = "the robot is past where the new way leaves the path";
      d.splice.reset();
    }
    if (!d.splice) {
      ++counts_.not_passed;
      log(now_s, "obstacle '" + hazard_->obstacle + "' cannot be passed: " + d.why_not);
      return;
    }
    ++(d.splice->dodge ? counts_.dodges : counts_.reconnects);
    log(now_s, std::move(d.splice->text));
    hazard_ = first_hazard(tracker.path(), tracker.segment(), tracker.sample(), set_.obstacles(), profile_.geometry,
                           profile_.safety.obstacle_margin_m);
  }
}

void ObstacleGuard::update(PathTracker& tracker, double now_s, const WheelStates& wheels) {
  for (const std::string& id : set_.expire(now_s)) log(now_s, "obstacle '" + id + "': its lifetime ended");
  if (seen_version_ == set_.version() || tracker.finished()) return;
  seen_version_ = set_.version();
  const bool was_held = hazard_.has_value();
  const double speed = mean_speed(wheels);
  hazard_ = first_hazard(tracker.path(), tracker.segment(), tracker.sample(), set_.obstacles(), profile_.geometry,
                         profile_.safety.obstacle_margin_m);
  replan(tracker, now_s, speed);
  if (!hazard_) {
    tracker.hold_at(std::nullopt);
    if (was_held) ++counts_.resumed, log(now_s, "the path ahead is clear: driving on");
    return;
  }
  const bool moved = tracker.hold() != hazard_->hold;
  tracker.hold_at(hazard_->hold);
  if (!moved) return;
  if (!was_held) ++counts_.holds;
  std::string text = "obstacle '" + hazard_->obstacle + "' ahead: stopping " + fixed(hazard_->ahead_m, 2) + " m on, " +
                     fixed(profile_.safety.obstacle_margin_m, 2) + " m before it";
  const double braking = braking_distance_m(speed, tracker.options().lag_s);
  if (hazard_->hold.segment == tracker.segment() && tracker.phase() == TrackerPhase::drive && hazard_->ahead_m < braking) {
    if (!was_held) ++counts_.too_close;
    text = "obstacle '" + hazard_->obstacle + "' ahead inside the braking distance (" + fixed(hazard_->ahead_m, 2) + " m to stop in, " +
           fixed(braking, 2) + " m needed at " + fixed(speed, 2) + " m/s): braking at once";
  }
  log(now_s, std::move(text));
}

}  // namespace rowpilot::tracker
