#pragma once
// OMPL behind a plain interface (OMPL's headers stay out of the public ones):
// Dubins and Reeds-Shepp curves as maneuvers, and a sampling-based search.

#include <cstdint>
#include <string>
#include <vector>

#include "rowpilot/planner/motion_model.hpp"
#include "rowpilot/planner/sweep.hpp"
#include "rowpilot/planner/transition.hpp"

namespace rowpilot::planner {

// Shortest forward-only (Dubins) and forward/reverse (Reeds-Shepp) curves of
// the given turning radius between two poses, as primitives.
[[nodiscard]] Maneuver dubins_maneuver(const Pose2& from, const Pose2& to, double radius_m);
[[nodiscard]] Maneuver reeds_shepp_maneuver(const Pose2& from, const Pose2& to, double radius_m);

// The sampling-based planner of a search: RRTConnect returns the first way
// its two trees find; RRT* (asymptotically optimal) spends its whole budget
// shortening the way, by drive distance (Reeds-Shepp or Dubins length, a
// reversal costing as much as the wheels' re-steering there).
enum class OmplPlanner { rrt_connect, rrt_star };

struct OmplSearch {
  std::size_t collision_checks = 20000;  // the search's work budget (its shortcutting gets as many again)
  std::uint64_t seed = 1;                // this search's own random sequence
  // Half-size margin of the sampling box around start and goal, m; the whole grid when <= 0.
  double box_margin_m = 0.0;
  const Deadline* deadline = nullptr;  // the outer wall-clock safety limit, if any
  bool forward_only = false;           // Dubins steering instead of Reeds-Shepp: never reverses
  OmplPlanner planner = OmplPlanner::rrt_connect;
  double radius_scale = 1.0;  // steer on this multiple of the tightest radius (>= 1)
};

struct OmplResult {
  bool exact = false;      // an exact solution: the maneuver ends at a goal
  std::size_t goal = 0;    // which of the goals it ends at
  bool timed_out = false;  // stopped by the deadline (the caller fails loudly)
  Maneuver maneuver;
  std::string message;               // why not, when not exact
  std::size_t collision_checks = 0;  // the work it took
};

// RRTConnect in SE(2) with counter-phase Reeds-Shepp steering at the motion
// model's radius and the footprint checker as validity checker, then a
// greedy shortcut of the path through the same steering. Deterministic: the
// budget counts collision checks, the sampler draws from a generator seeded
// by `search.seed` alone, nearest neighbours are exact with ties to the
// older state, and the shortcut takes no random choices.
// With several goals (a lane entered forwards or in reverse), one search
// grows a tree from each goal and ends at whichever it reaches.
[[nodiscard]] OmplResult plan_with_ompl(const Pose2& from, const std::vector<Pose2>& goals, const MotionModel& model,
                                        const FootprintChecker& checker, const OmplSearch& search);

// A transit along the shortest path on the grid (A* over the cells whose
// distance is at least the room the footprint needs to turn on the spot,
// then, when there is no such way, the room it needs across it; 8-connected,
// ties to the lower cell index, steps dearer near obstacles so that it keeps
// to the middle of a headland): waypoints every 3 m
// along it, facing along it, joined by Reeds-Shepp curves at the model's
// radius where their sweep is free and by OMPL searches in a box 4 m round
// the two waypoints where not, each of at most `segment_checks`, all of them
// together at most `total_checks` collision checks. A segment that fails
// closes the grid round it (a gap the disc passes but the body cannot) and
// the way is sought again, three times at most. For long transits
// through narrow headlands, where one search through the whole field seldom
// finds the way. The maneuver ends at `to`.
struct GuidedResult {
  bool ok = false;
  bool timed_out = false;
  Maneuver maneuver;
  std::size_t waypoints = 0;
  std::size_t collision_checks = 0;
  std::string message;  // why not, when not ok
};
// The way ends straight along `to_travel_rad` (the travel into a lane), up
// to 2 m where the footprint is free.
[[nodiscard]] GuidedResult guided_maneuver(const Pose2& from, const Pose2& to, double to_travel_rad, const MotionModel& model,
                                           const FootprintChecker& checker, std::size_t segment_checks, std::size_t total_checks,
                                           std::uint64_t seed, const Deadline* deadline);

}  // namespace rowpilot::planner
