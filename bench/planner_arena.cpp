// Writes OMPL benchmark logs (ompl::tools::Benchmark) that OMPL's Planner
// Arena (plannerarena.org, after ompl_benchmark_statistics.py) reads:
//
//  - an adjacent-lane transition at 1.0 m spacing with a post in the
//    headland, so that the analytic curves collide and the planners must
//    search. Two state spaces: Reeds-Shepp at the 4WIS counter-phase radius
//    (rowpilot's search space) and at the front-only Ackermann radius of the
//    same vehicle (the baseline); three planners each, 0.5 s per run;
//  - the transits rowpilot searches on real fields (the example field's
//    return to its entrance, the vineyard's return to its start): RRTConnect
//    and RRT* on the 4WIS Reeds-Shepp space over the field's distance field,
//    2 s per run.
//
// Then it compares rowpilot's own transit search on the same transits, as
// `rowpilot plan` runs it (deterministic budgets in collision checks):
// RRTConnect's way and RRT*'s, each with its length, drive time, longest
// reverse stretch and stops, as planned and as the smoothed plan costs them.
//
//   bench_planner_arena [OUTPUT_DIR] [RUNS]

#include <ompl/base/ScopedState.h>
#include <ompl/base/spaces/ReedsSheppStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/prm/PRMstar.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/tools/benchmark/Benchmark.h>
#include <ompl/util/Console.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/maps/grid.hpp"
#include "rowpilot/pipeline/field_plan.hpp"
#include "rowpilot/planner/sweep.hpp"
#include "rowpilot/vehicle_model/capabilities.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"
#include "transition_problem.hpp"

namespace ob = ompl::base;
namespace og = ompl::geometric;
using namespace rowpilot;

namespace {

// The last transition of a field's plan (back to where it started), as `rowpilot plan` plans it (smoothed).
struct Transit {
  std::string name;
  pipeline::PreparedField field;
  planner::PlannedTransition transition;
  planner::PlanOptions options;
};

Transit last_transit(const std::string& name, const std::string& file, const VehicleProfile& v, const DrivingPolicy& policy) {
  Transit t{name, pipeline::prepare_field(std::string(ROWPILOT_SOURCE_DIR "/examples/fields/") + file, v), {}, {}};
  pipeline::PlanJob job;
  job.plan.driving = policy;
  const pipeline::FieldPlan fp = pipeline::plan_field(t.field, job);
  t.transition = fp.plan.transitions.back();
  t.options = job.plan;
  return t;
}

// OMPL's stock planners on the transit: the 4WIS Reeds-Shepp space over the field's grid.
void arena_log(const Transit& t, const VehicleProfile& v, unsigned runs, const std::filesystem::path& out) {
  const Capabilities caps = capabilities(v);
  const planner::FootprintChecker checker = t.field.layout.checker(v.geometry);
  auto space = std::make_shared<ob::ReedsSheppStateSpace>(caps.min_radius_counter_phase_m + 1e-3);
  const maps::GridSpec& g = checker.distance_field().spec();
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, g.origin_m.x);
  bounds.setLow(1, g.origin_m.y);
  bounds.setHigh(0, g.origin_m.x + g.width * g.resolution_m);
  bounds.setHigh(1, g.origin_m.y + g.height * g.resolution_m);
  space->setBounds(bounds);
  og::SimpleSetup ss(space);
  ss.setStateValidityChecker([&checker](const ob::State* s) {
    const auto* se2 = s->as<ob::SE2StateSpace::StateType>();
    return checker.free({se2->getX(), se2->getY(), se2->getYaw()});
  });
  const ob::SpaceInformationPtr& si = ss.getSpaceInformation();
  si->setMotionValidator(std::make_shared<ob::ReedsSheppMotionValidator>(si));
  si->setStateValidityCheckingResolution(0.5 * g.resolution_m / space->getMaximumExtent());
  const planner::TransitionRequest& r = t.transition.request;
  ob::ScopedState<ob::SE2StateSpace> start(space), goal(space);
  start->setXY(r.from.x_m, r.from.y_m);
  start->setYaw(r.from.yaw_rad);
  goal->setXY(r.to_point.x, r.to_point.y);
  goal->setYaw(r.to_heading_rad);
  ss.setStartAndGoalStates(start, goal);
  ompl::tools::Benchmark b(ss, "transit: " + t.name);
  b.addPlanner(std::make_shared<og::RRTConnect>(si));
  b.addPlanner(std::make_shared<og::RRTstar>(si));
  ompl::tools::Benchmark::Request req(2.0, 2048.0, runs);
  req.displayProgress = false;
  req.saveConsoleOutput = false;
  b.benchmark(req);
  const std::filesystem::path log = out / ("transit_" + t.name + ".log");
  b.saveResultsToFile(log.c_str());
  std::cout << "wrote " << log.string() << "\n";
}

