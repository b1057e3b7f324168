#include "rowpilot/tracker/pose_error.hpp"

#include <cmath>

#include "rowpilot/core/angles.hpp"

namespace rowpilot::tracker {

namespace {

// One first-order Gauss-Markov step of a state with stationary std sigma.
double gauss_markov(double e, double sigma, double tau_s, double dt_s, double w) {
  const double phi = std::exp(-dt_s / tau_s);
  return phi * e + sigma * std::sqrt(std::max(0.0, 1.0 - phi * phi)) * w;
}

}  // namespace

PoseErrorProcess::PoseErrorProcess(PoseErrorKind kind, const GnssErrorModel& model, double white_m, double white_heading_rad,
                                   std::optional<double> fix_losses_per_hour)
    : kind_(kind),
      m_(model),
      white_m_(white_m),
      white_heading_rad_(white_heading_rad),
      loss_rate_per_s_(fix_losses_per_hour.value_or(model.fix_losses_per_hour) / 3600.0) {}

Pose2 PoseErrorProcess::sample(double t_s, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  if (kind_ == PoseErrorKind::white) return {white_m_ * n(rng), white_m_ * n(rng), white_heading_rad_ * n(rng)};
  if (!last_t_) {
    // Start in the stationary distribution.
    last_t_ = t_s;
    fixed_error_ = {m_.sigma_m * n(rng), m_.sigma_m * n(rng), m_.heading_sigma_rad * n(rng)};
  } else {
    const double dt = std::max(0.0, t_s - *last_t_);
    last_t_ = t_s;
    fixed_error_.x_m = gauss_markov(fixed_error_.x_m, m_.sigma_m, m_.tau_s, dt, n(rng));
    fixed_error_.y_m = gauss_markov(fixed_error_.y_m, m_.sigma_m, m_.tau_s, dt, n(rng));
    fixed_error_.yaw_rad = gauss_markov(fixed_error_.yaw_rad, m_.heading_sigma_rad, m_.tau_s, dt, n(rng));
    // The fix: lost at rate lambda (P = 1 - exp(-lambda dt) in dt), back after a mean float_duration_s.
    std::uniform_real_distribution<double> u(0.0, 1.0);
    if (fixed_) {
      if (loss_rate_per_s_ > 0.0 && u(rng) < 1.0 - std::exp(-loss_rate_per_s_ * dt)) fixed_ = false, float_error_ = {};
    } else {
      float_error_.x = gauss_markov(float_error_.x, m_.float_sigma_m, m_.float_tau_s, dt, n(rng));
      float_error_.y = gauss_markov(float_error_.y, m_.float_sigma_m, m_.float_tau_s, dt, n(rng));
      if (u(rng) < 1.0 - std::exp(-dt / m_.float_duration_s)) fixed_ = true, float_error_ = {};
    }
  }
  // White noise per fix: the model's own, and any added on top.
  const auto white = [&](double sigma) { return sigma > 0.0 ? sigma * n(rng) : 0.0; };
  const double ex = fixed_error_.x_m + float_error_.x + white(m_.white_sigma_m) + white(white_m_);
  const double ey = fixed_error_.y_m + float_error_.y + white(m_.white_sigma_m) + white(white_m_);
  return {ex, ey, fixed_error_.yaw_rad + white(white_heading_rad_)};
}

}  // namespace rowpilot::tracker
