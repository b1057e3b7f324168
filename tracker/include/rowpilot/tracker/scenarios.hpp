#pragma once
// The path-following scenario suite and the paper's bench experiment.

#include <string>
#include <vector>

#include "rowpilot/planner/trajectory.hpp"
#include "rowpilot/tracker/run.hpp"
#include "rowpilot/tracker/setpoints.hpp"
#include "rowpilot/vehicle_model/paper_profiles.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::tracker {

struct Scenario {
  std::string name;
  planner::Trajectory plan;
  bool turning = true;  // it turns or shifts sideways (not a straight lane)
};

// straight lane (20 m), curved row (R = 10 m, 20 m), headland U-turn between
// lanes 2.4 m apart (its arcs 25 % wider than the tightest turn, as plans
// that are smoothed plan them), crab shift to the adjacent lane entered in reverse, and
// an S-curve weave whose amplitude grows like the paper's Case 3; at up to
// speed_mps in lanes and transitions, timed by the smoother's time
// parametrisation (which slows the turns to their lateral-acceleration and
// steering-rate limits). Throws rowpilot::Error (bad_input) for a speed
// outside (0, the drive's limit].
[[nodiscard]] std::vector<Scenario> default_scenarios(const VehicleProfile& profile, double speed_mps = 1.0);

// The paper's bench: wheels off the ground, the Case's steering profile at
// V = 2.778 m/s in counter-phase, setpoints from the exact kinematics or the
// paper's eq. (4) at 50 Hz, into the simulated wheel loops (PID, motor,
// encoder). For each Table 2 sample: the reference and the simulated wheel
// speeds, and the loops' tracking error against their reference; and for
// each case and mapping the whole run over time (the paper's Fig. 8-10).
struct PaperBenchRow {
  PaperCase c;
  double t_s;
  double delta_deg;
  EdsMapping mapping;
  std::array<double, 4> reference_mps;  // the setpoints
  std::array<double, 4> simulated_mps;  // the wheel loops' speed (encoder, averaged over 0.1 s)
  double max_error_pct;                 // of the four, |sim - ref| / ref
};
struct PaperBenchTrace {
  PaperCase c;
  EdsMapping mapping;
  std::vector<double> t_s;                           // every 20 ms over the case's duration
  std::vector<std::array<double, 4>> reference_mps;  // the setpoints at t
  std::vector<std::array<double, 4>> measured_mps;   // the loops' encoder speeds at t
};
struct PaperBench {
  std::vector<PaperBenchRow> rows;
  std::vector<PaperBenchTrace> traces;
};
[[nodiscard]] PaperBench paper_bench(const VehicleProfile& profile, std::uint64_t seed = 1);

}  // namespace rowpilot::tracker
