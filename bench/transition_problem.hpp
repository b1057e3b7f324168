#pragma once
// The adjacent-lane transition problem shared by bench_planner and
// bench_planner_arena: lanes end at x = 0 with rows west of that line (lane
// corridors of 0.45 m half width at y = 0 and y = spacing), headland east of
// it; and the stock OMPL Reeds-Shepp setup that plans it for a given radius.

#include <ompl/base/ScopedState.h>
#include <ompl/base/spaces/ReedsSheppStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>

#include <cmath>
#include <memory>
#include <optional>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/maps/grid.hpp"
#include "rowpilot/planner/sweep.hpp"

namespace rowpilot::bench {

// A 10 x 10 m grid at 0.05 m; `post`: a 0.2 m-radius obstacle there; headland up to x = depth.
inline maps::OccupancyGrid headland_grid(double spacing_m, std::optional<Vec2> post = std::nullopt, double depth_m = 6.0) {
  maps::GridSpec g;
  g.origin_m = {-4.0, -4.0};
  g.resolution_m = 0.05;
  g.width = g.height = 200;
  maps::OccupancyGrid grid(g, false);
  for (int iy = 0; iy < g.height; ++iy) {
    for (int ix = 0; ix < g.width; ++ix) {
      const Vec2 c = g.centre(ix, iy);
      const bool lane = std::abs(c.y) < 0.45 || std::abs(c.y - spacing_m) < 0.45;
      const bool blocked = (post && std::hypot(c.x - post->x, c.y - post->y) < 0.2) || (c.x < 0.0 && !lane) || c.x > depth_m ||
                           c.y < -3.5 || c.y > spacing_m + 3.5;
      grid.set(ix, iy, blocked);
    }
  }
  return grid;
}

// OMPL's stock Reeds-Shepp space of `radius` over the grid, the footprint as
// validity checker, from the end of the lane at y = 0 (heading east) to the
// start of the lane at y = spacing (heading west).
inline std::shared_ptr<ompl::geometric::SimpleSetup> reeds_shepp_setup(double radius_m, const planner::FootprintChecker& checker,
                                                                       double spacing_m) {
  namespace ob = ompl::base;
  auto space = std::make_shared<ob::ReedsSheppStateSpace>(radius_m);
  ob::RealVectorBounds bounds(2);
  bounds.setLow(-4.0);
  bounds.setHigh(6.0);
  space->setBounds(bounds);
  auto ss = std::make_shared<ompl::geometric::SimpleSetup>(space);
  ss->setStateValidityChecker([&checker](const ob::State* s) {
    const auto* se2 = s->as<ob::SE2StateSpace::StateType>();
    return checker.free({se2->getX(), se2->getY(), se2->getYaw()});
  });
  const ob::SpaceInformationPtr& si = ss->getSpaceInformation();
  si->setMotionValidator(std::make_shared<ob::ReedsSheppMotionValidator>(si));
  si->setStateValidityCheckingResolution(0.01 / space->getMaximumExtent());
  ob::ScopedState<ob::SE2StateSpace> start(space), goal(space);
  start->setXY(0.0, 0.0);
  start->setYaw(0.0);
  goal->setXY(0.0, spacing_m);
  goal->setYaw(-kPi);  // OMPL's SO(2) is [-pi, pi)
  ss->setStartAndGoalStates(start, goal);
  return ss;
}

}  // namespace rowpilot::bench
