#pragma once
// Sweeps: collision checks of maneuvers, the footprint (maps/footprint.hpp, the
// model lane derivation uses too) swept along a maneuver's poses.

#include <functional>

#include "rowpilot/core/geometry.hpp"
#include "rowpilot/maps/footprint.hpp"
#include "rowpilot/planner/motion_model.hpp"

namespace rowpilot::planner {

using maps::FootprintChecker;

struct Sweep {
  bool free = true;
  double min_clearance_m = 0.0;
  Pose2 worst{};  // where the clearance is smallest
};
// Checks the poses along a maneuver no further apart than `step_m` at any
// footprint corner (default: half a grid cell).
[[nodiscard]] Sweep sweep(const FootprintChecker& checker, const Pose2& start, const Maneuver& maneuver, double step_m = 0.0);

// Calls `visit` at poses along a maneuver no further apart than step_m at
// any point within `reach_m` of the body origin (pivots are sampled by angle).
void for_each_pose(const Pose2& start, const Maneuver& maneuver, double step_m, double reach_m,
                   const std::function<void(const Pose2&, std::size_t primitive)>& visit);

}  // namespace rowpilot::planner
