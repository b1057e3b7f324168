#include "rowpilot/planner/route.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>

#include "rowpilot/core/angles.hpp"

namespace rowpilot::planner {

std::optional<Pattern> parse_pattern(std::string_view t) noexcept {
  if (t == "snake") return Pattern{PatternKind::snake, 0};
  if (t == "optimal") return Pattern{PatternKind::optimal, 0};
  if (t.starts_with("skip:")) {
    int k = 0;
    const auto digits = t.substr(5);
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), k);
    if (ec == std::errc() && end == digits.data() + digits.size() && k >= 1 && k <= 50) return Pattern{PatternKind::skip, k};
  }
  return std::nullopt;
}

std::string to_string(const Pattern& p) {
  switch (p.kind) {
    case PatternKind::snake: return "snake";
    case PatternKind::skip: return "skip:" + std::to_string(p.skip);
    case PatternKind::optimal: return "optimal";
  }
  return "?";
}

LaneEnds lane_ends(const maps::Lane& lane, bool along) {
  const maps::Polyline& c = lane.centre;
  const std::size_t n = c.size();
  const Vec2 first = maps::to_vec(c.front()), last = maps::to_vec(c.back());
  const Vec2 t0 = maps::vertex_tangent(c, 0), t1 = maps::vertex_tangent(c, n - 1);
  const double h0 = direction_of(t0.y, t0.x), h1 = direction_of(t1.y, t1.x);
  if (along) return {{first.x, first.y, h0}, {last.x, last.y, h1}};
  return {{last.x, last.y, wrap_to_pi(h1 + kPi)}, {first.x, first.y, wrap_to_pi(h0 + kPi)}};
}

std::vector<std::vector<std::size_t>> lane_blocks(const maps::Field& field, const maps::FieldLayout& layout) {
  std::map<std::string, std::string> block_of_row;
  for (const maps::Row& r : field.rows) block_of_row[r.id] = r.block;
  std::vector<std::string> names;
  std::vector<std::vector<std::size_t>> blocks;
  for (std::size_t i = 0; i < layout.lanes.size(); ++i) {
    const maps::Lane& l = layout.lanes[i];
    std::string b = block_of_row[l.left_row];
    if (b.empty()) b = block_of_row[l.right_row];
    const auto at = std::find(names.begin(), names.end(), b);
    if (at == names.end()) {
      names.push_back(b);
      blocks.push_back({i});
    } else {
      blocks[static_cast<std::size_t>(at - names.begin())].push_back(i);
    }
  }
  return blocks;
}

namespace {

double distance(const Pose2& a, const Pose2& b) { return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m); }

// Lanes of a block sorted across the block (by offset along the normal of the mean direction).
std::vector<std::size_t> sorted_across(const maps::FieldLayout& layout, std::vector<std::size_t> lanes) {
  double sx = 0, sy = 0;
  for (std::size_t i : lanes) {
    const Pose2 e = lane_ends(layout.lanes[i], true).entry;
    // Mean of doubled angles: directions are lines, not vectors.
    sx += std::cos(2 * e.yaw_rad), sy += std::sin(2 * e.yaw_rad);
  }
  const double h = 0.5 * std::atan2(sy, sx);
  const Vec2 normal{-std::sin(h), std::cos(h)};
  const auto offset = [&](std::size_t i) {
    const maps::Polyline& c = layout.lanes[i].centre;
    const Vec2 mid = (maps::to_vec(c.front()) + maps::to_vec(c.back())) * 0.5;
    return mid.dot(normal);
  };
  std::sort(lanes.begin(), lanes.end(), [&](std::size_t a, std::size_t b) { return offset(a) < offset(b); });
  return lanes;
}

// Pattern orders over positions 0..n-1 across the block.
std::vector<std::size_t> skip_positions(std::size_t n, int k) {
  std::vector<std::size_t> out;
  const std::size_t step = static_cast<std::size_t>(k) + 1;
  for (std::size_t r = 0; r < step && r < n; ++r) {
    std::vector<std::size_t> sweep;
    for (std::size_t i = r; i < n; i += step) sweep.push_back(i);
    if (r % 2 == 1) std::reverse(sweep.begin(), sweep.end());
    out.insert(out.end(), sweep.begin(), sweep.end());
  }
  return out;
}

struct Evaluator {
  const maps::FieldLayout& layout;
  const TransitionCost& cost;
  std::map<std::tuple<std::size_t, bool, std::size_t, bool>, double> memo;

