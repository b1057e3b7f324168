#include "rowpilot/pipeline/stream_schedule.hpp"

#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/link/wire_units.hpp"

namespace rowpilot::pipeline {

std::vector<link::TimedSetpoint> wire_schedule(const std::vector<tracker::TimedWheels>& setpoints, const VehicleProfile& vehicle,
                                               const std::string& source) {
  const FirmwareUnits units = link::wire_units(vehicle);
  std::vector<link::TimedSetpoint> out;
  out.reserve(setpoints.size());
  for (const tracker::TimedWheels& s : setpoints) {
    const auto wire = link::to_wire_setpoint(s.mode, s.wheels, units, 0);
    if (!wire)
      throw_infeasible(source + " at t = " + fixed(s.t_s, 2) + " s: a wheel angle or speed does not fit the protocol's int16 fields");
    out.push_back({s.t_s, *wire});
  }
  return out;
}

}  // namespace rowpilot::pipeline
