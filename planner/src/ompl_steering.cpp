#include "ompl_steering.hpp"

#include <ompl/base/ScopedState.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/spaces/DubinsStateSpace.h>
#include <ompl/base/spaces/ReedsSheppStateSpace.h>
#include <ompl/datastructures/NearestNeighbors.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot::planner {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

// OMPL's SO(2) is [-pi, pi); rowpilot's headings are (-pi, pi].
void set(ob::State* s, const Pose2& p) {
  auto* se2 = s->as<ob::SE2StateSpace::StateType>();
  se2->setXY(p.x_m, p.y_m);
  se2->setYaw(p.yaw_rad >= kPi ? p.yaw_rad - 2.0 * kPi : p.yaw_rad);
}

Pose2 get(const ob::State* s) {
  const auto* se2 = s->as<ob::SE2StateSpace::StateType>();
  return {se2->getX(), se2->getY(), wrap_to_pi(se2->getYaw())};
}

// OMPL's Reeds-Shepp lengths are in units of the radius and signed: negative
// is reverse. A LEFT segment of signed length v turns the heading by +v (so
// backwards it turns clockwise): d heading / d s = sign(v) / radius.
void append_rs(Maneuver& m, const ob::ReedsSheppStateSpace::ReedsSheppPath& path, double radius) {
  for (int i = 0; i < 5; ++i) {
    const double v = path.length_[i];
    if (path.type_[i] == ob::ReedsSheppStateSpace::RS_NOP || std::abs(v) < 1e-12) continue;
    Primitive p;
    p.direction = v > 0 ? DrivingDirection::forward : DrivingDirection::reverse;
    p.length_m = std::abs(v) * radius;
    const double sign = v > 0 ? 1.0 : -1.0;
    switch (path.type_[i]) {
      case ob::ReedsSheppStateSpace::RS_LEFT: p.kind = PrimitiveKind::arc, p.curvature_1pm = sign / radius; break;
      case ob::ReedsSheppStateSpace::RS_RIGHT: p.kind = PrimitiveKind::arc, p.curvature_1pm = -sign / radius; break;
      default: p.kind = PrimitiveKind::straight; break;
    }
    m.primitives.push_back(p);
  }
}

// The search's state space: Reeds-Shepp steering at the 4WIS counter-phase
// radius, with a distance that costs each cusp (a stop and re-steer) as the
// metres the robot would drive meanwhile, so nearest neighbours are nearest
// in time, which is what the plan minimises. In metres it is never less than
// the straight-line distance: ExactNearest prunes with that bound.
class FourWisStateSpace final : public ob::ReedsSheppStateSpace {
 public:
  FourWisStateSpace(double radius, double cusp_cost_m) : ReedsSheppStateSpace(radius), cusp_cost_m_(cusp_cost_m) {}
  double distance(const ob::State* a, const ob::State* b) const override {
    const ReedsSheppPath p = reedsShepp(a, b);
    int cusps = 0;
    double prev = 0.0;
    for (double v : p.length_) {
      if (std::abs(v) < 1e-12) continue;
      if (prev * v < 0.0) ++cusps;
      prev = v;
    }
    return rho_ * p.length() + cusps * cusp_cost_m_;
  }

 private:
  double cusp_cost_m_;
};

// Uniform samples in the search box from a generator of this search alone
// (OMPL's own generators draw their seeds from one per process).
class SeededSampler final : public ob::StateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint64_t seed) : StateSampler(space), rng_(seed) {}
  void sampleUniform(ob::State* state) override {
    const ob::RealVectorBounds& b = space_->as<ob::SE2StateSpace>()->getBounds();
    auto* se2 = state->as<ob::SE2StateSpace::StateType>();
    se2->setXY(lerp(b.low[0], b.high[0]), lerp(b.low[1], b.high[1]));
    se2->setYaw(lerp(-kPi, kPi));
  }
  void sampleUniformNear(ob::State* state, const ob::State* near, double distance) override {
    const Pose2 c = get(near);
    auto* se2 = state->as<ob::SE2StateSpace::StateType>();
    se2->setXY(c.x_m + lerp(-distance, distance), c.y_m + lerp(-distance, distance));
    se2->setYaw(wrap_to_pi(c.yaw_rad + lerp(-distance, distance)));
    space_->enforceBounds(state);
  }
  void sampleGaussian(ob::State* state, const ob::State* mean, double std_dev) override { sampleUniformNear(state, mean, std_dev); }

 private:
  // 53 random bits to [lo, hi): the same values on every machine (the
  // standard library's distributions are implementation-defined).
  double lerp(double lo, double hi) {
    const double u = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
    return lo + (hi - lo) * u;
  }
  std::mt19937_64 rng_;
};

