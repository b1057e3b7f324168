#include "ompl_steering.hpp"

#include <ompl/base/DiscreteMotionValidator.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/spaces/DubinsStateSpace.h>
#include <ompl/base/spaces/ReedsSheppStateSpace.h>
#include <ompl/datastructures/NearestNeighbors.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <queue>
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
      case ob::ReedsSheppStateSpace::RS_LEFT:
        p.kind = PrimitiveKind::arc, p.curvature_1pm = sign / radius;
        break;
      case ob::ReedsSheppStateSpace::RS_RIGHT:
        p.kind = PrimitiveKind::arc, p.curvature_1pm = -sign / radius;
        break;
      default:
        p.kind = PrimitiveKind::straight;
        break;
    }
    m.primitives.push_back(p);
  }
}

// Dubins lengths are in units of the radius, all forwards.
void append_dubins(Maneuver& m, const ob::DubinsStateSpace::DubinsPath& path, double radius) {
  for (int i = 0; i < 3; ++i) {
    if (path.length_[i] < 1e-12) continue;
    Primitive p;
    p.length_m = path.length_[i] * radius;
    switch (path.type_[i]) {
      case ob::DubinsStateSpace::DUBINS_LEFT:
        p.kind = PrimitiveKind::arc, p.curvature_1pm = 1.0 / radius;
        break;
      case ob::DubinsStateSpace::DUBINS_RIGHT:
        p.kind = PrimitiveKind::arc, p.curvature_1pm = -1.0 / radius;
        break;
      case ob::DubinsStateSpace::DUBINS_STRAIGHT:
        p.kind = PrimitiveKind::straight;
        break;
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

// Dubins curves as OMPL's DubinsStateSpace draws them, with the shortest
// word computed here: Debian's OMPL 1.5.2 asserts on some legitimate pairs
// (a nearly straight word over a long distance, where its angle snapping
// leaves an error above its assertion's 2e-6), aborting the process. The six
// words are the textbook ones (Shkel and Lumelsky), without the assertions.
class RobustDubinsSpace final : public ob::DubinsStateSpace {
 public:
  explicit RobustDubinsSpace(double radius) : DubinsStateSpace(radius, false) {}

  [[nodiscard]] DubinsPath path(const ob::State* from, const ob::State* to) const {
    const auto* a = from->as<StateType>();
    const auto* b = to->as<StateType>();
    const double dx = b->getX() - a->getX(), dy = b->getY() - a->getY();
    const double d = std::sqrt(dx * dx + dy * dy) / rho_, th = std::atan2(dy, dx);
    return shortest(d, mod2pi(a->getYaw() - th), mod2pi(b->getYaw() - th));
  }
  double distance(const ob::State* a, const ob::State* b) const override { return rho_ * path(a, b).length(); }
  void interpolate(const ob::State* from, const ob::State* to, double t, ob::State* state) const override {
    if (t >= 1.0) {
      if (to != state) copyState(state, to);
      return;
    }
    if (t <= 0.0) {
      if (from != state) copyState(state, from);
      return;
    }
    DubinsStateSpace::interpolate(from, path(from, to), t, state);
  }

 private:
  // An angle in [0, 2 pi), values within 1e-9 of a whole turn taken as 0
  // (else a word would add a full circle for a rounding error).
  static double mod2pi(double x) {
    constexpr double two_pi = 2.0 * kPi;
    double m = x - two_pi * std::floor(x / two_pi);
    if (m > two_pi - 1e-9 || m < 1e-9) m = 0.0;
    return m;
  }
  static DubinsPath shortest(double d, double alpha, double beta) {
    if (d < 1e-9 && std::abs(alpha - beta) < 1e-9) return {dubinsPathType[0], 0.0, d, 0.0};
    const double ca = std::cos(alpha), sa = std::sin(alpha), cb = std::cos(beta), sb = std::sin(beta);
    const double c = ca * cb + sa * sb;
    DubinsPath best;
    const auto take = [&best](int type, double t, double p, double q) {
      const DubinsPath w(dubinsPathType[type], t, p, q);
      if (w.length() < best.length()) best = w;
    };
    if (const double tmp = 2.0 + d * d - 2.0 * (c - d * (sa - sb)); tmp >= 0.0) {  // LSL
      const double theta = std::atan2(cb - ca, d + sa - sb);
      take(0, mod2pi(theta - alpha), std::sqrt(tmp), mod2pi(beta - theta));
    }
    if (const double tmp = 2.0 + d * d - 2.0 * (c - d * (sb - sa)); tmp >= 0.0) {  // RSR
      const double theta = std::atan2(ca - cb, d - sa + sb);
      take(1, mod2pi(alpha - theta), std::sqrt(tmp), mod2pi(theta - beta));
    }
    if (const double tmp = d * d - 2.0 + 2.0 * (c - d * (sa + sb)); tmp >= 0.0) {  // RSL
      const double p = std::sqrt(tmp);
      const double theta = std::atan2(ca + cb, d - sa - sb) - std::atan2(2.0, p);
      take(2, mod2pi(alpha - theta), p, mod2pi(beta - theta));
    }
    if (const double tmp = -2.0 + d * d + 2.0 * (c + d * (sa + sb)); tmp >= 0.0) {  // LSR
      const double p = std::sqrt(tmp);
      const double theta = std::atan2(-ca - cb, d + sa + sb) - std::atan2(-2.0, p);
      take(3, mod2pi(theta - alpha), p, mod2pi(theta - beta));
    }
    if (const double tmp = 0.125 * (6.0 - d * d + 2.0 * (c + d * (sa - sb))); std::abs(tmp) < 1.0) {  // RLR
      const double p = 2.0 * kPi - std::acos(tmp);
      const double theta = std::atan2(ca - cb, d - sa + sb);
      const double t = mod2pi(alpha - theta + 0.5 * p);
      take(4, t, p, mod2pi(alpha - beta - t + p));
    }
    if (const double tmp = 0.125 * (6.0 - d * d + 2.0 * (c - d * (sa - sb))); std::abs(tmp) < 1.0) {  // LRL
      const double p = 2.0 * kPi - std::acos(tmp);
      const double theta = std::atan2(cb - ca, d + sa - sb);
      const double t = mod2pi(theta - alpha + 0.5 * p);
      take(5, t, p, mod2pi(beta - alpha - t + p));
    }
    return best;
  }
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

// RRT* drawing its goal bias from a generator of this search alone.
class SeededRRTstar final : public og::RRTstar {
 public:
  SeededRRTstar(const ob::SpaceInformationPtr& si, std::uint32_t seed) : RRTstar(si) { rng_.setLocalSeed(seed); }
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
      if (n.data == data)
        found = true;
      else
        rest.push_back(n.data);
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
  void nearestK(const T& q, std::size_t k, std::vector<T>& out) const override { collect(q, k, INFINITY, out); }
  void nearestR(const T& q, double radius, std::vector<T>& out) const override { collect(q, nodes_.size(), radius, out); }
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
  // The (at most) k nearest within `radius`, nearest first, ties to the
  // state added first: a branch-and-bound walk of the tree, a subtree
  // skipped when its side of the split lies beyond the k-th best found.
  void collect(const T& q, std::size_t k, double radius, std::vector<T>& out) const {
    out.clear();
    if (nodes_.empty() || k == 0) return;
    const Vec2 p = position(q);
    std::vector<std::pair<double, int>> best;  // sorted: (distance, node)
    const auto bound = [&] { return best.size() < k ? radius : std::min(radius, best.back().first); };
    struct Visit {
      int node, depth;
      double bound;
    };
    std::vector<Visit> stack{{0, 0, 0.0}};
    while (!stack.empty()) {
      const Visit v = stack.back();
      stack.pop_back();
      if (v.node < 0 || v.bound > bound()) continue;
      const Node& n = nodes_[static_cast<std::size_t>(v.node)];
      if ((n.p - p).norm() <= bound()) {
        const double d = this->distFun_(n.data, q);
        const std::pair<double, int> item{d, v.node};
        if (d <= radius && (best.size() < k || item < best.back())) {
          best.insert(std::upper_bound(best.begin(), best.end(), item), item);
          if (best.size() > k) best.pop_back();
        }
      }
      const double diff = v.depth % 2 == 0 ? p.x - n.p.x : p.y - n.p.y;
      const int near = diff < 0.0 ? n.left : n.right, far = diff < 0.0 ? n.right : n.left;
      stack.push_back({far, v.depth + 1, std::max(v.bound, std::abs(diff))});
      stack.push_back({near, v.depth + 1, v.bound});
    }
    for (const auto& [d, i] : best) out.push_back(nodes_[static_cast<std::size_t>(i)].data);
  }
  std::vector<Node> nodes_;
};

}  // namespace

Maneuver dubins_maneuver(const Pose2& from, const Pose2& to, double radius) {
  auto space = std::make_shared<RobustDubinsSpace>(radius);
  ob::ScopedState<> a(space), b(space);
  set(a.get(), from);
  set(b.get(), to);
  Maneuver m;
  append_dubins(m, space->path(a.get(), b.get()), radius);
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

namespace {

// OMPL's log level is the process's: silenced while any search runs (a
// failed search is reported through OmplResult), and put back as the host
// program had it when the last one ends.
class QuietOmpl {
 public:
  QuietOmpl() {
    const std::lock_guard<std::mutex> lock(mutex());
    if (active()++ == 0) {
      saved() = ompl::msg::getLogLevel();
      ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
    }
  }
  ~QuietOmpl() {
    const std::lock_guard<std::mutex> lock(mutex());
    if (--active() == 0) ompl::msg::setLogLevel(saved());
  }
  QuietOmpl(const QuietOmpl&) = delete;
  QuietOmpl& operator=(const QuietOmpl&) = delete;

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  static int& active() {
    static int n = 0;
    return n;
  }
  static ompl::msg::LogLevel& saved() {
    static ompl::msg::LogLevel level = ompl::msg::LOG_INFO;
    return level;
  }
};

}  // namespace

namespace {

// The steering space of a search: Dubins forwards only, else the 4WIS
// Reeds-Shepp space with its cusp cost; its states sampled by the search's
// seed in the grid, or in a box around start and goals within it.
struct SearchSpace {
  double radius_m = 0.0;
  std::shared_ptr<RobustDubinsSpace> dubins;
  std::shared_ptr<FourWisStateSpace> reeds_shepp;
  std::shared_ptr<ob::SE2StateSpace> space;  // one of the two
};

SearchSpace search_space(const Pose2& from, const std::vector<Pose2>& goals, const MotionModel& model, const FootprintChecker& checker,
                         const OmplSearch& search) {
  SearchSpace out;
  out.radius_m = model.min_turning_radius_m() * std::max(1.0, search.radius_scale);
  Primitive arc;
  arc.kind = PrimitiveKind::arc;
  arc.curvature_1pm = 1.0 / out.radius_m;
  const double arc_speed = model.top_speed(arc);
  const double cusp_cost_m = 2.0 * model.resteer_time_s(WheelAngles{}, model.wheel_angles(arc, {}).value_or(WheelAngles{})) * arc_speed;
  // Forwards only: Dubins steering (its distance, too, is never below the
  // straight-line distance).
  if (search.forward_only) {
    out.space = out.dubins = std::make_shared<RobustDubinsSpace>(out.radius_m);
  } else {
    out.space = out.reeds_shepp = std::make_shared<FourWisStateSpace>(out.radius_m, cusp_cost_m);
  }
  const maps::GridSpec& g = checker.distance_field().spec();
  double lo_x = g.origin_m.x, lo_y = g.origin_m.y;
  double hi_x = lo_x + static_cast<double>(g.width) * g.resolution_m, hi_y = lo_y + static_cast<double>(g.height) * g.resolution_m;
  if (search.box_margin_m > 0.0) {
    double bx0 = from.x_m, by0 = from.y_m, bx1 = from.x_m, by1 = from.y_m;
    for (const Pose2& goal : goals) {
      bx0 = std::min(bx0, goal.x_m), by0 = std::min(by0, goal.y_m);
      bx1 = std::max(bx1, goal.x_m), by1 = std::max(by1, goal.y_m);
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
  out.space->setBounds(bounds);
  const std::uint64_t seed = search.seed;
  out.space->setStateSamplerAllocator([seed](const ob::StateSpace* s) { return std::make_shared<SeededSampler>(s, seed); });
  return out;
}

// RRTConnect: bidirectional trees meet through the exact steering function,
// so a solution is exact, and it finds one fast in narrow headland corridors
// where a unidirectional or asymptotically optimal planner spends its
// budget. RRT*: for transits through open headland, where the first way
// found wanders; its own generator (goal bias) is seeded by this search too.
void set_planner(og::SimpleSetup& ss, const OmplSearch& search) {
  const ob::SpaceInformationPtr& si = ss.getSpaceInformation();
  if (search.planner == OmplPlanner::rrt_star) {
    auto planner = std::make_shared<SeededRRTstar>(si, static_cast<std::uint32_t>(search.seed * 2654435761u + 97u));
    ss.setPlanner(planner);
    ss.setup();
    planner->setNearestNeighbors<ExactNearest>();
  } else {
    auto planner = std::make_shared<og::RRTConnect>(si);
    ss.setPlanner(planner);
    ss.setup();
    planner->setNearestNeighbors<ExactNearest>();
  }
}

// The states of `path` a greedy shortcut keeps: from each kept state, the
// furthest later state the steering reaches without collision
// (deterministic, unlike OMPL's randomised simplifier), while the validity
// checker's count `checks` stays below `limit`.
std::vector<std::size_t> shortcut(const og::PathGeometric& path, const ob::SpaceInformation& si, const std::size_t& checks,
                                  std::size_t limit) {
  const auto state = [&path](std::size_t i) { return path.getState(static_cast<unsigned>(i)); };
  const std::size_t n = path.getStateCount();
  std::vector<std::size_t> kept{0};
  while (kept.back() + 1 < n) {
    const std::size_t i = kept.back();
    std::size_t next = i + 1;
    for (std::size_t j = n - 1; j > i + 1 && checks < limit; --j) {
      if (si.checkMotion(state(i), state(j))) {
        next = j;
        break;
      }
    }
    kept.push_back(next);
  }
  return kept;
}

// The index (into `goals`) of the goal nearest `reached`, position and heading.
std::size_t nearest_goal(const Pose2& reached, const std::vector<Pose2>& goals, const std::vector<std::size_t>& candidates) {
  double nearest = INFINITY;
  std::size_t out = candidates.front();
  for (std::size_t k : candidates) {
    const double d =
        std::hypot(reached.x_m - goals[k].x_m, reached.y_m - goals[k].y_m) + std::abs(angle_diff(reached.yaw_rad, goals[k].yaw_rad));
    if (d < nearest) nearest = d, out = k;
  }
  return out;
}

}  // namespace

OmplResult plan_with_ompl(const Pose2& from, const std::vector<Pose2>& all_goals, const MotionModel& model, const FootprintChecker& checker,
                          const OmplSearch& search) {
  const QuietOmpl quiet;
  OmplResult result;
  std::vector<std::size_t> goals;  // the free ones
  std::vector<Pose2> free_goals;
  for (std::size_t g = 0; g < all_goals.size(); ++g) {
    if (checker.free(all_goals[g])) goals.push_back(g), free_goals.push_back(all_goals[g]);
  }
  if (!checker.free(from) || goals.empty()) {
    result.message =
        std::string("the footprint is not free at the ") + (checker.free(from) ? "next lane's entry" : "transition's start") + " itself";
    return result;
  }
  const SearchSpace steering = search_space(from, free_goals, model, checker, search);
  og::SimpleSetup ss(steering.space);
  std::size_t checks = 0;
  ss.setStateValidityChecker([&checker, &checks](const ob::State* s) {
    ++checks;
    return checker.free(get(s));
  });
  const ob::SpaceInformationPtr& si = ss.getSpaceInformation();
  if (search.forward_only) {
    si->setMotionValidator(std::make_shared<ob::DiscreteMotionValidator>(si));
  } else {
    si->setMotionValidator(std::make_shared<ob::ReedsSheppMotionValidator>(si));
  }
  // Check motions so that no footprint corner moves more than half a cell
  // between checks: on the tightest arc a corner half a diagonal from the
  // centre moves (1 + reach / radius) times as far as the centre.
  const double corner_factor = 1.0 + checker.half_diagonal_m() / steering.radius_m;
  si->setStateValidityCheckingResolution(0.5 * checker.distance_field().spec().resolution_m / corner_factor /
                                         steering.space->getMaximumExtent());
  ob::ScopedState<> start(steering.space);
  set(start.get(), from);
  ss.addStartState(start);
  auto goal_states = std::make_shared<ob::GoalStates>(si);
  for (const Pose2& g : free_goals) {
    ob::ScopedState<> goal(steering.space);
    set(goal.get(), g);
    goal_states->addState(goal);
  }
  ss.setGoal(goal_states);
  set_planner(ss, search);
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
  // Shortened within a budget as large as the search's.
  const og::PathGeometric& path = ss.getSolutionPath();
  const auto state = [&path](std::size_t i) { return path.getState(static_cast<unsigned>(i)); };
  const std::vector<std::size_t> kept = shortcut(path, *si, checks, checks + budget);
  result.collision_checks = checks;
  for (std::size_t k = 0; k + 1 < kept.size(); ++k) {
    if (search.forward_only) {
      append_dubins(result.maneuver, steering.dubins->path(state(kept[k]), state(kept[k + 1])), steering.radius_m);
    } else {
      append_rs(result.maneuver, steering.reeds_shepp->reedsShepp(state(kept[k]), state(kept[k + 1])), steering.radius_m);
    }
  }
  result.goal = nearest_goal(get(state(path.getStateCount() - 1)), all_goals, goals);
  result.exact = true;
  return result;
}

namespace {

// Consecutive primitives that are one: straights, or arcs of one curvature,
// in one direction.
Maneuver merged(const Maneuver& m) {
  Maneuver out;
  for (const Primitive& p : m.primitives) {
    if (!out.primitives.empty()) {
      Primitive& last = out.primitives.back();
      const bool same = last.kind == p.kind && last.direction == p.direction &&
                        (p.kind == PrimitiveKind::straight || (p.kind == PrimitiveKind::arc && last.curvature_1pm == p.curvature_1pm));
      if (same) {
        last.length_m += p.length_m;
        continue;
      }
    }
    out.primitives.push_back(p);
  }
  return out;
}

// The grid cells of the cheapest 8-connected path from a to b over cells at
// least `room_m` from anything, or, within `near_ends_m` of a or b, at least
// `end_room_m` (the ends themselves may be tight: a lane's end, a start
// against the boundary), a step costing its length times 1 + 4 (1 - d /
// keep_m) where the distance d is less than keep_m: the path keeps to the
// middle of a headland rather than hugging the row ends.
std::vector<std::size_t> grid_path(const maps::DistanceField& df, Vec2 a, Vec2 b, double room_m, double end_room_m, double near_ends_m,
                                   double keep_m, const std::vector<std::uint8_t>& blocked) {
  const maps::GridSpec& g = df.spec();
  const auto cell = [&](Vec2 p) -> std::optional<std::size_t> {
    const int ix = static_cast<int>(std::floor((p.x - g.origin_m.x) / g.resolution_m));
    const int iy = static_cast<int>(std::floor((p.y - g.origin_m.y) / g.resolution_m));
    if (!g.contains(ix, iy)) return std::nullopt;
    return g.index(ix, iy);
  };
  const auto from = cell(a), to = cell(b);
  if (!from || !to) return {};
  const std::vector<double>& d = df.values();
  std::vector<double> cost(g.size(), INFINITY);
  std::vector<std::size_t> came(g.size(), SIZE_MAX);
  using Entry = std::pair<double, std::size_t>;  // (estimate, cell): ties go to the lower cell
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  const Vec2 goal =
      g.centre(static_cast<int>(*to % static_cast<std::size_t>(g.width)), static_cast<int>(*to / static_cast<std::size_t>(g.width)));
  const auto estimate = [&](std::size_t c) {
    return (g.centre(static_cast<int>(c % static_cast<std::size_t>(g.width)), static_cast<int>(c / static_cast<std::size_t>(g.width))) -
            goal)
        .norm();
  };
  cost[*from] = 0.0;
  open.push({estimate(*from), *from});
  while (!open.empty()) {
    const auto [f, c] = open.top();
    open.pop();
    if (c == *to) break;
    if (f > cost[c] + estimate(c) + 1e-9) continue;  // a stale entry
    const int cx = static_cast<int>(c % static_cast<std::size_t>(g.width)), cy = static_cast<int>(c / static_cast<std::size_t>(g.width));
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if ((dx == 0 && dy == 0) || !g.contains(cx + dx, cy + dy)) continue;
        const std::size_t n = g.index(cx + dx, cy + dy);
        if (!blocked.empty() && blocked[n] != 0 && n != *to) continue;
        if (d[n] < room_m && n != *to) {
          const Vec2 at = g.centre(cx + dx, cy + dy);
          const bool near_end = (at - a).norm() <= near_ends_m || (at - b).norm() <= near_ends_m;
          if (!near_end || d[n] < end_room_m) continue;
        }
        const double near = d[n] < keep_m ? 4.0 * (1.0 - std::max(0.0, d[n]) / keep_m) : 0.0;
        const double step = g.resolution_m * ((dx != 0 && dy != 0) ? std::sqrt(2.0) : 1.0) * (1.0 + near);
        if (cost[c] + step < cost[n]) {
          cost[n] = cost[c] + step;
          came[n] = c;
          open.push({cost[n] + estimate(n), n});
        }
      }
    }
  }
  if (!std::isfinite(cost[*to])) return {};
  std::vector<std::size_t> path;
  for (std::size_t c = *to; c != SIZE_MAX; c = came[c]) path.push_back(c);
  std::reverse(path.begin(), path.end());
  return path;
}

}  // namespace

namespace {

// The guided transit over the cells with `room_m` (see guided_maneuver).
// The pose up to 2 m from p along `travel` (keeping p's heading) to which
// the footprint moves straight and free (p itself when none is).
Pose2 straight_run(const FootprintChecker& checker, const Pose2& p, double travel_rad) {
  const Vec2 u{std::cos(travel_rad), std::sin(travel_rad)};
  for (const double d : {2.0, 1.0, 0.5}) {
    bool free = true;
    for (double t = 0.0; t <= d + 1e-9 && free; t += 0.05) free = checker.free({p.x_m + u.x * t, p.y_m + u.y * t, p.yaw_rad});
    if (free) return {p.x_m + u.x * d, p.y_m + u.y * d, p.yaw_rad};
  }
  return p;
}

// `blocked`: cells the path may not use (where an earlier try failed); on a
// failed segment, `failed_at` is its midpoint and `failed_radius` half its length.
GuidedResult guided_over(const Pose2& from_pose, const Pose2& to_pose, double to_travel_rad, const MotionModel& model,
                         const FootprintChecker& checker, double room_m, double end_room_m, std::size_t segment_checks,
                         std::size_t total_checks, std::uint64_t seed, const Deadline* deadline, const std::vector<std::uint8_t>& blocked,
                         std::optional<Vec2>& failed_at, double& failed_radius) {
  constexpr double kWaypointSpacingM = 3.0;
  GuidedResult result;
  // Straight into where it ends (a lane's end, entered along
  // `to_travel_rad`): the way there is found to the start of that run. (Out
  // of where it starts the path itself leads: a run-out there could end in
  // a pocket.)
  const Pose2& from = from_pose;
  const Pose2 to = straight_run(checker, to_pose, wrap_to_pi(to_travel_rad + kPi));
  const maps::DistanceField& df = checker.distance_field();
  const maps::GridSpec& g = df.spec();
  // Kept clear where there is room for the footprint to turn on the spot.
  const double keep = checker.half_diagonal_m() + checker.end_overhang_m() + checker.margin_m() + 0.3;
  // Within 1 m of either end the way may be as tight as the footprint across.
  const std::vector<std::size_t> cells = grid_path(df, {from.x_m, from.y_m}, {to.x_m, to.y_m}, room_m, end_room_m, 1.0, keep, blocked);
  if (cells.empty()) {
    result.message = "no way " + fixed(2.0 * room_m, 2) + " m wide on the grid";
    return result;
  }
  // Waypoints every 3 m along the path, facing along it; the last is `to`.
  std::vector<Vec2> points;
  points.reserve(cells.size());
  for (std::size_t c : cells)
    points.push_back(
        g.centre(static_cast<int>(c % static_cast<std::size_t>(g.width)), static_cast<int>(c / static_cast<std::size_t>(g.width))));
  std::vector<std::size_t> picks;
  double run = 0.0;
  for (std::size_t i = 1; i + 1 < points.size(); ++i) {
    run += (points[i] - points[i - 1]).norm();
    if (run >= kWaypointSpacingM) picks.push_back(i), run = 0.0;
  }
  // The last pick too near the goal is dropped: the goal is the last waypoint.
  while (!picks.empty() && (points.back() - points[picks.back()]).norm() < 0.5 * kWaypointSpacingM) picks.pop_back();
  std::vector<Pose2> poses{from};
  for (std::size_t k = 0; k < picks.size(); ++k) {
    const Vec2 prev = k == 0 ? Vec2{from.x_m, from.y_m} : points[picks[k - 1]];
    const Vec2 next = k + 1 < picks.size() ? points[picks[k + 1]] : Vec2{to.x_m, to.y_m};
    const Vec2 dir = next - prev;
    const double along = direction_of(dir.y, dir.x);
    // Facing along the path, or as near it as the footprint is free.
    for (const double turn : {0.0, 0.26, -0.26, 0.52, -0.52, 0.79, -0.79, 1.05, -1.05, 1.57}) {
      const Pose2 p{points[picks[k]].x, points[picks[k]].y, wrap_to_pi(along + turn)};
      if (checker.free(p)) {
        poses.push_back(p);
        break;
      }
    }
  }
  poses.push_back(to);
  if (to.x_m != to_pose.x_m || to.y_m != to_pose.y_m) poses.push_back(to_pose);
  result.waypoints = poses.size() - 2;
  const double radius = model.min_turning_radius_m();
  Maneuver all;
  for (std::size_t k = 0; k + 1 < poses.size(); ++k) {
    const Maneuver curve = reeds_shepp_maneuver(poses[k], poses[k + 1], radius);
    Maneuver leg = curve;
    if (!sweep(checker, poses[k], curve).free) {
      if (result.collision_checks >= total_checks) {
        result.message = "its searches used up " + std::to_string(total_checks) + " collision checks";
        return result;
      }
      const OmplSearch search{std::min(segment_checks, total_checks - result.collision_checks), seed + k, 4.0, deadline};
      const OmplResult found = plan_with_ompl(poses[k], {poses[k + 1]}, model, checker, search);
      result.collision_checks += found.collision_checks;
      if (found.timed_out) {
        result.timed_out = true;
        result.message = found.message;
        return result;
      }
      if (!found.exact) {
        result.message = "no way from waypoint " + std::to_string(k) + " at (" + fixed(poses[k].x_m, 2) + ", " + fixed(poses[k].y_m, 2) +
                         ") to the next: " + found.message;
        failed_at = Vec2{0.5 * (poses[k].x_m + poses[k + 1].x_m), 0.5 * (poses[k].y_m + poses[k + 1].y_m)};
        failed_radius = 0.5 * std::hypot(poses[k + 1].x_m - poses[k].x_m, poses[k + 1].y_m - poses[k].y_m);
        return result;
      }
      leg = found.maneuver;
    }
    all.primitives.insert(all.primitives.end(), leg.primitives.begin(), leg.primitives.end());
  }
  result.maneuver = merged(all);
  result.ok = true;
  return result;
}

}  // namespace

GuidedResult guided_maneuver(const Pose2& from, const Pose2& to, double to_travel_rad, const MotionModel& model,
                             const FootprintChecker& checker, std::size_t segment_checks, std::size_t total_checks, std::uint64_t seed,
                             const Deadline* deadline) {
  const double res = checker.distance_field().spec().resolution_m;
  // First where the footprint can turn on the spot anywhere along the way,
  // then where it only fits across it (a narrow gap may let it through).
  const double turning = checker.half_diagonal_m() + checker.end_overhang_m() + checker.margin_m();
  // A cell less than the footprint needs across: the grid's distances are
  // to cell centres, and a lane just wide enough is free along its centre
  // line while its best cells may fall that much short.
  const double across = checker.half_width_m() + checker.side_overhang_m() + checker.margin_m() - res;
  // A segment that fails closes the grid around it (a gap the disc passes
  // but the body cannot), and the way is sought again: three times at most.
  constexpr int kRepairs = 3;
  const maps::GridSpec& g = checker.distance_field().spec();
  GuidedResult result;
  std::size_t used = 0;
  std::string why;
  for (const double room : {turning, across}) {
    std::vector<std::uint8_t> blocked;
    for (int round = 0; round <= kRepairs; ++round) {
      std::optional<Vec2> failed_at;
      double failed_radius = 0.0;
      result =
          guided_over(from, to, to_travel_rad, model, checker, room, across, segment_checks, total_checks > used ? total_checks - used : 0,
                      seed + static_cast<std::uint64_t>(round) * 1000, deadline, blocked, failed_at, failed_radius);
      used += result.collision_checks;
      result.collision_checks = used;
      if (result.ok || result.timed_out || !failed_at || used >= total_checks) break;
      if (blocked.empty()) blocked.assign(g.size(), 0);
      const double r = std::max(1.0, failed_radius);
      const int x0 = std::max(0, static_cast<int>(std::floor((failed_at->x - r - g.origin_m.x) / g.resolution_m)));
      const int x1 = std::min(g.width - 1, static_cast<int>(std::ceil((failed_at->x + r - g.origin_m.x) / g.resolution_m)));
      const int y0 = std::max(0, static_cast<int>(std::floor((failed_at->y - r - g.origin_m.y) / g.resolution_m)));
      const int y1 = std::min(g.height - 1, static_cast<int>(std::ceil((failed_at->y + r - g.origin_m.y) / g.resolution_m)));
      for (int iy = y0; iy <= y1; ++iy) {
        for (int ix = x0; ix <= x1; ++ix) {
          if ((g.centre(ix, iy) - *failed_at).norm() <= r) blocked[g.index(ix, iy)] = 1;
        }
      }
    }
    if (result.ok || result.timed_out) break;
    why += (why.empty() ? "" : "; ") + std::string(room == turning ? "with room to turn: " : "with room across: ") + result.message;
  }
  if (!result.ok && !result.timed_out) result.message = why;
  return result;
}

}  // namespace rowpilot::planner
