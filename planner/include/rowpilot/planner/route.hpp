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
[[nodiscard]] std::string to_string(const Pattern& p);

// A lane driven from its centre line's first point to its last (along), or back.
struct LaneVisit {
  std::size_t lane = 0;  // index into FieldLayout::lanes
  bool along = true;
};

struct LaneEnds {
  Pose2 entry;  // point and heading of travel where the lane is entered
  Pose2 exit;   // and left
};
[[nodiscard]] LaneEnds lane_ends(const maps::Lane& lane, bool along);

// Blocks of lanes: the block of the rows beside each lane, in first-seen order.
[[nodiscard]] std::vector<std::vector<std::size_t>> lane_blocks(const maps::Field& field, const maps::FieldLayout& layout);

// Orders every lane once, starting near `start`. `cost` is the estimated
// transition time from one lane's exit to another's entry.
using TransitionCost = std::function<double(const Pose2& exit, const Pose2& entry)>;
[[nodiscard]] std::vector<LaneVisit> order_lanes(const maps::FieldLayout& layout, const std::vector<std::vector<std::size_t>>& blocks,
                                                 const Pose2& start, const Pattern& pattern, const TransitionCost& cost);

}  // namespace rowpilot::planner
