// libFuzzer target for the vehicle profile YAML (the "fuzz" preset): any
// bytes load as a validated profile or are refused with a rowpilot::Error,
// never a crash, an out-of-bounds read or another exception.

#include <cstddef>
#include <cstdint>
#include <string>

#include "rowpilot/core/error.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)rowpilot::parse_vehicle_profile(text, "fuzz.yaml");
  } catch (const rowpilot::Error&) {
  }
  return 0;
}
