#include "rowpilot/core/error.hpp"

#include <cmath>
#include <cstdio>

#include "rowpilot/core/named.hpp"

namespace rowpilot {

void throw_bad_input(const std::string& message) { throw Error(ErrorKind::bad_input, message); }
void throw_infeasible(const std::string& message) { throw Error(ErrorKind::infeasible, message); }

Error Error::respelled(const OptionSpelling& spell) const {
  std::string m = what();
  for (const std::string& key : options_) {
    const std::string name = spell(key);
    if (name.empty()) continue;
    for (auto at = m.find(key); at != std::string::npos; at = m.find(key, at + name.size())) m.replace(at, key.size(), name);
  }
  return {kind_, m, options_};
}

std::string_view option_member(std::string_view key) noexcept {
  const auto at = key.find_last_of(":.");
  return at == std::string_view::npos ? key : key.substr(at + 1);
}

void throw_bad_option(const std::string& key, const std::string& requirement) {
  throw Error(ErrorKind::bad_input, key + " " + requirement, {key});
}

namespace {

std::string number(double v) {
  char buf[32];
  if (std::abs(v) < 1e15 && v == std::floor(v)) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
  } else {
    std::snprintf(buf, sizeof buf, "%g", v);
  }
  return buf;
}

}  // namespace

void require_option_in(const std::string& key, double v, double lo, double hi, bool lo_open, std::string_view unit, std::string_view note) {
  if ((lo_open ? v > lo : v >= lo) && v <= hi) return;  // false for NaN
  std::string range = std::string(lo_open ? "(" : "[") + number(lo) + ", " + number(hi) + "]";
  if (!unit.empty()) range += " " + std::string(unit);
  if (!note.empty()) range += " (" + std::string(note) + ")";
  throw_bad_option(key, "must be in " + range);
}

std::string one_of(const std::vector<std::string_view>& names) {
  std::string list;
  for (std::size_t i = 0; i < names.size(); ++i) {
    list += std::string(i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + std::string(names[i]);
  }
  return list;
}

void throw_not_one_of(std::string_view what, std::string_view name, std::initializer_list<std::string_view> names) {
  throw_bad_input(std::string(what) + ": '" + std::string(name) + "' is not " + one_of(names));
}

}  // namespace rowpilot
