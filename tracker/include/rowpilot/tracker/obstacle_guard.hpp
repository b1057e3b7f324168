#pragma once
// Keeping clear of obstacles reported while the robot drives
// (maps/live_obstacles.hpp): the path ahead of the robot is swept with its
// footprint against the obstacles standing; where it first comes within the
// profile's obstacle margin, the tracker is told to stand one sample before
// (PathTracker::hold_at) and brakes there at the profile's deceleration. An
// obstacle closer than the braking distance is logged as such, and the
// robot stops as soon as the envelope lets it. When the obstacle is cleared
// or its lifetime ends, the hold is lifted and the robot drives on.
//
// With a replanner (set_replanner), an obstacle in a lane is dodged first
// where the lane leaves room (planner/replan.hpp): the dodge is spliced into
// the path the tracker drives, from a point the robot has not reached yet,
// and the robot drives round without stopping. One on a headland turn or a
// transit, reported while the robot can still stop before it, gets a new
// way from that stop to the next lane (Replanner::reconnect), spliced in
// the same way. Where neither works (no room beside it, too close, a lane
// it would cut short), the guard stops the robot before it as without
// one, and says why.

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rowpilot/maps/live_obstacles.hpp"
#include "rowpilot/planner/replan.hpp"
#include "rowpilot/tracker/reference.hpp"
#include "rowpilot/tracker/tracker.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::tracker {

struct ObstacleHazard {
  std::string obstacle;    // its id
  std::size_t sample = 0;  // the first sample ahead whose footprint comes within the margin
  double clearance_m = 0.0;
  HoldPoint hold;        // where to stand: the sample before it
  double ahead_m = 0.0;  // along the path from the robot's nearest point to the hold point
};

// The first sample from `from_sample` (in segment `segment`) to the path's
// end whose footprint (maps::obstacle_clearance) comes closer to one of
// `obstacles` than `margin_m` plus half the way to the next sample (the
// sweep between samples), or nullopt when the path ahead is clear.
[[nodiscard]] std::optional<ObstacleHazard> first_hazard(const PathReference& path, std::size_t segment, std::size_t from_sample,
                                                         const std::vector<maps::LiveObstacle>& obstacles, const Geometry& geometry,
                                                         double margin_m);

// Where obstacles may be reported when no field says: the bounding box of
// the plan's samples grown by 20 m.
[[nodiscard]] maps::Polygon plan_area(const planner::Trajectory& plan);

struct ObstacleEvent {
  double t_s = 0.0;
  std::string text;
};

struct ObstacleCounts {
  std::size_t reported = 0;    // reports applied
  std::size_t refused = 0;     // reports refused (not valid, outside the field)
  std::size_t holds = 0;       // times a hold point was set on a clear path
  std::size_t too_close = 0;   // of them, inside the braking distance
  std::size_t resumed = 0;     // times the path ahead came clear again
  std::size_t dodges = 0;      // dodges spliced into the path (with a replanner)
  std::size_t reconnects = 0;  // new ways round one off the lanes (with a replanner)
  std::size_t not_passed = 0;  // hazards the replanner could neither dodge nor pass (then held)
};

class ObstacleGuard {
 public:
  // `boundary`: the field's, outside which an obstacle is refused.
  explicit ObstacleGuard(const VehicleProfile& profile, std::optional<maps::Polygon> boundary = std::nullopt);

  // A report received at `now_s` (the clock update() is given): applied, or
  // refused; logged either way.
  void report(const maps::ObstacleReport& report, double now_s);
  // Dodges obstacles in lanes before holding for them (null: holds only).
  void set_replanner(std::shared_ptr<const planner::Replanner> replanner) { replanner_ = std::move(replanner); }
  // The area later reports must meet (nullopt: anywhere).
  void set_area(std::optional<maps::Polygon> area) { set_.set_boundary(std::move(area)); }
  // Before each step of `tracker`: ends lifetimes, seeks the first hazard
  // on the path ahead when the obstacles changed, and sets or lifts the
  // tracker's hold point. `wheels` (as measured) give the speed for the
  // braking distance.
  void update(PathTracker& tracker, double now_s, const WheelStates& wheels);

  [[nodiscard]] const maps::ObstacleSet& obstacles() const noexcept { return set_; }
  [[nodiscard]] const std::optional<ObstacleHazard>& hazard() const noexcept { return hazard_; }
  [[nodiscard]] const std::vector<ObstacleEvent>& events() const noexcept { return events_; }
  [[nodiscard]] const ObstacleCounts& counts() const noexcept { return counts_; }
  // The braking distance from `speed_mps` at the profile's deceleration,
  // with the tracker's lag (TrackerOptions::lag_s) rolled at that speed.
  [[nodiscard]] double braking_distance_m(double speed_mps, double lag_s) const noexcept;

 private:
  void log(double t_s, std::string text);
  // Replaces the tracker's path with dodges or new ways round the hazard, while the replanner finds one.
  void replan(PathTracker& tracker, double now_s, double speed_mps);
  VehicleProfile profile_;
  std::shared_ptr<const planner::Replanner> replanner_;
  maps::ObstacleSet set_;
  std::optional<std::uint64_t> seen_version_;
  std::optional<ObstacleHazard> hazard_;
  std::vector<ObstacleEvent> events_;
  ObstacleCounts counts_;
};

}  // namespace rowpilot::tracker
