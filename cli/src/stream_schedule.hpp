#pragma once
// What `rowpilot stream` sends: setpoint schedules from a paper bench profile
// or from a planned trajectory (open-loop replay, feed-forward through the
// inverse kinematics).

#include <string>
#include <vector>

#include "rowpilot/link/streamer.hpp"
#include "rowpilot/planner/trajectory.hpp"
#include "rowpilot/vehicle_model/paper_profiles.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::cli {

enum class EdsModel { exact, paper };

// One setpoint per 1/rate_hz over the profile. Throws rowpilot::Error
// (infeasible) when a setpoint is beyond the vehicle's limits.
[[nodiscard]] std::vector<link::TimedSetpoint> paper_profile_schedule(PaperCase c, EdsModel model, double speed_mps,
                                                                      double rate_hz, const VehicleProfile& vehicle);

// One setpoint per trajectory sample, at its time from the first sample.
// Throws rowpilot::Error (infeasible) naming `source` and the sample whose
// twist no wheel setting realises or that needs a wheel above its speed limit.
[[nodiscard]] std::vector<link::TimedSetpoint> trajectory_schedule(const Trajectory& trajectory, const VehicleProfile& vehicle,
                                                                   const std::string& source);

}  // namespace rowpilot::cli