// rowpilot's transit candidates from its OMPL search, RRTConnect's and RRT*'s.
void compare(const Transit& t, const VehicleProfile& v) {
  planner::MotionLimits as_planned = t.options.limits;
  as_planned.rolling_joins = false;
  const planner::MotionModel planned(v, as_planned);
  std::printf("\n%s (%s):\n  %-32s %8s %7s %8s %6s | smoothed: %7s %6s\n", t.name.c_str(), t.transition.request.label.c_str(), "search",
              "length", "time", "reverse", "stops", "time", "stops");
  for (const planner::Candidate& c : t.transition.plan.candidates) {
    if (c.family != planner::TransitionFamily::ompl || !c.feasible) continue;
    const auto p = planned.cost(c.maneuver);
    std::printf("  %-32s %6.1f m %5.1f s %6.1f m %6d | %16.1f s %6d\n", c.variant.c_str(), c.length_m, p ? p->time_s : 0.0,
                planner::longest_reverse_m(c.maneuver), p ? p->stops : 0, c.time_s, c.stops);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const std::filesystem::path out = argc > 1 ? argv[1] : ".";
  const unsigned runs = argc > 2 ? static_cast<unsigned>(std::stoul(argv[2])) : 20;
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  const VehicleProfile v = load_vehicle_profile(ROWPILOT_SOURCE_DIR "/examples/vehicles/paper_prototype.yaml");
  const Capabilities caps = capabilities(v);
  const double spacing = 1.0;
  const maps::OccupancyGrid grid = bench::headland_grid(spacing, Vec2{0.9, 0.5}, 3.0);
  const maps::DistanceField distance(grid);
  const planner::FootprintChecker checker(distance, v.geometry, 0.02);
  std::filesystem::create_directories(out);
  for (const auto& [name, radius] : {std::pair{"4wis_counter_phase", caps.min_radius_counter_phase_m + 1e-3},
                                     std::pair{"front_only_ackermann", caps.min_radius_ackermann_m + 1e-3}}) {
    const auto setup = bench::reeds_shepp_setup(radius, checker, spacing);
    og::SimpleSetup& ss = *setup;
    const ob::SpaceInformationPtr& si = ss.getSpaceInformation();
    ompl::tools::Benchmark b(ss, std::string("adjacent lanes 1.0 m, post in the headland, ") + name);
    b.addPlanner(std::make_shared<og::RRTConnect>(si));
    b.addPlanner(std::make_shared<og::RRTstar>(si));
    b.addPlanner(std::make_shared<og::PRMstar>(si));
    ompl::tools::Benchmark::Request req(0.5, 1024.0, runs);
    req.displayProgress = false;
    req.saveConsoleOutput = false;  // OMPL would write ompl_<host>_<date>.console into the working directory
    b.benchmark(req);
    const std::filesystem::path log = out / (std::string("transition_") + name + ".log");
    b.saveResultsToFile(log.c_str());
    std::cout << "wrote " << log.string() << "\n";
  }
  // Transits on real fields: reversing allowed anywhere (RRTConnect's way may reverse), and the vineyard as the README plans it.
  const std::vector<Transit> transits{last_transit("example_field", "example_local.geojson", v, {ReverseUse::anywhere, 3.0}),
                                      last_transit("vineyard", "jojos_vineyard.geojson", v, {ReverseUse::transitions, 3.0})};
  for (const Transit& t : transits) arena_log(t, v, runs, out);
  for (const Transit& t : transits) compare(t, v);
  return 0;
}
