#pragma once
// A whole-field plan: lanes ordered by the route, every headland transition
// planned (transition.hpp), transits from the start, between regions and to
// the end planned the same way through the free space, and the result time-
// parametrised and sampled into a Trajectory.
//
// One failing transition does not sink the field: when the next lane cannot
// be reached, the planner enters it from its other end, visits the lane after
// it first (a swap), searches again with a larger budget through the whole
// field, and only then leaves the lane for later, retrying it from where the
// robot ends up. Lanes that stay unreachable are named with the reason; with
// allow_partial the plan drives every other lane and lists them.
//
// Deterministic: the same field, layout, vehicle, options and seed give the
// same plan on any machine under any load. Every budget counts collision
// checks; each OMPL search is seeded from `seed` and the order of the
// searches alone. `time_limit_s` is only an outer safety limit: when it runs
// out, planning fails (rowpilot::Error, infeasible, "time limit").

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "rowpilot/maps/field.hpp"
#include "rowpilot/maps/grid.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/planner/route.hpp"
#include "rowpilot/planner/trajectory.hpp"
#include "rowpilot/planner/transition.hpp"

namespace rowpilot::planner {

struct PlanOptions {
  Pattern pattern;
  // Transitions between lanes of one region (`mode` restricts their families;
  // transits from the start, to the end and between regions use any family)
  // and the OMPL search's first budget.
  TransitionOptions transition;
  // The budget of the second search for a lane the first could not reach,
  // through the whole field, in collision checks.
  std::size_t ompl_retry_collision_checks = 200000;
  // The RRT* search that shortens each transit OMPL planned (from the start,
  // to the end, between regions), in collision checks; 0: none.
  std::size_t transit_collision_checks = 1000000;
  MotionLimits limits;
  // Which way the robot may drive; nullopt: the vehicle profile's
  // (`driving`). Unless it reverses anywhere, lanes are driven forwards, a
  // lane blocked at one end cannot be driven, and no transition reverses
  // further in one go than it allows.
  std::optional<DrivingPolicy> driving;
  double lane_speed_mps = 1.0;    // cruise speed in the lanes (capped by the counter-phase limit)
  double sample_spacing_m = 0.1;  // trajectory samples at most this far apart
  std::optional<Pose2> start;     // default: the field's first entrance (or the first lane's entry)
  std::optional<Pose2> end;       // default: the start
  // Only these lanes (indices into FieldLayout::lanes, e.g. those a stopped
  // run has not driven: plan --resume); nullopt: every lane.
  std::optional<std::vector<std::size_t>> lanes;
  std::uint64_t seed = 1;       // seeds every OMPL search: plans are reproducible
  bool allow_partial = false;   // plan the reachable lanes and list the others instead of failing
  double time_limit_s = 600.0;  // outer wall-clock safety limit, in [0, 1e6] (0: none)
  // Called after each lane with (lanes driven, lanes in the layout).
  std::function<void(std::size_t, std::size_t)> progress;

  // Throws rowpilot::Error (bad input) for the first value out of its
  // range, its key in Error::options ("PlanOptions::sample_spacing_m",
  // "PlanOptions::limits.transit_speed_mps") for a front end to name as its
  // user sets it: lane speed in (0, 20] m/s, sample spacing in (0, 5] m, OMPL
  // budgets in [1, 1e8] and the transit budget in [0, 1e8] collision checks,
  // the time limit in [0, 1e6] s, finite start and end poses, and the
  // limits (MotionLimits::validate). plan_field calls it first.
  void validate() const;
};

struct PlannedTransition {
  std::optional<std::size_t> from_lane;  // index into FieldLayout::lanes; none: from the start pose
  std::optional<std::size_t> to_lane;    // none: to the end pose
  std::string from;                      // for messages: the lane's id, "start", or "<id> (backed out)"
  std::string to;                        // for messages: the lane's id or "end"
  TransitionRequest request;
  TransitionPlan plan;
  // Set when the transition begins by driving the lane just visited back
  // out in reverse (an out-and-back lane): that lane's index.
  std::optional<std::size_t> retrace_lane;
  // True when `to` is a lane driven through as a corridor (a transit, not
  // its visit): the next transition leaves it towards the lane sought.
  bool into_corridor = false;
  // Not between lanes of one region (from the start, to the end, between
  // regions): planned, costed and sampled at the transit speed
  // (MotionModel::for_transits), its samples of kind transit.
  bool transit = false;
};

struct SkippedLaneReport {
  std::size_t lane = 0;  // index into FieldLayout::lanes
  std::string reason;
};

struct Plan {
  Trajectory trajectory;
  std::vector<LaneVisit> route;  // as driven
  std::vector<PlannedTransition> transitions;
  std::vector<Region> regions;
  std::vector<SkippedLaneReport> skipped;  // unreachable lanes (only with allow_partial)
  std::vector<std::string> notes;          // where the plan left the route's order, and why
  std::size_t ompl_collision_checks = 0;   // the work every OMPL search took
  DrivingPolicy driving;                   // the reverse policy planned under
  Pose2 start{};
  Pose2 end{};
};

// Plans on the layout's own distance field and footprint model. Throws
// rowpilot::Error (infeasible, exit 3) when a lane cannot be reached
// (naming each such lane and why: the candidates tried, how much deeper the
// headland must be, what blocks the way) unless allow_partial, when the
// start pose is not free, when no lane at all can be reached, and when the
// time limit runs out; bad_input for bad options.
[[nodiscard]] Plan plan_field(const maps::Field& field, const maps::FieldLayout& layout, const VehicleProfile& vehicle,
                              const PlanOptions& options);

// Samples a maneuver from `from` (travel frame) into trajectory samples of
// `kind`, re-steering pauses included; `flipped` when the robot's back
// leads. The speeds are the model's top speeds (MotionModel::top_speed).
void append_maneuver(Trajectory& t, const Pose2& from, const Maneuver& m, bool flipped, const MotionModel& model, double spacing_m,
                     int lane_id, SegmentKind kind = SegmentKind::transition);

}  // namespace rowpilot::planner