// Exact nearest neighbour in the state space's distance, through a 2-d tree
// of the states' positions: since the distance is never below the
// straight-line distance, a branch is skipped when its side of the split
// lies further away than the best found. Ties go to the state added first,
// so results depend on nothing but the order of insertion.
template <typename T>
class ExactNearest final : public ompl::NearestNeighbors<T> {
 public:
  bool reportsSortedResults() const override { return true; }
  void clear() override { nodes_.clear(); }
  void add(const T& data) override {
    const Vec2 p = position(data);
    const int index = static_cast<int>(nodes_.size());
    nodes_.push_back({data, p, -1, -1});
    if (index == 0) return;
    int at = 0, depth = 0;
    while (true) {
      Node& n = nodes_[static_cast<std::size_t>(at)];
      const bool left = (depth % 2 == 0 ? p.x < n.p.x : p.y < n.p.y);
      int& child = left ? n.left : n.right;
      if (child < 0) {
        child = index;
        return;
      }
      at = child;
      ++depth;
    }
  }
  bool remove(const T& data) override {
    std::vector<T> rest;
    bool found = false;
    for (const Node& n : nodes_) {
      if (n.data == data) found = true;
      else rest.push_back(n.data);
    }
    if (!found) return false;
    clear();
    for (const T& d : rest) add(d);
    return true;
  }
  T nearest(const T& q) const override {
    if (nodes_.empty()) throw ompl::Exception("no elements in the nearest-neighbour structure");
    const Vec2 p = position(q);
    double best = INFINITY;
    int best_i = -1;
    struct Visit {
      int node, depth;
      double bound;  // the straight-line distance below which this subtree cannot hold anything
    };
    std::vector<Visit> stack{{0, 0, 0.0}};
    while (!stack.empty()) {
      const Visit v = stack.back();
      stack.pop_back();
      if (v.node < 0 || v.bound > best) continue;
      const Node& n = nodes_[static_cast<std::size_t>(v.node)];
      if ((n.p - p).norm() <= best) {
        const double d = this->distFun_(n.data, q);
        if (d < best || (d == best && v.node < best_i)) best = d, best_i = v.node;
      }
      const double diff = v.depth % 2 == 0 ? p.x - n.p.x : p.y - n.p.y;
      const int near = diff < 0.0 ? n.left : n.right, far = diff < 0.0 ? n.right : n.left;
      stack.push_back({far, v.depth + 1, std::max(v.bound, std::abs(diff))});
      stack.push_back({near, v.depth + 1, v.bound});  // the nearer side first
    }
    return nodes_[static_cast<std::size_t>(best_i)].data;
  }
  void nearestK(const T& q, std::size_t k, std::vector<T>& out) const override {
    out = sorted_by_distance(q);
    if (out.size() > k) out.resize(k);
  }
  void nearestR(const T& q, double radius, std::vector<T>& out) const override {
    out.clear();
    for (const T& d : sorted_by_distance(q)) {
      if (this->distFun_(d, q) <= radius) out.push_back(d);
    }
  }
  std::size_t size() const override { return nodes_.size(); }
  void list(std::vector<T>& out) const override {
    out.clear();
    for (const Node& n : nodes_) out.push_back(n.data);
  }

 private:
  struct Node {
    T data;
    Vec2 p;
    int left, right;
  };
  static Vec2 position(const T& m) {
    const auto* s = m->state->template as<ob::SE2StateSpace::StateType>();
    return {s->getX(), s->getY()};
  }
  std::vector<T> sorted_by_distance(const T& q) const {
    std::vector<std::pair<double, std::size_t>> d;
    for (std::size_t i = 0; i < nodes_.size(); ++i) d.push_back({this->distFun_(nodes_[i].data, q), i});
    std::sort(d.begin(), d.end());
    std::vector<T> out;
    for (const auto& [dist, i] : d) out.push_back(nodes_[i].data);
    return out;
  }
  std::vector<Node> nodes_;
};

}  // namespace

