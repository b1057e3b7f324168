#pragma once
// What `rowpilot stream` sends: the tracker's open-loop wheel setpoints (a
// plan's or a paper bench profile's, tracker/setpoints.hpp) as SETPOINT
// frames in firmware units.

#include <string>
#include <vector>

#include "rowpilot/link/streamer.hpp"
#include "rowpilot/tracker/setpoints.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::pipeline {

// Throws rowpilot::Error (infeasible) naming `source` and the time of a
// setpoint whose angle or speed does not fit the protocol's int16 fields.
[[nodiscard]] std::vector<link::TimedSetpoint> wire_schedule(const std::vector<tracker::TimedWheels>& setpoints,
                                                             const VehicleProfile& vehicle, const std::string& source);

}  // namespace rowpilot::pipeline
