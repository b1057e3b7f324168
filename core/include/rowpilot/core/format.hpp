#pragma once
// Number formatting for messages and tables (Debian 12's GCC 12 has no <format>).

#include <string>

namespace rowpilot {

// Fixed-point with `decimals` digits; "nan"/"inf" for non-finite values.
[[nodiscard]] std::string fixed(double value, int decimals);

}  // namespace rowpilot
