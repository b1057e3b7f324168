#pragma once
// The outer wall-clock safety limit of a plan. Every search budget is counted
// in work (collision checks), so a plan is the same on any machine under any
// load; a deadline never changes a result, it only makes planning fail
// loudly (rowpilot::Error, infeasible, "time limit") when it runs out.

#include <chrono>
#include <optional>

namespace rowpilot::planner {

class Deadline {
 public:
  Deadline() = default;  // no limit
  explicit Deadline(double seconds)
      : seconds_(seconds),
        at_(std::chrono::steady_clock::now() +
            std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(seconds))) {}

  [[nodiscard]] bool expired() const noexcept { return at_ && std::chrono::steady_clock::now() >= *at_; }
  [[nodiscard]] double seconds() const noexcept { return seconds_; }

 private:
  double seconds_ = 0.0;
  std::optional<std::chrono::steady_clock::time_point> at_;
};

}  // namespace rowpilot::planner
