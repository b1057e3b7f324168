#pragma once
// A whole-field plan: lanes ordered by the route, every headland transition
// planned (transition.hpp), transits from the start, between blocks and to
// the end planned the same way through the free space, and the result time-
// parametrised and sampled into a Trajectory.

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
  TransitionOptions transition;
  MotionLimits limits;
  double lane_speed_mps = 1.0;      // cruise speed in the lanes (capped by the counter-phase limit)
  double sample_spacing_m = 0.1;    // trajectory samples at most this far apart
  double clearance_margin_m = 0.02; // footprint margin for collision checks
  std::optional<Pose2> start;       // default: the field's first entrance (or the first lane's entry)
  std::optional<Pose2> end;         // default: the start
  unsigned seed = 1;                // OMPL's random seed: plans are reproducible
  // Called after each transition with (done, total).
  std::function<void(std::size_t, std::size_t)> progress;
};

struct PlannedTransition {
  std::string from;  // lane id, or "start"
  std::string to;    // lane id, or "end"
  TransitionRequest request;
  TransitionPlan plan;
};

struct Plan {
  Trajectory trajectory;
  std::vector<LaneVisit> route;
  std::vector<PlannedTransition> transitions;
  Pose2 start{};
  Pose2 end{};
};

// Throws rowpilot::Error (infeasible, exit 3) when a transition cannot be
// made, naming the lanes, the families tried and why (how much deeper the
// headland must be, what blocks the way).
[[nodiscard]] Plan plan_field(const maps::Field& field, const maps::FieldLayout& layout, const maps::DistanceField& distance,
                              const VehicleProfile& vehicle, const PlanOptions& options);

// Samples a maneuver from `from` (travel frame) into trajectory samples,
// re-steering pauses included; `flipped` when the robot's back leads.
void append_maneuver(Trajectory& t, const Pose2& from, const Maneuver& m, bool flipped, const MotionModel& model,
                     double spacing_m, int lane_id);

}  // namespace rowpilot::planner
