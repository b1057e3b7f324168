#pragma once
// Replanning a plan while the robot drives it, round an obstacle reported on
// the way (maps/live_obstacles.hpp): a crab dodge within a lane, or a new way
// from where the robot stops in a headland to the next lane. Where the
// obstacle leaves room between itself and the rows, the robot rolls from
// its straight wheels into a crab ramp, shifts sideways by the smallest
// offset that keeps the obstacle margin, drives past at that offset with its
// heading unchanged, and shifts back onto the lane's line, all without
// stopping (the ramps are sized for the steering's rate and acceleration,
// motion_model.hpp). The stretch is checked against the layout's distance
// field (the rows, and everything else the plan keeps clear of) and against
// every obstacle standing, and timed so that its speed meets the plan's at
// both ends. The rest of the plan is kept, shifted in time.
//
// It is a splice, not a new plan: the samples before the dodge are the old
// plan's, unchanged, so a tracker that is driving them swaps the path under
// the robot without a stop (tracker::PathTracker::replace_path). Costs one
// pass over the lane's samples and a copy of the plan: no search.
//
// An obstacle on a headland turn or a transit is replanned round instead
// (reconnect): from the sample where the robot stops for it (at rest) to
// the next lane's entry (or the plan's end), with the transition planner
// (its analytic families, then OMPL) on a copy of the layout's distance
// field with the obstacles stamped in, grown by the margin. The lane after
// is re-timed from rest; the rest of the plan is kept, shifted in time.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rowpilot/maps/footprint.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/maps/live_obstacles.hpp"
#include "rowpilot/planner/motion_model.hpp"
#include "rowpilot/planner/trajectory.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::planner {

struct DodgeOptions {
  // Kept between the footprint and every obstacle; nullopt: the profile's
  // safety.obstacle_margin_m.
  std::optional<double> obstacle_margin_m;
  double offset_step_m = 0.05;  // the sideways offsets tried, smallest first
  MotionLimits limits;          // the plan's (the crab ramps are sized with them)
  // The reconnect's OMPL search, when no analytic transition is free: its
  // budget in collision checks and its seed (deterministic, as the plan's).
  std::size_t ompl_collision_checks = 20000;
  std::uint64_t seed = 1;
};

// A plan with a stretch replaced.
struct Splice {
  Trajectory trajectory;
  // Samples [0, first) are the old plan's, unchanged; the new stretch runs
  // from sample first - 1 (the old plan's, where it leaves it) to
  // `rejoin`, which is the old plan's sample `rejoin_old`; after it the
  // old plan's samples follow, shifted in time and path length.
  std::size_t first = 0;
  std::size_t rejoin = 0;
  std::size_t rejoin_old = 0;
  double offset_m = 0.0;  // sideways, + to the left of the lane's direction
  double crab_rad = 0.0;  // the crab angle of the shift (its sign: the shift's)
  double ahead_m = 0.0;   // from the earliest sample allowed to where the dodge leaves the lane's line
  double length_m = 0.0;  // of the new stretch
  double delay_s = 0.0;   // how much later the rest of the plan ends
  std::string obstacle;   // the id of the obstacle dodged
  std::string text;       // "dodging 'rock' 0.45 m to the left in lane 'lane-037': ..."
  bool dodge = true;      // a dodge in a lane; false: a reconnect (offset and crab unset)
};

struct ReplanResult {
  std::optional<Splice> splice;
  std::string why_not;  // when there is none: why ("lane 'lane-037' is too narrow: ...")
};

class Replanner {
 public:
  // Checks on the layout's distance field and low crop (kept alive by the
  // replanner) with the vehicle's footprint.
  Replanner(const maps::FieldLayout& layout, const VehicleProfile& vehicle, const DodgeOptions& options = {});

  // A dodge round whatever blocks `plan` at sample `blocked` (the first
  // sample whose footprint comes within the margin of an obstacle,
  // tracker::first_hazard), leaving the old plan no earlier than sample
  // `earliest` (where the robot can still take the new path). Only a lane
  // driven forwards on straight wheels, straight over the dodge, is
  // dodged; anything else, no room between the obstacle and the rows, or
  // no room along the lane before the obstacle or before the lane's end,
  // gives the reason instead. Never throws for a plan that validates.
  [[nodiscard]] ReplanResult dodge(const Trajectory& plan, std::size_t earliest, std::size_t blocked,
                                   const std::vector<maps::LiveObstacle>& obstacles) const;

  // A new way round whatever blocks `plan` at sample `blocked` (a headland
  // turn or a transit): the robot stops at the last sample before it, no
  // earlier than `earliest` (where it can still stop: its braking distance
  // on), whose footprint is clear of the grown obstacles, and drives from
  // rest to the entry of the next lane, or to the plan's end. Refused with
  // the reason when no such stop lies between the lane before and the
  // obstacle (a lane's rest would be lost), when the obstacle stands at the
  // next lane's entry, when that lane is driven in reverse, and when the
  // transition planner finds no way. Never throws for a plan that validates.
  [[nodiscard]] ReplanResult reconnect(const Trajectory& plan, std::size_t earliest, std::size_t blocked,
                                       const std::vector<maps::LiveObstacle>& obstacles) const;

  [[nodiscard]] double obstacle_margin_m() const noexcept { return margin_; }

 private:
  std::shared_ptr<const maps::DistanceField> distance_;
  std::shared_ptr<const maps::LowCrop> low_crop_;
  maps::FootprintChecker checker_;
  MotionModel model_;
  VehicleProfile vehicle_;
  DodgeOptions options_;
  double margin_ = 0.0;
  std::vector<maps::Lane> lanes_;
};

}  // namespace rowpilot::planner
