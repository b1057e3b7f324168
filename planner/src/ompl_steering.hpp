#pragma once
// OMPL behind a plain interface (OMPL's headers stay out of the public ones):
// Dubins and Reeds-Shepp curves as maneuvers, and a sampling-based search.

#include <string>

#include "rowpilot/planner/footprint.hpp"
#include "rowpilot/planner/motion_model.hpp"

namespace rowpilot::planner {

// Shortest forward-only (Dubins) and forward/reverse (Reeds-Shepp) curves of
// the given turning radius between two poses, as primitives.
[[nodiscard]] Maneuver dubins_maneuver(const Pose2& from, const Pose2& to, double radius_m);
[[nodiscard]] Maneuver reeds_shepp_maneuver(const Pose2& from, const Pose2& to, double radius_m);

struct OmplResult {
  bool exact = false;  // an exact solution: the maneuver ends at the goal
  Maneuver maneuver;
  std::string message;  // why not, when not exact
};

// RRTConnect in SE(2) with counter-phase Reeds-Shepp steering at the motion
// model's radius, the footprint checker as validity checker, then OMPL's
// path simplification. Deterministic for a given ompl::RNG seed.
[[nodiscard]] OmplResult plan_with_ompl(const Pose2& from, const Pose2& to, const MotionModel& model,
                                        const FootprintChecker& checker, double time_limit_s);

}  // namespace rowpilot::planner

namespace rowpilot::planner {
// Seeds OMPL's random number generator once per process (later calls are ignored).
void seed_ompl(unsigned seed);
}  // namespace rowpilot::planner
