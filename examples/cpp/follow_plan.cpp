// Follows a planned trajectory on the closed-loop simulator (the steering's
// step planner, the wheel loops, tyres, latency, pose noise) with the 4WS
// tracker and prints how closely it tracked.
//   follow_plan PLAN.json VEHICLE.yaml

#include <iostream>

#include "rowpilot/core/error.hpp"
#include "rowpilot/planner/trajectory_io.hpp"
#include "rowpilot/tracker/run.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: follow_plan PLAN.json VEHICLE.yaml\n";
    return 2;
  }
  try {
    const rowpilot::planner::Trajectory plan = rowpilot::planner::load_trajectory(argv[1]);
    const rowpilot::VehicleProfile vehicle = rowpilot::load_vehicle_profile(argv[2]);
    rowpilot::tracker::SimOptions sim;
    sim.latency_s = 0.02;
    sim.pose_noise_m = 0.01;
    const rowpilot::tracker::TrackerConfig tracker{"4ws", {}, sim.latency_s, sim.seed};
    const rowpilot::tracker::RunResult run = rowpilot::tracker::run_closed_loop(plan, vehicle, tracker, sim);
    const rowpilot::tracker::RunMetrics& m = run.metrics;
    std::cout << "lanes " << m.lanes_completed << " / " << m.lanes_total << ", cross-track rms " << m.cross_track_rms_m << " m, max "
              << m.cross_track_max_m << " m, " << m.time_s << " s, " << (m.finished ? "finished" : "not finished") << "\n";
    return m.finished ? 0 : 3;
  } catch (const rowpilot::Error& e) {
    std::cerr << "follow_plan: " << e.what() << "\n";
    return rowpilot::exit_code(e.kind());
  }
}
