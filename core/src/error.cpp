#include "rowpilot/core/error.hpp"

namespace rowpilot {

void throw_bad_input(const std::string& message) { throw Error(ErrorKind::bad_input, message); }
void throw_infeasible(const std::string& message) { throw Error(ErrorKind::infeasible, message); }

}  // namespace rowpilot
