#pragma once
// Profiles shared by the vehicle-model tests.

#include <string>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/vehicle_model/profile.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"
#include "support/test_data.hpp"

namespace rowpilot::test {

// The prototype with a given symmetric steering range and no practical speed limit.
inline VehicleProfile with_range(double limit_deg, double max_speed_mps = 1e6) {
  VehicleProfile p = paper_prototype();
  p.steering.angle_min_rad = -deg_to_rad(limit_deg);
  p.steering.angle_max_rad = deg_to_rad(limit_deg);
  p.drive.max_speed_mps = max_speed_mps;
  return p;
}

}  // namespace rowpilot::test
