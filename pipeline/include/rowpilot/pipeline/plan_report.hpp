#pragma once
// The plan's report as text, as `rowpilot plan` prints it: each transition's
// candidates and why the winner won, the smoother's before/after table, the
// summary. The CLI and the Python package (PlanReport) print the same.

#include <string>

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

[[nodiscard]] std::string summary(const planner::Plan& plan, const maps::FieldLayout& layout, double planning_s);

}  // namespace rowpilot::pipeline
