#pragma once
// Open-loop wheel setpoints: what a plan or one of the paper's bench profiles
// asks of the four wheels over time, through the exact inverse kinematics
// (or, for the paper's profiles, its eq. (4) for comparison). rowpilot stream
// replays them; the paper's bench feeds them to the simulated wheel loops.

#include <string>
#include <vector>

#include "rowpilot/planner/trajectory.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/paper_profiles.hpp"
#include "rowpilot/vehicle_model/profile.hpp"
#include "rowpilot/vehicle_model/steering_mode.hpp"

namespace rowpilot::tracker {

// How body commands become wheel setpoints on the paper's bench.
enum class EdsMapping { exact, paper };

struct TimedWheels {
  double t_s = 0.0;
  SteeringMode mode = SteeringMode::counter_phase;
  WheelStates wheels{};
};

// The paper's bench command at t: Case c's front steering angle in
// counter-phase at speed_mps, through the exact kinematics (the wheels
// turning from `previous`, the angles they had) or through eq. (4). Throws
// rowpilot::Error (infeasible) naming the case and time when no wheel
// setting realises it or a wheel would exceed the drive's speed limit.
[[nodiscard]] WheelStates paper_bench_wheels(PaperCase c, EdsMapping mapping, double speed_mps, double t_s, const InverseKinematics& ik,
                                             const VehicleProfile& vehicle, const WheelAngles& previous);

// One setpoint per 1/rate_hz over the case. Throws rowpilot::Error
// (bad_input) for a speed beyond the drive's limit or a rate outside
// (0, 1000] Hz, (infeasible) as paper_bench_wheels.
[[nodiscard]] std::vector<TimedWheels> paper_profile_setpoints(PaperCase c, EdsMapping mapping, double speed_mps, double rate_hz,
                                                               const VehicleProfile& vehicle);

// One setpoint per trajectory sample, at its time from the first sample, in
// the sample's steering mode. Throws rowpilot::Error (infeasible) naming
// `source` and the sample whose twist no wheel setting realises or that needs
// a wheel above its speed limit.
[[nodiscard]] std::vector<TimedWheels> trajectory_setpoints(const planner::Trajectory& trajectory, const VehicleProfile& vehicle,
                                                            const std::string& source);

}  // namespace rowpilot::tracker
