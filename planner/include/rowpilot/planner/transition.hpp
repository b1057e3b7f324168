#pragma once
// Headland transitions: from the end of one lane to the start of the next.
// For each transition the planner builds candidates of every family the
// motion model allows, checks each for collisions along its whole sweep,
// measures the headland depth it needs, and picks the fastest free one:
//
//   uturn     forward-only counter-phase arcs and straights (Dubins curves at
//             the 4WIS radius), the next lane entered forwards
//   fishtail  arcs and straights with reversing (Reeds-Shepp curves), e.g. the
//             three-point or omega turns when the lanes are too close for a U
//   crab      out of the lane, a crab shift in a V (forwards out, reversing
//             in), the next lane entered in reverse: heading unchanged; or,
//             round something straight ahead, a dodge (crab out, past, crab
//             back in, all forwards)
//   pivot     out of the lane, pivot, straight, pivot, into the next lane
//   ompl      when no analytic candidate is free: OMPL's RRTConnect on the
//             counter-phase Reeds-Shepp steering, through the free space
//   guided    when asked for and the search fails too: along the shortest
//             path on the grid, Reeds-Shepp curves between waypoints (and
//             OMPL between those a curve cannot join), for long transits
//             through narrow headlands
//
// Poses here are in the travel frame: the robot leaves the lane moving
// "forwards" along `from.yaw_rad`. The plan assembler flips the frame for a
// robot that drives a lane in reverse (the 4WIS body is symmetric).

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rowpilot/core/named.hpp"
#include "rowpilot/planner/deadline.hpp"
#include "rowpilot/planner/motion_model.hpp"
#include "rowpilot/planner/sweep.hpp"