Maneuver dubins_maneuver(const Pose2& from, const Pose2& to, double radius) {
  auto space = std::make_shared<ob::DubinsStateSpace>(radius);
  ob::ScopedState<> a(space), b(space);
  set(a.get(), from);
  set(b.get(), to);
  const ob::DubinsStateSpace::DubinsPath path = space->dubins(a.get(), b.get());
  Maneuver m;
  for (int i = 0; i < 3; ++i) {
    if (path.length_[i] < 1e-12) continue;
    Primitive p;
    p.length_m = path.length_[i] * radius;
    switch (path.type_[i]) {
      case ob::DubinsStateSpace::DUBINS_LEFT: p.kind = PrimitiveKind::arc, p.curvature_1pm = 1.0 / radius; break;
      case ob::DubinsStateSpace::DUBINS_RIGHT: p.kind = PrimitiveKind::arc, p.curvature_1pm = -1.0 / radius; break;
      case ob::DubinsStateSpace::DUBINS_STRAIGHT: p.kind = PrimitiveKind::straight; break;
    }
    m.primitives.push_back(p);
  }
  return m;
}

Maneuver reeds_shepp_maneuver(const Pose2& from, const Pose2& to, double radius) {
  auto space = std::make_shared<ob::ReedsSheppStateSpace>(radius);
  ob::ScopedState<> a(space), b(space);
  set(a.get(), from);
  set(b.get(), to);
  Maneuver m;
  append_rs(m, space->reedsShepp(a.get(), b.get()), radius);
  return m;
}

