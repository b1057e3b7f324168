#pragma once
// The error of the pose a controller sees (docs/tracker.md, "Pose error"):
//  - white: independent Gaussian noise per fix (x, y and heading);
//  - rtk: the profile's RTK-GNSS model (vehicle_model/profile.hpp,
//    GnssErrorModel): per axis a first-order Gauss-Markov process
//        e(t + dt) = phi e(t) + sigma sqrt(1 - phi^2) w,  phi = exp(-dt / tau),
//    (stationary std sigma, correlation time tau: the slow wander a fixed
//    RTK solution shows), plus white noise per fix, and a correlated heading
//    error; optionally the fix is lost at a mean rate (a Poisson process)
//    and comes back after an exponentially distributed time, while a second,
//    larger Gauss-Markov error (RTK float) grows from zero, and vanishes
//    when the fix returns.
// Deterministic for a given generator state and sequence of sample times.

#include <optional>
#include <random>

#include "rowpilot/core/geometry.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::tracker {

enum class PoseErrorKind { white, rtk };

class PoseErrorProcess {
 public:
  // white_m / white_heading_rad: the white noise's sigmas (for rtk, added to
  // the model's). fix_losses_per_hour: instead of the model's, if given.
  PoseErrorProcess(PoseErrorKind kind, const GnssErrorModel& model, double white_m, double white_heading_rad,
                   std::optional<double> fix_losses_per_hour = std::nullopt);

  // The error (dx, dy, dyaw) of a fix taken at t_s (non-decreasing).
  [[nodiscard]] Pose2 sample(double t_s, std::mt19937_64& rng);
  // Whether the RTK fix holds (always for white noise).
  [[nodiscard]] bool fixed() const noexcept { return fixed_; }

 private:
  PoseErrorKind kind_;
  GnssErrorModel m_;
  double white_m_, white_heading_rad_;
  double loss_rate_per_s_;
  std::optional<double> last_t_;
  Pose2 fixed_error_{};  // the Gauss-Markov states
  Vec2 float_error_{};
  bool fixed_ = true;
};

}  // namespace rowpilot::tracker
