#pragma once
// Number formatting for messages and tables (Debian 12's GCC 12 has no <format>).

#include <cstddef>
#include <string>
#include <string_view>

namespace rowpilot {

// Fixed-point with `decimals` digits; "nan"/"inf" for non-finite values.
[[nodiscard]] std::string fixed(double value, int decimals);

// `text` right-aligned in a column of `width` characters (never cut).
[[nodiscard]] std::string pad(std::string_view text, std::size_t width);

}  // namespace rowpilot
