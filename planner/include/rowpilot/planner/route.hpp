#pragma once
// The route: which lane after which, and in which direction. Lanes are
// grouped in blocks (the rows' `block`; one block when the field names none),
// blocks are visited nearest first, and inside a block the lanes follow a
// pattern:
//   snake    boustrophedon: neighbour after neighbour, alternating direction
//   skip:K   K lanes skipped on the way out, filled in on the way back, so
//            every turn spans K+1 lanes (for vehicles that cannot turn tighter)
//   optimal  the order and directions of least total transition time: exact
//            (Held-Karp over lanes x directions) up to 12 lanes, otherwise the
//            best pattern improved by 2-opt with directions re-chosen by
//            dynamic programming along the order.

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rowpilot/maps/field.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/planner/transition.hpp"

namespace rowpilot::planner {

enum class PatternKind { snake, skip, optimal };
struct Pattern {
  PatternKind kind = PatternKind::snake;
  int skip = 1;  // for skip
};
// "snake", "skip:K" (K >= 1), "optimal"
[[nodiscard]] std::optional<Pattern> parse_pattern(std::string_view text) noexcept;
// The pattern `text` names; else bad input "<what>: 'text' is not snake, skip:K (K >= 1) or optimal".
[[nodiscard]] Pattern pattern_named(std::string_view text, std::string_view what);
[[nodiscard]] std::string to_string(const Pattern& p);

// A lane driven from its centre line's first point to its last (along), or
// back. A lane that ends blocked (an obstacle, no-go zone, hole or the
// boundary ahead: maps::LaneEnd::blocked) at one end is driven out and back:
// entered at its open end, driven to the blocked end, and left in reverse
// along the same line, where it was entered.
struct LaneVisit {
  std::size_t lane = 0;  // index into FieldLayout::lanes
  bool along = true;
  bool out_and_back = false;
};

// The ways a lane may be visited: both directions for a lane open at both
// ends (or blocked at both), the one into its blocked end otherwise.
[[nodiscard]] std::vector<LaneVisit> visit_options(const maps::FieldLayout& layout, std::size_t lane);

struct LaneEnds {
  Pose2 entry;  // point and heading of travel where the lane is entered
  Pose2 exit;   // and left (for an out-and-back visit: the entry point, heading out)
};
[[nodiscard]] LaneEnds lane_ends(const maps::Lane& lane, bool along);
[[nodiscard]] LaneEnds lane_ends(const maps::Lane& lane, const LaneVisit& visit);

// Regions of lanes: the blocks of the rows (the rows' `block`, in first-seen
// order; one block when the field names none), each split by boustrophedon
// cell decomposition: sweeping across the block slot by slot
// (maps::Lane::slot), a region goes on while each lane piece overlaps
// exactly one piece of the slot before and that piece only it; where an
// obstacle, hole or no-go zone splits a lane (or a lane ends), regions split
// and merge, as Fields2Cover's cells do around obstacles. Lanes of a region
// are sorted across it.
struct Region {
  std::string block;
  std::vector<std::size_t> lanes;
};
[[nodiscard]] std::vector<Region> lane_regions(const maps::Field& field, const maps::FieldLayout& layout);

// Orders every lane once, starting near `start`: regions nearest first, the
// pattern inside each. `cost` is the estimated transition time from one
// lane's exit to another's entry.
using TransitionCost = std::function<double(const Pose2& exit, const Pose2& entry)>;
[[nodiscard]] std::vector<LaneVisit> order_lanes(const maps::FieldLayout& layout, const std::vector<Region>& regions, const Pose2& start,
                                                 const Pattern& pattern, const TransitionCost& cost);

}  // namespace rowpilot::planner
