#pragma once
// Number formatting for messages and tables (Debian 12's GCC 12 has no <format>).

#include <cstddef>
#include <string>
#include <string_view>

namespace rowpilot {

// Fixed-point with `decimals` digits; "nan"/"inf" for non-finite values.
[[nodiscard]] std::string fixed(double value, int decimals);

// The shortest of %g with up to 10 significant digits: 0.05, 1000, 1e-06.
[[nodiscard]] std::string compact(double value);

// Whether `s` is well-formed UTF-8 (no overlong forms, surrogates or code
// points beyond U+10FFFF): text that JSON, YAML and Python can carry.
[[nodiscard]] bool valid_utf8(std::string_view s);

// `text` right-aligned in a column of `width` characters (never cut).
[[nodiscard]] std::string pad(std::string_view text, std::size_t width);

}  // namespace rowpilot
