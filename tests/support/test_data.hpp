#pragma once
// Where tests find the project's own files, and the paper's prototype profile
// that most of them run on.

#include <string>

#include "rowpilot/vehicle_model/profile_yaml.hpp"

namespace rowpilot::test {

inline std::string source_path(const std::string& relative) { return std::string(ROWPILOT_SOURCE_DIR) + "/" + relative; }

inline VehicleProfile paper_prototype() { return load_vehicle_profile(source_path("examples/vehicles/paper_prototype.yaml")); }

// Built with AddressSanitizer (the asan preset): property tests then run
// fewer cases, looking for memory errors on the same code paths; the ci
// preset checks the properties over all of them.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif

}  // namespace rowpilot::test
