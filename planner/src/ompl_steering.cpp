#include "ompl_steering.hpp"

#include <ompl/base/ScopedState.h>
#include <ompl/base/spaces/DubinsStateSpace.h>
#include <ompl/base/spaces/ReedsSheppStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>

#include <cmath>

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
// radius, with distance in seconds (the curve's length at the arc speed plus
// a stop-and-re-steer for every cusp), so nearest neighbours are nearest in
// time, which is what the plan minimises.
class FourWisStateSpace final : public ob::ReedsSheppStateSpace {
 public:
  FourWisStateSpace(double radius, double speed, double cusp_cost_s)
      : ReedsSheppStateSpace(radius), speed_(speed), cusp_cost_s_(cusp_cost_s) {}
  double distance(const ob::State* a, const ob::State* b) const override {
    const ReedsSheppPath p = reedsShepp(a, b);
    int cusps = 0;
    double prev = 0.0;
    for (double v : p.length_) {
      if (std::abs(v) < 1e-12) continue;
      if (prev * v < 0.0) ++cusps;
      prev = v;
    }
    return rho_ * p.length() / speed_ + cusps * cusp_cost_s_;
  }

 private:
  double speed_;
  double cusp_cost_s_;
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

OmplResult plan_with_ompl(const Pose2& from, const Pose2& to, const MotionModel& model, const FootprintChecker& checker,
                          double time_limit_s) {
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  OmplResult result;
  const double radius = model.min_turning_radius_m();
  Primitive arc;
  arc.kind = PrimitiveKind::arc;
  arc.curvature_1pm = 1.0 / radius;
  const double cusp_cost = 2.0 * model.resteer_time_s(WheelAngles{}, model.wheel_angles(arc, {}).value_or(WheelAngles{}));
  auto space = std::make_shared<FourWisStateSpace>(radius, model.top_speed(arc), cusp_cost);
  const maps::GridSpec& g = checker.distance_field().spec();
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, g.origin_m.x);
  bounds.setLow(1, g.origin_m.y);
  bounds.setHigh(0, g.origin_m.x + static_cast<double>(g.width) * g.resolution_m);
  bounds.setHigh(1, g.origin_m.y + static_cast<double>(g.height) * g.resolution_m);
  space->setBounds(bounds);

  og::SimpleSetup ss(space);
  ss.setStateValidityChecker([&checker](const ob::State* s) { return checker.free(get(s)); });
  const ob::SpaceInformationPtr& si = ss.getSpaceInformation();
  si->setMotionValidator(std::make_shared<ob::ReedsSheppMotionValidator>(si));
  // Check motions so that no footprint corner moves more than half a cell
  // between checks: on the tightest arc a corner half a diagonal from the
  // centre moves (1 + reach / radius) times as far as the centre.
  const double corner_factor = 1.0 + checker.half_diagonal_m() / radius;
  si->setStateValidityCheckingResolution(0.5 * g.resolution_m / corner_factor / space->getMaximumExtent());
  ob::ScopedState<> start(space), goal(space);
  set(start.get(), from);
  set(goal.get(), to);
  if (!checker.free(from) || !checker.free(to)) {
    result.message = std::string("the footprint is not free at the ") + (checker.free(from) ? "next lane's entry" : "transition's start") +
                     " itself";
    return result;
  }
  ss.setStartAndGoalStates(start, goal);
  // RRTConnect: bidirectional trees meet through the exact steering function,
  // so a solution is exact, and it finds one fast in narrow headland corridors
  // where a unidirectional or asymptotically optimal planner spends its
  // budget; the path is then shortened by OMPL's simplifier, which shortcuts
  // with the same steering.
  ss.setPlanner(std::make_shared<og::RRTConnect>(si));
  const ob::PlannerStatus status = ss.solve(time_limit_s);
  if (status != ob::PlannerStatus::EXACT_SOLUTION) {
    result.message = status == ob::PlannerStatus::APPROXIMATE_SOLUTION
                         ? "OMPL found only an approximate solution (rejected) within " + fixed(time_limit_s, 2) + " s"
                         : "OMPL found no path within " + fixed(time_limit_s, 2) + " s (" + status.asString() + ")";
    return result;
  }
  ss.simplifySolution(0.5 * time_limit_s);
  const og::PathGeometric& path = ss.getSolutionPath();
  for (unsigned i = 0; i + 1 < static_cast<unsigned>(path.getStateCount()); ++i) {
    append_rs(result.maneuver, space->reedsShepp(path.getState(i), path.getState(i + 1)), radius);
  }
  result.exact = true;
  return result;
}

}  // namespace rowpilot::planner

#include <ompl/util/RandomNumbers.h>

namespace rowpilot::planner {

void seed_ompl(unsigned seed) {
  static bool seeded = false;
  if (seeded) return;
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl::RNG::setSeed(seed == 0 ? 1 : seed);
  seeded = true;
}

}  // namespace rowpilot::planner
