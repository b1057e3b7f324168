#pragma once
// rowpilot::Error is thrown by construction, configuration and file code (never
// from a control step). Its kind maps one-to-one to the CLI's exit codes.

#include <functional>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace rowpilot {

enum class ErrorKind {
  bad_input,   // malformed file, NaN, out-of-range value, unknown option: exit 2
  infeasible,  // a well-formed request that cannot be met (limits, planning): exit 3
  link,        // serial port, device or link failure: exit 4
};

[[nodiscard]] constexpr int exit_code(ErrorKind kind) noexcept {
  switch (kind) {
    case ErrorKind::bad_input:
      return 2;
    case ErrorKind::infeasible:
      return 3;
    case ErrorKind::link:
      return 4;
  }
  return 1;
}

// How a front end spells a library option, given its key: the CLI's flag
// ("--time-limit"), the Python package's keyword ("plan: time_limit_s").
using OptionSpelling = std::function<std::string(std::string_view key)>;

class Error : public std::runtime_error {
 public:
  // `options`: the keys of the library options the message names, each
  // written in it as the key itself ("PlanOptions::time_limit_s",
  // "PlanOptions::limits.transit_speed_mps"), so that a front end can
  // name them as its user sets them (respelled).
  Error(ErrorKind kind, const std::string& message, std::vector<std::string> options = {})
      : std::runtime_error(message), kind_(kind), options_(std::move(options)) {}

  [[nodiscard]] ErrorKind kind() const noexcept { return kind_; }
  [[nodiscard]] const std::vector<std::string>& options() const noexcept { return options_; }

  // A new error with "context: " in front, e.g. the file name around a field error.
  [[nodiscard]] Error with_context(const std::string& context) const { return {kind_, context + ": " + what(), options_}; }
  // The same error with every option key in its message replaced by
  // spell(key); a key spell maps to "" keeps its library name.
  [[nodiscard]] Error respelled(const OptionSpelling& spell) const;

 private:
  ErrorKind kind_;
  std::vector<std::string> options_;
};

// The last member of an option key: "time_limit_s" for
// "PlanOptions::time_limit_s", "transit_speed_mps" for
// "PlanOptions::limits.transit_speed_mps". Front ends spell options by it.
[[nodiscard]] std::string_view option_member(std::string_view key) noexcept;

// Bad input naming option `key` ("<key> <requirement>").
[[noreturn]] void throw_bad_option(const std::string& key, const std::string& requirement);
// Throws bad input naming option `key` unless v is in (lo, hi] (`lo_open`)
// or [lo, hi]: "<key> must be in (0, 20] m/s", `note` after the unit.
void require_option_in(const std::string& key, double v, double lo, double hi, bool lo_open, std::string_view unit,
                       std::string_view note = {});

[[noreturn]] void throw_bad_input(const std::string& message);
[[noreturn]] void throw_infeasible(const std::string& message);
// Bad input "<what>: '<name>' is not a, b or c": a name outside its list.
[[noreturn]] void throw_not_one_of(std::string_view what, std::string_view name, std::initializer_list<std::string_view> names);

}  // namespace rowpilot
