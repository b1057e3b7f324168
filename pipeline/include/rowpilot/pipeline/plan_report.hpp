#pragma once
// The plan's report as text, as `rowpilot plan` prints it: each transition's
// candidates and why the winner won, the smoother's before/after table, the
// summary. The CLI and the Python package (PlanReport) print the same.

#include <string>
#include <vector>

#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/planner/plan.hpp"
#include "rowpilot/planner/smoother.hpp"

namespace rowpilot::pipeline {

// For each transition: every candidate's time, length, headland depth and
// verdict, and why the winner won.
[[nodiscard]] std::string explain(const planner::Plan& plan);

// The before/after table and the runs smoothed, needing none and refused
// (with the reasons counted); `every_run` lists each refused run too.
[[nodiscard]] std::string smoothing_report(const planner::SmoothResult& r, bool every_run);

// Each lane-to-lane transition's time against its kinematic lower bound
// (planner::transition_lower_bound, from the lane speed: the fastest speed
// in the lanes): as planned (the chosen candidate's time, costed as the
// smoother drives it when the plan is smoothed), which the bound is for,
// and as the trajectory drives it, from the last sample of the lane it
// leaves to the first of the lane it enters. The smoothed metre of each
// lane that the robot rolls through belongs to its lane, and the turn
// starts there, so the driven time is shorter than the whole maneuver and
// is not held against the bound. Transitions that back out of a lane
// first, turn round in it, or pass through another lane as a corridor, and
// the transits (from the start, to the end, between regions:
// transit_timings), are not counted here.
struct TransitionTiming {
  std::size_t index = 0;  // into Plan::transitions
  double time_s = 0.0;    // as planned
  double driven_s = 0.0;  // as the trajectory drives it
  planner::TransitionBound bound;
};
[[nodiscard]] std::vector<TransitionTiming> lane_transition_timings(const planner::Plan& plan, const planner::MotionModel& model);
// The same for the transits that neither retrace a lane nor pass one as a
// corridor, their bounds at the transit speed (MotionModel::for_transits).
[[nodiscard]] std::vector<TransitionTiming> transit_timings(const planner::Plan& plan, const planner::MotionModel& model);

// The timings' total against the total of their bounds, and the worst ratio.
struct TimingTotals {
  std::size_t count = 0;
  double time_s = 0.0, driven_s = 0.0, bound_s = 0.0;
  double worst_ratio = 0.0;
  std::size_t worst = 0;  // index into Plan::transitions
  [[nodiscard]] double ratio() const { return bound_s > 0.0 ? time_s / bound_s : 0.0; }
};
[[nodiscard]] TimingTotals totals(const std::vector<TransitionTiming>& timings);

// The plan's summary; `model` (the motion model planned with) gives the
// transitions' lower bounds.
[[nodiscard]] std::string summary(const planner::Plan& plan, const maps::FieldLayout& layout, const planner::MotionModel& model,
                                  double planning_s);

}  // namespace rowpilot::pipeline
