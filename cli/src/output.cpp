#include "output.hpp"

#include <iostream>

#include "atomic_write.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/link/protocol/messages.hpp"

namespace rowpilot::cli {

void emit(const std::string& out_path, std::string_view text) {
  if (out_path.empty()) {
    std::cout << text << std::flush;
  } else {
    write_file_atomically(out_path, text);
  }
}

void check_watchdog_ms(int watchdog_ms) {
  using link::protocol::kMaxWatchdogMs, link::protocol::kMinWatchdogMs;
  if (watchdog_ms < kMinWatchdogMs || watchdog_ms > kMaxWatchdogMs) {
    throw_bad_input("--watchdog-ms must be in [" + std::to_string(kMinWatchdogMs) + ", " + std::to_string(kMaxWatchdogMs) +
                    "], the range CONFIG allows");
  }
}

}  // namespace rowpilot::cli