OmplResult plan_with_ompl(const Pose2& from, const std::vector<Pose2>& all_goals, const MotionModel& model,
                          const FootprintChecker& checker, const OmplSearch& search) {
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  OmplResult result;
  std::vector<std::size_t> goals;  // the free ones
  for (std::size_t g = 0; g < all_goals.size(); ++g) {
    if (checker.free(all_goals[g])) goals.push_back(g);
  }
  if (!checker.free(from) || goals.empty()) {
    result.message = std::string("the footprint is not free at the ") + (checker.free(from) ? "next lane's entry" : "transition's start") +
                     " itself";
    return result;
  }
  const double radius = model.min_turning_radius_m();
  Primitive arc;
  arc.kind = PrimitiveKind::arc;
  arc.curvature_1pm = 1.0 / radius;
  const double arc_speed = model.top_speed(arc);
  const double cusp_cost_m = 2.0 * model.resteer_time_s(WheelAngles{}, model.wheel_angles(arc, {}).value_or(WheelAngles{})) * arc_speed;
  auto space = std::make_shared<FourWisStateSpace>(radius, cusp_cost_m);
  // The sampling box: the grid, or a box around start and goal within it.
  const maps::GridSpec& g = checker.distance_field().spec();
  double lo_x = g.origin_m.x, lo_y = g.origin_m.y;
  double hi_x = lo_x + static_cast<double>(g.width) * g.resolution_m, hi_y = lo_y + static_cast<double>(g.height) * g.resolution_m;
  if (search.box_margin_m > 0.0) {
    double bx0 = from.x_m, by0 = from.y_m, bx1 = from.x_m, by1 = from.y_m;
    for (std::size_t k : goals) {
      bx0 = std::min(bx0, all_goals[k].x_m), by0 = std::min(by0, all_goals[k].y_m);
      bx1 = std::max(bx1, all_goals[k].x_m), by1 = std::max(by1, all_goals[k].y_m);
    }
    lo_x = std::max(lo_x, bx0 - search.box_margin_m);
    lo_y = std::max(lo_y, by0 - search.box_margin_m);
    hi_x = std::min(hi_x, bx1 + search.box_margin_m);
    hi_y = std::min(hi_y, by1 + search.box_margin_m);
  }
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, lo_x);
  bounds.setLow(1, lo_y);
  bounds.setHigh(0, hi_x);
  bounds.setHigh(1, hi_y);
  space->setBounds(bounds);
  const std::uint64_t seed = search.seed;
  space->setStateSamplerAllocator([seed](const ob::StateSpace* s) { return std::make_shared<SeededSampler>(s, seed); });

  og::SimpleSetup ss(space);
  std::size_t checks = 0;
  ss.setStateValidityChecker([&checker, &checks](const ob::State* s) {
    ++checks;
    return checker.free(get(s));
  });
  const ob::SpaceInformationPtr& si = ss.getSpaceInformation();
  si->setMotionValidator(std::make_shared<ob::ReedsSheppMotionValidator>(si));
  // Check motions so that no footprint corner moves more than half a cell
  // between checks: on the tightest arc a corner half a diagonal from the
  // centre moves (1 + reach / radius) times as far as the centre.
  const double corner_factor = 1.0 + checker.half_diagonal_m() / radius;
  si->setStateValidityCheckingResolution(0.5 * g.resolution_m / corner_factor / space->getMaximumExtent());
  ob::ScopedState<> start(space);
  set(start.get(), from);
  ss.addStartState(start);
  auto goal_states = std::make_shared<ob::GoalStates>(si);
  for (std::size_t k : goals) {
    ob::ScopedState<> goal(space);
    set(goal.get(), all_goals[k]);
    goal_states->addState(goal);
  }
  ss.setGoal(goal_states);
  // RRTConnect: bidirectional trees meet through the exact steering function,
  // so a solution is exact, and it finds one fast in narrow headland corridors
  // where a unidirectional or asymptotically optimal planner spends its
  // budget.
  auto planner = std::make_shared<og::RRTConnect>(si);
  ss.setPlanner(planner);
  ss.setup();
  planner->setNearestNeighbors<ExactNearest>();
  const std::size_t budget = search.collision_checks;
  bool timed_out = false;
  const ob::PlannerTerminationCondition ptc([&] {
    if (search.deadline != nullptr && search.deadline->expired()) timed_out = true;
    return timed_out || checks >= budget;
  });
  const ob::PlannerStatus status = ss.solve(ptc);
  result.collision_checks = checks;
  if (timed_out) {
    result.timed_out = true;
    result.message = "the time limit ran out during the search";
    return result;
  }
  if (status != ob::PlannerStatus::EXACT_SOLUTION) {
    result.message = status == ob::PlannerStatus::APPROXIMATE_SOLUTION
                         ? "OMPL found only an approximate solution (rejected) within " + std::to_string(budget) + " collision checks"
                         : "OMPL found no path within " + std::to_string(budget) + " collision checks (" + status.asString() + ")";
    return result;
  }
  // Shortcut greedily: from each kept state, the furthest later state the
  // steering reaches without collision (deterministic, unlike OMPL's
  // randomised simplifier), within a budget as large as the search's.
  const og::PathGeometric& path = ss.getSolutionPath();
  const auto state = [&path](std::size_t i) { return path.getState(static_cast<unsigned>(i)); };
  const std::size_t n = path.getStateCount();
  std::vector<std::size_t> kept{0};
  const std::size_t shortcut_limit = checks + budget;
  while (kept.back() + 1 < n) {
    const std::size_t i = kept.back();
    std::size_t next = i + 1;
    for (std::size_t j = n - 1; j > i + 1 && checks < shortcut_limit; --j) {
      if (si->checkMotion(state(i), state(j))) {
        next = j;
        break;
      }
    }
    kept.push_back(next);
  }
  result.collision_checks = checks;
  for (std::size_t k = 0; k + 1 < kept.size(); ++k) {
    append_rs(result.maneuver, space->reedsShepp(state(kept[k]), state(kept[k + 1])), radius);
  }
  // Which goal the path ends at.
  const Pose2 reached = get(state(n - 1));
  double nearest = INFINITY;
  for (std::size_t k : goals) {
    const double d = std::hypot(reached.x_m - all_goals[k].x_m, reached.y_m - all_goals[k].y_m) +
                     std::abs(angle_diff(reached.yaw_rad, all_goals[k].yaw_rad));
    if (d < nearest) nearest = d, result.goal = k;
  }
  result.exact = true;
  return result;
}

}  // namespace rowpilot::planner
