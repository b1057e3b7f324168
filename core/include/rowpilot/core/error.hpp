#pragma once
// rowpilot::Error is thrown by construction, configuration and file code (never
// from a control step). Its kind maps one-to-one to the CLI's exit codes.

#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>

namespace rowpilot {

enum class ErrorKind {
  bad_input,   // malformed file, NaN, out-of-range value, unknown option: exit 2
  infeasible,  // a well-formed request that cannot be met (limits, planning): exit 3
  link,        // serial port, device or link failure: exit 4
};

[[nodiscard]] constexpr int exit_code(ErrorKind kind) noexcept {
  switch (kind) {
    case ErrorKind::bad_input: return 2;
    case ErrorKind::infeasible: return 3;
    case ErrorKind::link: return 4;
  }
  return 1;
}

class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}

  [[nodiscard]] ErrorKind kind() const noexcept { return kind_; }

  // A new error with "context: " in front, e.g. the file name around a field error.
  [[nodiscard]] Error with_context(const std::string& context) const { return {kind_, context + ": " + what()}; }

 private:
  ErrorKind kind_;
};

[[noreturn]] void throw_bad_input(const std::string& message);
[[noreturn]] void throw_infeasible(const std::string& message);
// Bad input "<what>: '<name>' is not a, b or c": a name outside its list.
[[noreturn]] void throw_not_one_of(std::string_view what, std::string_view name, std::initializer_list<std::string_view> names);

}  // namespace rowpilot
