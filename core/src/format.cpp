#include "rowpilot/core/format.hpp"

#include <cmath>
#include <cstdio>

namespace rowpilot {

std::string fixed(double value, int decimals) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[64];
  const int n = std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  if (n < 0 || static_cast<std::size_t>(n) >= sizeof buffer) return value > 0 ? "huge" : "-huge";
  // Avoid "-0.000": a value that rounds to zero prints without a sign.
  std::string text(buffer, static_cast<std::size_t>(n));
  if (text.front() == '-' && text.find_first_not_of("-0.") == std::string::npos) text.erase(0, 1);
  return text;
}

std::string pad(std::string_view text, std::size_t width) {
  std::string out;
  if (text.size() < width) out.assign(width - text.size(), ' ');
  out.append(text);
  return out;
}

}  // namespace rowpilot
