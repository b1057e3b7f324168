#pragma once
// The smoother: turns a planned trajectory into one the slow worm-gear
// steering can follow without stopping, then re-times it.
//
// The planner stops at every joint of its primitives to re-steer. The
// smoother joins each run of samples driven in one mode and one direction
// (a lane, or the arcs and straights of one transition between reversals)
// into one path with continuous curvature and a bounded curvature rate, by a
// Ceres least-squares problem over the run's points (cost terms in
// docs/smoother.md). Mode switches, reversals and pivots stay where they
// are: the robot stops there. A run whose smoothed path would collide, or
// leave its lane corridor, is kept as planned.
//
// The time parametrisation then gives every run a speed profile within the
// mode's speed limit, the lateral acceleration, the fastest wheel's speed
// limit and the steering-rate limit of every wheel (through the exact
// kinematics), accelerating from and braking to rest at its ends; each stop
// lasts as long as the wheels need to re-steer.

#include <array>
#include <map>
#include <string>
#include <vector>

#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/planner/motion_model.hpp"
#include "rowpilot/planner/sweep.hpp"
#include "rowpilot/planner/trajectory.hpp"

namespace rowpilot::planner {

struct SmootherWeights {
  double smoothness = 1.0;        // change of curvature between neighbouring points, 1/m
  double curvature = 100.0;       // |curvature| beyond the mode's limit, 1/m
  double curvature_rate = 1.0;    // |d curvature / ds| beyond the steering's limit, 1/m^2
  double spacing = 10.0;          // relative departure from even spacing
  double deviation = 0.1;         // distance from the planned point, m
  double clearance = 200.0;       // footprint clearance below the target
  double corridor = 200.0;        // distance from the lane centre beyond the corridor
  double start_heading = 1000.0;  // a window's start tangent off the heading held at rest, rad
};

struct SmootherOptions {
  SmootherWeights weights;
  double target_clearance_m = 0.05;  // kept beyond the checker's own margin
  double lane_speed_mps = 1.0;       // as planned (PlanOptions::lane_speed_mps)
  double spacing_m = 0.1;            // runs are resampled at this spacing before smoothing
  int max_iterations = 100;
  // The lanes' corridor half-widths by trajectory lane id (corridor_half_widths
  // of the layout's lanes): smoothed lanes keep within them. Empty: no corridor term.
  std::vector<double> corridor_half_width_m;

  // Throws rowpilot::Error (bad input) for a value out of its range, its
  // key in Error::options ("SmootherOptions::lane_speed_mps"): the lane
  // speed in (0, 20] m/s, the spacing in (0, 5] m, the clearance target in
  // [0, 1] m, the iterations in [1, 100000]. smooth calls it first.
  void validate() const;
};

// Each lane's corridor half-width, by its index (= the trajectory's lane id).
[[nodiscard]] std::vector<double> corridor_half_widths(const std::vector<maps::Lane>& lanes);

// What a trajectory demands, for the before/after report.
struct PathStats {
  double max_curvature_1pm = 0.0;        // over samples in motion
  double max_curvature_rate_1pm2 = 0.0;  // |d curvature / ds| between samples in motion
  double min_clearance_m = 0.0;          // of the footprint, by the checker
  double length_m = 0.0;
  double duration_s = 0.0;
  int stops = 0;                                  // samples at rest inside the trajectory
  std::array<double, 4> peak_steer_rate_radps{};  // per wheel fl, fr, rl, rr
  double steer_rate_limit_radps = 0.0;
  // The fastest change of any wheel's steering rate while the robot drives
  // (between the rates of consecutive intervals; next to a stop, from rest).
  double peak_steer_accel_radps2 = 0.0;
  double steer_accel_limit_radps2 = 0.0;
};
[[nodiscard]] PathStats path_stats(const Trajectory& t, const MotionModel& model, const FootprintChecker& checker);

struct SmoothResult {
  Trajectory trajectory;
  PathStats before, after;
  int runs_smoothed = 0;
  // Left as planned with nothing to smooth: straight, short, crab or pivot,
  // or a lane the steering already follows (no stop inside, its curvature
  // changing no faster than the steering at the lane speed).
  int runs_needing_none = 0;
  int runs_refused = 0;                        // left as planned because the smoothed run failed a check
  std::map<std::string, int> refused_because;  // each refusal's reason ("would collide", ...) and how many
  std::string solver;                          // Ceres' summary line, when it ran
  std::vector<std::string> notes;              // one per refused run: which, and why
};

// Never throws for a trajectory that validates; rowpilot::Error (bad_input) otherwise.
[[nodiscard]] SmoothResult smooth(const Trajectory& planned, const MotionModel& model, const FootprintChecker& checker,
                                  const SmootherOptions& options);

// The trajectory re-timed as described above (the smoother's last step; also
// usable on its own). Geometry, modes and stops are kept.
[[nodiscard]] Trajectory time_parametrize(const Trajectory& t, const MotionModel& model, double lane_speed_mps);

}  // namespace rowpilot::planner
