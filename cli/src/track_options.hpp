#pragma once
// The options that track, bench and stream --closed-loop share: the
// controller and its gains (from the controller table), and the simulated
// conditions (track and bench).

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "rowpilot/tracker/controller.hpp"
#include "rowpilot/tracker/simulator.hpp"

namespace rowpilot::cli {

// --gain NAME=VALUE, repeated: the gains by name (bad_input for a malformed one).
[[nodiscard]] tracker::Gains parse_gains(const std::vector<std::string>& given);
// The --controller help text: every controller of the table.
[[nodiscard]] std::string controller_help();
// --gain's help text.
[[nodiscard]] std::string gain_help();

struct SimCli {
  double noise_m = 0.0, heading_noise_deg = 0.0, latency_ms = 0.0;
  std::string pose_error = "white", body = "tyres";
  double fix_losses_per_hour = -1.0;  // < 0: the profile's
  double mu = 0.8, side_slope_deg = 0.0, grade_deg = 0.0;
  bool perfect = false;
  std::uint64_t seed = 1;
  double rate_hz = 50.0;
  // The flags of the conditions (not --seed, --rate): given on the command line or not.
  static constexpr const char* kConditionFlags[] = {"--noise", "--heading-noise", "--latency", "--pose-error", "--fix-losses-per-hour",
                                                    "--mu",    "--side-slope",    "--grade",   "--body",       "--perfect-actuators"};
  void add_to(CLI::App* c);
  // Checked (bad_input naming the flag).
  [[nodiscard]] tracker::SimOptions options() const;
  void check_rate() const;
};

}  // namespace rowpilot::cli
