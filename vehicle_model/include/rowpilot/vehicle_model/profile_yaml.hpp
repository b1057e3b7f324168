#pragma once
// Loading vehicle profiles from YAML (format: docs/vehicle-profile.md).

#include <filesystem>
#include <string>

#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot {

// Every field is required and range-checked; unknown keys are rejected (they are
// usually typos). Errors are rowpilot::Error (bad_input) of the form
// "<source>: <field path>: <problem>".
[[nodiscard]] VehicleProfile load_vehicle_profile(const std::filesystem::path& path);
[[nodiscard]] VehicleProfile parse_vehicle_profile(const std::string& yaml_text, const std::string& source_name);

}  // namespace rowpilot