  double between(std::size_t a, bool a_along, std::size_t b, bool b_along) {
    const auto key = std::make_tuple(a, a_along, b, b_along);
    if (const auto it = memo.find(key); it != memo.end()) return it->second;
    const double c = cost(lane_ends(layout.lanes[a], a_along).exit, lane_ends(layout.lanes[b], b_along).entry);
    memo.emplace(key, c);
    return c;
  }
  // Directions that minimise the total for a fixed order (DP over two states per lane),
  // the first lane entered from `start` (by straight-line distance).
  double best_directions(const std::vector<std::size_t>& order, const Pose2& start, std::vector<bool>& along) {
    const std::size_t n = order.size();
    std::vector<std::array<double, 2>> best(n);
    std::vector<std::array<int, 2>> from(n);
    for (int d = 0; d < 2; ++d) best[0][static_cast<std::size_t>(d)] = distance(start, lane_ends(layout.lanes[order[0]], d == 1).entry);
    for (std::size_t i = 1; i < n; ++i) {
      for (int d = 0; d < 2; ++d) {
        best[i][static_cast<std::size_t>(d)] = std::numeric_limits<double>::infinity();
        for (int p = 0; p < 2; ++p) {
          const double c = best[i - 1][static_cast<std::size_t>(p)] + between(order[i - 1], p == 1, order[i], d == 1);
          if (c < best[i][static_cast<std::size_t>(d)]) {
            best[i][static_cast<std::size_t>(d)] = c;
            from[i][static_cast<std::size_t>(d)] = p;
          }
        }
      }
    }
    int d = best[n - 1][0] <= best[n - 1][1] ? 0 : 1;
    const double total = best[n - 1][static_cast<std::size_t>(d)];
    along.assign(n, false);
    for (std::size_t i = n; i-- > 0;) {
      along[i] = d == 1;
      if (i > 0) d = from[i][static_cast<std::size_t>(d)];
    }
    return total;
  }
};

// Exact: Held-Karp over (set of lanes visited, last lane, its direction).
std::vector<LaneVisit> held_karp(const std::vector<std::size_t>& lanes, const Pose2& start, Evaluator& ev) {
  const std::size_t n = lanes.size();
  const std::size_t states = (std::size_t{1} << n) * n * 2;
  std::vector<double> best(states, std::numeric_limits<double>::infinity());
  std::vector<std::uint32_t> parent(states, 0);
  const auto at = [n](std::size_t mask, std::size_t last, int dir) { return (mask * n + last) * 2 + static_cast<std::size_t>(dir); };
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < 2; ++d) best[at(std::size_t{1} << i, i, d)] = distance(start, lane_ends(ev.layout.lanes[lanes[i]], d == 1).entry);
  }
  for (std::size_t mask = 1; mask < (std::size_t{1} << n); ++mask) {
    for (std::size_t last = 0; last < n; ++last) {
      if ((mask & (std::size_t{1} << last)) == 0) continue;
      for (int d = 0; d < 2; ++d) {
        const double here = best[at(mask, last, d)];
        if (!std::isfinite(here)) continue;
        for (std::size_t next = 0; next < n; ++next) {
          if ((mask & (std::size_t{1} << next)) != 0) continue;
          for (int e = 0; e < 2; ++e) {
            const std::size_t m2 = mask | (std::size_t{1} << next);
            const double c = here + ev.between(lanes[last], d == 1, lanes[next], e == 1);
            if (c < best[at(m2, next, e)]) {
              best[at(m2, next, e)] = c;
              parent[at(m2, next, e)] = static_cast<std::uint32_t>(at(mask, last, d));
            }
          }
        }
      }
    }
  }
  const std::size_t full = (std::size_t{1} << n) - 1;
  std::size_t s = at(full, 0, 0);
  for (std::size_t last = 0; last < n; ++last) {
    for (int d = 0; d < 2; ++d) {
      if (best[at(full, last, d)] < best[s]) s = at(full, last, d);
    }
  }
  std::vector<LaneVisit> out;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t dir = s % 2, last = (s / 2) % n, mask = s / 2 / n;
    out.push_back({lanes[last], dir == 1});
    if (mask == (std::size_t{1} << last)) break;
    s = parent[s];
  }
  std::reverse(out.begin(), out.end());
  return out;
}

std::vector<LaneVisit> with_directions(const std::vector<std::size_t>& order, const Pose2& start, Evaluator& ev, double* total) {
  std::vector<bool> along;
  const double t = ev.best_directions(order, start, along);
  if (total != nullptr) *total = t;
  std::vector<LaneVisit> out;
  for (std::size_t i = 0; i < order.size(); ++i) out.push_back({order[i], along[i]});
  return out;
}

