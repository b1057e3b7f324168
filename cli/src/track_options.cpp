#include "track_options.hpp"

#include <cmath>
#include <cstdlib>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot::cli {

tracker::Gains parse_gains(const std::vector<std::string>& given) {
  tracker::Gains g;
  for (const std::string& item : given) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) throw_bad_input("--gain: '" + item + "' is not NAME=VALUE");
    const std::string value = item.substr(eq + 1);
    char* end = nullptr;
    const double v = std::strtod(value.c_str(), &end);
    if (value.empty() || end != value.c_str() + value.size() || !std::isfinite(v))
      throw_bad_input("--gain " + item + ": the value is not a number");
    if (!g.emplace(item.substr(0, eq), v).second) throw_bad_input("--gain " + item.substr(0, eq) + ": given twice");
  }
  return g;
}

std::string controller_help() {
  return "The path-following controller: " + tracker::controller_names() + " (rowpilot controllers describes them)";
}

std::string gain_help() {
  return "A controller's or the tracker's gain, NAME=VALUE (repeatable; rowpilot controllers lists them with ranges)";
}

void SimCli::add_to(CLI::App* c) {
  c->add_option("--noise", noise_m, "White pose noise sigma, m (with --pose-error white)")->capture_default_str();
  c->add_option("--heading-noise", heading_noise_deg, "White heading noise sigma, deg")->capture_default_str();
  c->add_option("--pose-error", pose_error, "white, or rtk: the profile's RTK model (correlated, Gauss-Markov; docs/tracker.md)")
      ->capture_default_str();
  c->add_option("--fix-losses-per-hour", fix_losses_per_hour,
                "With --pose-error rtk: mean RTK fix losses per hour (default: the profile's)");
  c->add_option("--latency", latency_ms, "Setpoint-to-actuator latency, ms (the controllers are told it)")->capture_default_str();
  c->add_option("--mu", mu, "Ground friction coefficient (dry soil 0.8, wet 0.4)")->capture_default_str();
  c->add_option("--side-slope", side_slope_deg, "The ground rises toward the field's +y by this angle, deg")->capture_default_str();
  c->add_option("--grade", grade_deg, "The ground rises toward the field's +x by this angle, deg")->capture_default_str();
  c->add_option("--body", body, "tyres (forces, slip, load transfer) or kinematic (no slip)")->capture_default_str();
  c->add_flag("--perfect-actuators", perfect, "Wheels take their setpoints at once (no step planner, PID or encoder)");
  c->add_option("--seed", seed, "Random seed (runs are reproducible)")->capture_default_str();
  c->add_option("--rate", rate_hz, "Control rate, Hz")->capture_default_str();
}

void SimCli::check_rate() const {
  if (!(rate_hz >= 1.0 && rate_hz <= 1000.0)) throw_bad_input("--rate must be in [1, 1000] Hz");
}

tracker::SimOptions SimCli::options() const {
  const auto in = [](double v, double lo, double hi, const char* name) {
    if (!(v >= lo && v <= hi))
      throw_bad_input(std::string(name) + " must be in [" + compact(lo) + ", " + compact(hi) + "], not " + compact(v));
  };
  in(noise_m, 0.0, 10.0, "--noise");
  in(heading_noise_deg, 0.0, 45.0, "--heading-noise");
  in(latency_ms, 0.0, 2000.0, "--latency");
  in(mu, 0.05, 2.0, "--mu");
  in(side_slope_deg, -30.0, 30.0, "--side-slope");
  in(grade_deg, -30.0, 30.0, "--grade");
  check_rate();
  tracker::SimOptions o;
  if (pose_error == "white")
    o.pose_error = tracker::PoseErrorKind::white;
  else if (pose_error == "rtk")
    o.pose_error = tracker::PoseErrorKind::rtk;
  else
    throw_bad_input("--pose-error: '" + pose_error + "' is not white or rtk");
  if (body == "tyres")
    o.body = tracker::BodyModel::tyres;
  else if (body == "kinematic")
    o.body = tracker::BodyModel::kinematic;
  else
    throw_bad_input("--body: '" + body + "' is not tyres or kinematic");
  if (fix_losses_per_hour >= 0.0) {
    in(fix_losses_per_hour, 0.0, 3600.0, "--fix-losses-per-hour");
    if (o.pose_error != tracker::PoseErrorKind::rtk) throw_bad_input("--fix-losses-per-hour applies to --pose-error rtk");
    o.fix_losses_per_hour = fix_losses_per_hour;
  }
  o.pose_noise_m = noise_m;
  o.heading_noise_rad = deg_to_rad(heading_noise_deg);
  o.latency_s = latency_ms / 1000.0;
  o.mu = mu;
  o.side_slope_rad = deg_to_rad(side_slope_deg);
  o.grade_rad = deg_to_rad(grade_deg);
  o.perfect_actuators = perfect;
  o.seed = seed;
  return o;
}

}  // namespace rowpilot::cli
