#include "rowpilot/core/error.hpp"

namespace rowpilot {

void throw_bad_input(const std::string& message) { throw Error(ErrorKind::bad_input, message); }
void throw_infeasible(const std::string& message) { throw Error(ErrorKind::infeasible, message); }

void throw_not_one_of(std::string_view what, std::string_view name, std::initializer_list<std::string_view> names) {
  std::string list;
  std::size_t i = 0;
  for (const std::string_view n : names) {
    list += std::string(i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + std::string(n);
    ++i;
  }
  throw_bad_input(std::string(what) + ": '" + std::string(name) + "' is not " + list);
}

}  // namespace rowpilot