std::vector<std::size_t> pattern_order(std::vector<std::size_t> across, const Pattern& p, const Pose2& start,
                                       const maps::FieldLayout& layout) {
  // Start from the side of the block nearer the robot.
  const auto near = [&](std::size_t lane) {
    return std::min(distance(start, lane_ends(layout.lanes[lane], true).entry), distance(start, lane_ends(layout.lanes[lane], false).entry));
  };
  if (across.size() > 1 && near(across.back()) < near(across.front())) std::reverse(across.begin(), across.end());
  if (p.kind != PatternKind::skip) return across;
  std::vector<std::size_t> order;
  for (std::size_t i : skip_positions(across.size(), p.skip)) order.push_back(across[i]);
  return order;
}

std::vector<LaneVisit> order_block(const maps::FieldLayout& layout, const std::vector<std::size_t>& lanes, const Pose2& start,
                                   const Pattern& pattern, Evaluator& ev) {
  const std::vector<std::size_t> across = sorted_across(layout, lanes);
  if (pattern.kind != PatternKind::optimal) {
    const std::vector<std::size_t> order = pattern_order(across, pattern, start, layout);
    if (pattern.kind == PatternKind::snake) {
      // Alternate directions, the first lane entered at its end nearer the robot.
      const bool first_along = distance(start, lane_ends(layout.lanes[order[0]], true).entry) <=
                               distance(start, lane_ends(layout.lanes[order[0]], false).entry);
      std::vector<LaneVisit> out;
      for (std::size_t i = 0; i < order.size(); ++i) out.push_back({order[i], (i % 2 == 0) == first_along});
      return out;
    }
    return with_directions(order, start, ev, nullptr);
  }
  if (across.size() <= 12) return held_karp(across, start, ev);
  // Best of the patterns, then 2-opt: reverse a stretch of the order when that
  // lowers the total (directions re-chosen for each try). Moves are tried only
  // within a window of neighbours across the block: far swaps never pay.
  std::vector<std::size_t> best_order;
  double best_total = std::numeric_limits<double>::infinity();
  for (const Pattern p : {Pattern{PatternKind::snake, 0}, Pattern{PatternKind::skip, 1}, Pattern{PatternKind::skip, 2}}) {
    const std::vector<std::size_t> order = pattern_order(across, p, start, layout);
    double total = 0;
    (void)with_directions(order, start, ev, &total);
    if (total < best_total) best_total = total, best_order = order;
  }
  const std::size_t n = best_order.size(), window = 8;
  for (int pass = 0; pass < 3; ++pass) {
    bool improved = false;
    for (std::size_t i = 0; i + 1 < n; ++i) {
      for (std::size_t j = i + 1; j < std::min(n, i + window); ++j) {
        std::vector<std::size_t> tried = best_order;
        std::reverse(tried.begin() + static_cast<std::ptrdiff_t>(i), tried.begin() + static_cast<std::ptrdiff_t>(j) + 1);
        double total = 0;
        (void)with_directions(tried, start, ev, &total);
        if (total < best_total - 1e-9) best_total = total, best_order = std::move(tried), improved = true;
      }
    }
    if (!improved) break;
  }
  return with_directions(best_order, start, ev, nullptr);
}

}  // namespace

std::vector<LaneVisit> order_lanes(const maps::FieldLayout& layout, const std::vector<std::vector<std::size_t>>& blocks,
                                   const Pose2& start, const Pattern& pattern, const TransitionCost& cost) {
  Evaluator ev{layout, cost, {}};
  std::vector<bool> done(blocks.size(), false);
  std::vector<LaneVisit> route;
  Pose2 at = start;
  for (std::size_t visited = 0; visited < blocks.size(); ++visited) {
    // The nearest block next, by its nearest lane end.
    std::size_t next = 0;
    double nearest = std::numeric_limits<double>::infinity();
    for (std::size_t b = 0; b < blocks.size(); ++b) {
      if (done[b]) continue;
      for (std::size_t lane : blocks[b]) {
        for (const bool along : {true, false}) {
          const double d = distance(at, lane_ends(layout.lanes[lane], along).entry);
          if (d < nearest) nearest = d, next = b;
        }
      }
    }
    done[next] = true;
    const std::vector<LaneVisit> part = order_block(layout, blocks[next], at, pattern, ev);
    route.insert(route.end(), part.begin(), part.end());
    at = lane_ends(layout.lanes[part.back().lane], part.back().along).exit;
  }
  return route;
}

}  // namespace rowpilot::planner
