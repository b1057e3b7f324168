// Writes OMPL benchmark logs (ompl::tools::Benchmark) that OMPL's Planner
// Arena (plannerarena.org, after ompl_benchmark_statistics.py) reads: an
// adjacent-lane transition at 1.0 m spacing with a post in the headland, so
// that the analytic curves collide and the planners must search. Two state
// spaces: Reeds-Shepp at the 4WIS counter-phase radius (rowpilot's search
// space) and at the front-only Ackermann radius of the same vehicle (the
// baseline); three planners each, 0.5 s per run.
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
#include <filesystem>
#include <iostream>
#include <string>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/maps/grid.hpp"
#include "rowpilot/planner/footprint.hpp"
#include "rowpilot/vehicle_model/capabilities.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"
#include "transition_problem.hpp"

namespace ob = ompl::base;
namespace og = ompl::geometric;
using namespace rowpilot;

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
  return 0;
}
