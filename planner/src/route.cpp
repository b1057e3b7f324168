#include "rowpilot/planner/route.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <tuple>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"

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

Pattern pattern_named(std::string_view text, std::string_view what) {
  if (const auto p = parse_pattern(text)) return *p;
  throw_not_one_of(what, text, {"snake", "skip:K (K >= 1)", "optimal"});
}

std::string to_string(const Pattern& p) {
  switch (p.kind) {
    case PatternKind::snake:
      return "snake";
    case PatternKind::skip:
      return "skip:" + std::to_string(p.skip);
    case PatternKind::optimal:
      return "optimal";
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

LaneEnds lane_ends(const maps::Lane& lane, const LaneVisit& visit) {
  LaneEnds e = lane_ends(lane, visit.along);
  if (visit.out_and_back) e.exit = {e.entry.x_m, e.entry.y_m, wrap_to_pi(e.entry.yaw_rad + kPi)};
  return e;
}

std::vector<LaneVisit> visit_options(const maps::FieldLayout& layout, std::size_t lane) {
  const maps::Lane& l = layout.lanes[lane];
  const bool start_blocked = l.start == maps::LaneEnd::blocked, end_blocked = l.end == maps::LaneEnd::blocked;
  if (start_blocked == end_blocked) return {{lane, true, false}, {lane, false, false}};
  // Into the blocked end and back out.
  return {{lane, end_blocked, true}};
}

namespace {

double distance(const Pose2& a, const Pose2& b) { return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m); }

// Lanes grouped by the rows' block, in first-seen order, then by family.
std::vector<std::pair<std::string, std::vector<std::size_t>>> blocks_of(const maps::Field& field, const maps::FieldLayout& layout) {
  std::map<std::string, std::string> block_of_row;
  for (const maps::Row& r : field.rows) block_of_row[r.id] = r.block;
  std::vector<std::pair<std::string, int>> keys;
  std::vector<std::pair<std::string, std::vector<std::size_t>>> blocks;
  for (std::size_t i = 0; i < layout.lanes.size(); ++i) {
    const maps::Lane& l = layout.lanes[i];
    std::string b = block_of_row[l.left_row];
    if (b.empty()) b = block_of_row[l.right_row];
    const std::pair<std::string, int> key{b, l.family};
    const auto at = std::find(keys.begin(), keys.end(), key);
    if (at == keys.end()) {
      keys.push_back(key);
      blocks.push_back({b, {i}});
    } else {
      blocks[static_cast<std::size_t>(at - keys.begin())].second.push_back(i);
    }
  }
  return blocks;
}

bool overlap_along(const maps::Lane& a, const maps::Lane& b) {
  const double a_lo = std::min(a.station_start_m, a.station_end_m), a_hi = std::max(a.station_start_m, a.station_end_m);
  const double b_lo = std::min(b.station_start_m, b.station_end_m), b_hi = std::max(b.station_start_m, b.station_end_m);
  return std::min(a_hi, b_hi) - std::max(a_lo, b_lo) > 0.0;
}

}  // namespace

std::vector<Region> lane_regions(const maps::Field& field, const maps::FieldLayout& layout) {
  std::vector<Region> regions;
  for (const auto& [block, lanes] : blocks_of(field, layout)) {
    // Columns: the pieces of each slot, in slot order (lanes are sorted by slot, then along).
    std::map<std::size_t, std::vector<std::size_t>> columns;
    for (std::size_t i : lanes) columns[layout.lanes[i].slot].push_back(i);
    std::map<std::size_t, std::size_t> region_of;  // lane -> index into regions
    const std::vector<std::size_t>* previous = nullptr;
    std::size_t previous_slot = 0;
    for (const auto& [slot, pieces] : columns) {
      const bool adjacent = previous != nullptr && slot == previous_slot + 1;
      for (std::size_t p : pieces) {
        std::optional<std::size_t> continues;
        if (adjacent) {
          std::vector<std::size_t> back;
          for (std::size_t q : *previous) {
            if (overlap_along(layout.lanes[p], layout.lanes[q])) back.push_back(q);
          }
          if (back.size() == 1) {
            std::size_t forward = 0;
            for (std::size_t p2 : pieces) forward += overlap_along(layout.lanes[p2], layout.lanes[back.front()]);
            if (forward == 1) continues = region_of.at(back.front());
          }
        }
        if (!continues) {
          continues = regions.size();
          regions.push_back({block, {}});
        }
        regions[*continues].lanes.push_back(p);
        region_of[p] = *continues;
      }
      previous = &pieces;
      previous_slot = slot;
    }
  }
  return regions;
}

namespace {

// Pattern orders over positions 0..n-1 across the region.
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
  std::map<std::size_t, std::vector<LaneVisit>> options_memo;

  const std::vector<LaneVisit>& options(std::size_t lane) {
    auto it = options_memo.find(lane);
    if (it == options_memo.end()) it = options_memo.emplace(lane, visit_options(layout, lane)).first;
    return it->second;
  }
  // The visit of `lane` in direction `along`, when it may be driven so.
  std::optional<LaneVisit> visit(std::size_t lane, bool along) {
    for (const LaneVisit& v : options(lane)) {
      if (v.along == along) return v;
    }
    return std::nullopt;
  }
  double between(const LaneVisit& a, const LaneVisit& b) {
    const auto key = std::make_tuple(a.lane, a.along, b.lane, b.along);
    if (const auto it = memo.find(key); it != memo.end()) return it->second;
    const double c = cost(lane_ends(layout.lanes[a.lane], a).exit, lane_ends(layout.lanes[b.lane], b).entry);
    memo.emplace(key, c);
    return c;
  }
  double from_start(const Pose2& start, const LaneVisit& v) { return distance(start, lane_ends(layout.lanes[v.lane], v).entry); }

  // Directions that minimise the total for a fixed order (DP over two states
  // per lane; a direction a lane cannot be driven in costs infinity), the
  // first lane entered from `start` (by straight-line distance).
  double best_directions(const std::vector<std::size_t>& order, const Pose2& start, std::vector<LaneVisit>& out) {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    const std::size_t n = order.size();
    std::vector<std::array<double, 2>> best(n, {kInf, kInf});
    std::vector<std::array<int, 2>> from(n, {0, 0});
    for (int d = 0; d < 2; ++d) {
      if (const auto v = visit(order[0], d == 1)) best[0][static_cast<std::size_t>(d)] = from_start(start, *v);
    }
    for (std::size_t i = 1; i < n; ++i) {
      for (int d = 0; d < 2; ++d) {
        const auto v = visit(order[i], d == 1);
        if (!v) continue;
        for (int p = 0; p < 2; ++p) {
          const auto u = visit(order[i - 1], p == 1);
          if (!u || !std::isfinite(best[i - 1][static_cast<std::size_t>(p)])) continue;
          const double c = best[i - 1][static_cast<std::size_t>(p)] + between(*u, *v);
          if (c < best[i][static_cast<std::size_t>(d)]) {
            best[i][static_cast<std::size_t>(d)] = c;
            from[i][static_cast<std::size_t>(d)] = p;
          }
        }
      }
    }
    int d = best[n - 1][0] <= best[n - 1][1] ? 0 : 1;
    const double total = best[n - 1][static_cast<std::size_t>(d)];
    out.assign(n, {});
    for (std::size_t i = n; i-- > 0;) {
      out[i] = *visit(order[i], d == 1);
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
    for (int d = 0; d < 2; ++d) {
      if (const auto v = ev.visit(lanes[i], d == 1)) best[at(std::size_t{1} << i, i, d)] = ev.from_start(start, *v);
    }
  }
  for (std::size_t mask = 1; mask < (std::size_t{1} << n); ++mask) {
    for (std::size_t last = 0; last < n; ++last) {
      if ((mask & (std::size_t{1} << last)) == 0) continue;
      for (int d = 0; d < 2; ++d) {
        const double here = best[at(mask, last, d)];
        if (!std::isfinite(here)) continue;
        const LaneVisit from = *ev.visit(lanes[last], d == 1);
        for (std::size_t next = 0; next < n; ++next) {
          if ((mask & (std::size_t{1} << next)) != 0) continue;
          for (int e = 0; e < 2; ++e) {
            const auto to = ev.visit(lanes[next], e == 1);
            if (!to) continue;
            const std::size_t m2 = mask | (std::size_t{1} << next);
            const double c = here + ev.between(from, *to);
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
    out.push_back(*ev.visit(lanes[last], dir == 1));
    if (mask == (std::size_t{1} << last)) break;
    s = parent[s];
  }
  std::reverse(out.begin(), out.end());
  return out;
}

// The nearest entry of a lane to `p` (straight-line).
double nearest_entry(Evaluator& ev, std::size_t lane, const Pose2& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const LaneVisit& v : ev.options(lane)) best = std::min(best, ev.from_start(p, v));
  return best;
}

std::vector<std::size_t> pattern_order(std::vector<std::size_t> across, const Pattern& p, const Pose2& start, Evaluator& ev) {
  // Start from the side of the region nearer the robot.
  if (across.size() > 1 && nearest_entry(ev, across.back(), start) < nearest_entry(ev, across.front(), start)) {
    std::reverse(across.begin(), across.end());
  }
  if (p.kind != PatternKind::skip) return across;
  std::vector<std::size_t> order;
  for (std::size_t i : skip_positions(across.size(), p.skip)) order.push_back(across[i]);
  return order;
}

std::vector<LaneVisit> order_region(const std::vector<std::size_t>& across, const Pose2& start, const Pattern& pattern, Evaluator& ev) {
  if (pattern.kind == PatternKind::snake) {
    // Neighbour after neighbour, each entered at its end nearer where the
    // robot is (so directions alternate, except around out-and-back lanes).
    std::vector<LaneVisit> out;
    Pose2 at = start;
    for (std::size_t lane : pattern_order(across, pattern, start, ev)) {
      const std::vector<LaneVisit>& options = ev.options(lane);
      const LaneVisit* best = &options.front();
      for (const LaneVisit& v : options) {
        if (ev.from_start(at, v) < ev.from_start(at, *best) - 1e-9) best = &v;
      }
      out.push_back(*best);
      at = lane_ends(ev.layout.lanes[lane], *best).exit;
    }
    return out;
  }
  std::vector<LaneVisit> out;
  if (pattern.kind == PatternKind::skip) {
    (void)ev.best_directions(pattern_order(across, pattern, start, ev), start, out);
    return out;
  }
  if (across.size() <= 12) return held_karp(across, start, ev);
  // Best of the patterns, then 2-opt: reverse a stretch of the order when that
  // lowers the total (directions re-chosen for each try). Moves are tried only
  // within a window of neighbours across the region: far swaps never pay.
  std::vector<std::size_t> best_order;
  double best_total = std::numeric_limits<double>::infinity();
  for (const Pattern p : {Pattern{PatternKind::snake, 0}, Pattern{PatternKind::skip, 1}, Pattern{PatternKind::skip, 2}}) {
    const std::vector<std::size_t> order = pattern_order(across, p, start, ev);
    const double total = ev.best_directions(order, start, out);
    if (total < best_total) best_total = total, best_order = order;
  }
  const std::size_t n = best_order.size(), window = 8;
  for (int pass = 0; pass < 3; ++pass) {
    bool improved = false;
    for (std::size_t i = 0; i + 1 < n; ++i) {
      for (std::size_t j = i + 1; j < std::min(n, i + window); ++j) {
        std::vector<std::size_t> tried = best_order;
        std::reverse(tried.begin() + static_cast<std::ptrdiff_t>(i), tried.begin() + static_cast<std::ptrdiff_t>(j) + 1);
        const double total = ev.best_directions(tried, start, out);
        if (total < best_total - 1e-9) best_total = total, best_order = std::move(tried), improved = true;
      }
    }
    if (!improved) break;
  }
  (void)ev.best_directions(best_order, start, out);
  return out;
}

}  // namespace

std::vector<LaneVisit> order_lanes(const maps::FieldLayout& layout, const std::vector<Region>& regions, const Pose2& start,
                                   const Pattern& pattern, const TransitionCost& cost) {
  Evaluator ev{layout, cost, {}, {}};
  std::vector<bool> done(regions.size(), false);
  std::vector<LaneVisit> route;
  Pose2 at = start;
  for (std::size_t visited = 0; visited < regions.size(); ++visited) {
    // The nearest region next, by its nearest lane entry.
    std::size_t next = 0;
    double nearest = std::numeric_limits<double>::infinity();
    for (std::size_t r = 0; r < regions.size(); ++r) {
      if (done[r]) continue;
      for (std::size_t lane : regions[r].lanes) {
        const double d = nearest_entry(ev, lane, at);
        if (d < nearest) nearest = d, next = r;
      }
    }
    done[next] = true;
    if (regions[next].lanes.empty()) continue;
    const std::vector<LaneVisit> part = order_region(regions[next].lanes, at, pattern, ev);
    route.insert(route.end(), part.begin(), part.end());
    at = lane_ends(layout.lanes[part.back().lane], part.back()).exit;
  }
  return route;
}

}  // namespace rowpilot::planner
