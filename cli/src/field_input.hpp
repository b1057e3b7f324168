#pragma once
// Loading a field from any supported format, chosen by the file's content and name.

#include <string>

#include "rowpilot/maps/field.hpp"

namespace rowpilot::cli {

[[nodiscard]] maps::Field load_field(const std::string& path);

}  // namespace rowpilot::cli