namespace rowpilot::planner {

enum class TransitionFamily { uturn, fishtail, crab, pivot, ompl, guided };
inline constexpr std::array<Named<TransitionFamily>, 6> kTransitionFamilies{{
    {"uturn", TransitionFamily::uturn, "a counter-phase U-turn (Dubins, forwards)"},
    {"fishtail", TransitionFamily::fishtail, "a turn with reversing (Reeds-Shepp)"},
    {"crab", TransitionFamily::crab, "a sideways shift at a crab angle"},
    {"pivot", TransitionFamily::pivot, "turns on the spot"},
    {"ompl", TransitionFamily::ompl, "an OMPL search"},
    {"guided", TransitionFamily::guided, "along the grid's shortest way, OMPL between waypoints"},
}};
[[nodiscard]] std::string_view to_string(TransitionFamily f) noexcept;

// Which families a plan may use: auto = all; uturn = uturn, fishtail (and the searches); crab; pivot.
enum class HeadlandMode { automatic, uturn, crab, pivot };
inline constexpr std::array<Named<HeadlandMode>, 4> kHeadlandModes{{
    {"auto", HeadlandMode::automatic, "every family"},
    {"uturn", HeadlandMode::uturn, "U-turns and fishtails"},
    {"crab", HeadlandMode::crab, "crab shifts"},
    {"pivot", HeadlandMode::pivot, "pivots"},
}};
[[nodiscard]] std::optional<HeadlandMode> parse_headland_mode(std::string_view name) noexcept;
// The mode `name` names; else bad input "<what>: 'name' is not auto, uturn, crab or pivot".
[[nodiscard]] HeadlandMode headland_mode_named(std::string_view name, std::string_view what);
[[nodiscard]] std::string_view to_string(HeadlandMode m) noexcept;

struct TransitionRequest {
  Pose2 from;                 // the exit pose, heading = direction of travel out of the lane
  Vec2 to_point;              // the next lane's entry point
  double to_heading_rad = 0;  // the next lane's direction of travel into it
  bool allow_reverse_entry = true;
  std::string label;  // for messages, e.g. "lane-003 -> lane-004"
  // How far the robot must drive out of each lane before it may turn on the
  // spot or shift sideways (clear of the rows, see clear_depth_m); without a
  // value, the footprint's half diagonal plus the margin.
  std::optional<double> exit_clear_m = std::nullopt;
  std::optional<double> entry_clear_m = std::nullopt;
  // For the reversing cost: the robot arrives with its back leading (a lane
  // driven in reverse: the travel frame's forwards is backwards), and the
  // length of the lane entered, which is driven the way the transition ends.
  bool back_leads = false;
  double lane_after_m = 0.0;
};

// The shortest run-outs out of the two lanes after which the robot can move
// straight across from one to the other, keeping the exit heading, without
// touching anything: it is then past the rows' ends. Lanes side by side
// (within 10 degrees) run out to one line across both, beyond the further
// end, so staggered ends get run-outs of their own; others by as much each.
// Searched in half-cell steps up to max_m; `found` false when nothing is free.
struct RunOuts {
  double exit_m = 0.0;
  double entry_m = 0.0;
  bool found = false;
};
[[nodiscard]] RunOuts runout_depths(const FootprintChecker& checker, const TransitionRequest& request, double max_m = 10.0);
// The shortest run-out straight ahead of `pose` after which the robot could
// turn on the spot (its circumscribed circle is free, and over low crop its
// wheels all round the turn): for transits from the
// start or to the end, which have no second lane. Nullopt when no place
// within max_m is free.
[[nodiscard]] std::optional<double> turn_clear_depth_m(const FootprintChecker& checker, const Pose2& pose, double max_m = 10.0);

// What a footprint collides with.
struct Blocker {
  enum class Kind { boundary, obstacle, anchor, no_go_zone, row, octomap };
  Kind kind = Kind::boundary;
  std::string what;  // "anchor wire of row 'sb46' ('...')", "row 'row-3'", ...
};

struct TransitionOptions {
  HeadlandMode mode = HeadlandMode::automatic;
  bool use_ompl = true;
  // The OMPL search, when the analytic candidates all collide: its work
  // budget per entry orientation in collision checks (never wall-clock
  // time: plans are the same on any machine under any load), its random
  // seed, and the margin of its sampling box around the two lane ends (the
  // whole grid when <= 0).
  std::size_t ompl_collision_checks = 20000;
  std::uint64_t seed = 1;
  double ompl_box_margin_m = 8.0;
  // Also try the guided transit when the search fails (its segment searches
  // together get a budget as large as the search's).
  bool guided = false;
  // A transit (from the start, to the end, between blocks of lanes): once
  // RRTConnect has found a way, an RRT* search of this many collision checks
  // (0: none) looks for a shorter one, preferring forward driving; the
  // faster of the two is taken.
  std::size_t optimal_collision_checks = 0;
  double clear_margin_m = 0.1;  // extra depth when a candidate first drives out of the rows
  // The reverse policy (DrivingPolicy::reverse_limit_m): the longest stretch
  // a candidate may drive backwards in one go (0: never), nullopt for any.
  // Candidates beyond it are infeasible, and the search then steers
  // forwards only.
  std::optional<double> max_reverse_m;
  // Room for the smoother: the uturn and fishtail curves are planned on a
  // radius this fraction wider than the tightest turn, and on the tightest
  // only when none of the wider ones is free. A curve at the tightest radius
  // leaves the smoother no curvature to blend its joints with.
  double curve_headroom = 0.0;
  // Candidates are ranked by time plus this many seconds per metre driven
  // backwards (DrivingPolicy::reverse_cost_s_per_m; the lane entered counts
  // when it is driven in reverse), so that reversing wins only where it
  // saves more.
  double reverse_cost_s_per_m = 0.0;
};

// What the plan around one transition lends it for the call: its outer
// time limit and two questions it can answer. Not options (nothing here is
// a value to keep): each may refer to the caller's state, and is used only
// while plan_transition runs.
struct TransitionContext {
  const Deadline* deadline = nullptr;  // the plan's outer wall-clock limit, if any
  // Asked once the analytic candidates have all failed: whether a search can
  // succeed at all (the plan answers from the grid's connected components).
  std::function<bool()> may_search;
  // Names what blocks a pose (an obstacle, a row, the boundary), for messages.
  std::function<Blocker(Vec2)> describe_blocker;
};

struct Candidate {
  TransitionFamily family = TransitionFamily::uturn;
  std::string variant;  // e.g. "enter forwards", "out 0.60 m, enter reversed"
  Maneuver maneuver;    // travel frame, starting at request.from
  bool enters_reversed = false;
  double time_s = 0.0;
  double resteer_s = 0.0;
  int stops = 0;
  double length_m = 0.0;
  double depth_m = 0.0;                // headland needed beyond the exit lane's end line, footprint included
  double reverse_m = 0.0;              // driven backwards: in the maneuver, and the lane after when it is entered reversed
  double score_s = 0.0;                // time_s + reverse_cost_s_per_m * reverse_m: what the ranking compares
  bool feasible = false;               // kinematically (every primitive has a wheel setting) and collision-free
  std::string why_not;                 // when not feasible
  std::optional<Blocker> blocker;      // what it collides with, when the request can tell (describe_blocker)
  bool breaks_reverse_policy = false;  // infeasible because it reverses further than max_reverse_m
};

struct TransitionPlan {
  std::vector<Candidate> candidates;  // lowest score first; infeasible after feasible
  std::optional<std::size_t> chosen;  // index into candidates
  std::string reason;                 // why the winner won, or why nothing works
  bool used_ompl = false;
  std::size_t ompl_collision_checks = 0;  // the work OMPL's searches took
  bool timed_out = false;                 // the deadline ran out during the OMPL search (the plan fails loudly)
};

// Plans one transition. `checker` may be null (no collision checking: used
// for the route's cost estimates). Never throws for an infeasible request:
// the result has no `chosen` and a reason.
[[nodiscard]] TransitionPlan plan_transition(const TransitionRequest& request, const MotionModel& model, const FootprintChecker* checker,
                                             const TransitionOptions& options, const TransitionContext& context = {});

// The cheapest analytic time, without collision checks, for ordering lanes
// (infinite when no candidate has a wheel setting).
[[nodiscard]] double estimate_transition_time(const TransitionRequest& request, const MotionModel& model, HeadlandMode mode);

// What no maneuver can beat, to judge a transition by (docs/planner.md,
// "Kinematic lower bound"): the robot drives straight out of the exit lane by
// its run-out (exit_clear_m), in a straight line to the point that run-out
// before the next lane's entry, and straight in, at the fastest speed any
// mode has (the transition speed, the mode limits and the wheel speed
// limit), accelerating at the drive's limit from and back to `end_speed_mps`
// (the lane speed); and it turns the heading change it needs (none when it
// may enter reversed and the lanes are antiparallel) as fast as any motion
// can from straight wheels back to straight wheels: on the spot (re-steering
// at rest, the pivot at its rate and acceleration), or rolling, the yaw rate
// sqrt(a_lat k) at curvature k, the curvature ramped as fast as the
// steering rate allows. The bound is the larger of the two times; it
// ignores the geometry a turn must fit (the lanes' spacing) and the drive's
// acceleration in a turn, so it is low.
struct TransitionBound {
  double time_s = 0.0;
  double distance_m = 0.0;  // out, across, in
  double turn_rad = 0.0;    // the heading change it needs
  double drive_s = 0.0;     // the distance at top speed
  double turn_s = 0.0;      // the turn at the top yaw rate
};
[[nodiscard]] TransitionBound transition_lower_bound(const TransitionRequest& request, const MotionModel& model, double end_speed_mps);

// Headland depth the footprint reaches beyond the line through `from`
// perpendicular to its heading, along a maneuver.
[[nodiscard]] double headland_depth_m(const Pose2& from, const Maneuver& m, const Geometry& geometry);

}  // namespace rowpilot::planner
