#pragma once

#include <string>
#include <string_view>

namespace rowpilot::cli {

// Writes the result to stdout, or atomically to `out_path` when it is not empty.
void emit(const std::string& out_path, std::string_view text);

// --watchdog-ms within the range CONFIG allows; rowpilot::Error (bad_input) otherwise.
void check_watchdog_ms(int watchdog_ms);

}  // namespace rowpilot::cli
