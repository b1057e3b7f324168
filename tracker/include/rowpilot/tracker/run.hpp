#pragma once
// A closed-loop run: a tracker following a trajectory on the simulator, with
// the metrics of the run and its log at the control rate.

#include <cmath>
#include <functional>
#include <optional>
#include <utility>
#include <vector>

#include "rowpilot/maps/live_obstacles.hpp"
#include "rowpilot/tracker/obstacle_guard.hpp"
#include "rowpilot/tracker/simulator.hpp"
#include "rowpilot/tracker/tracker.hpp"

namespace rowpilot::tracker {

struct RunOptions {
  double control_hz = 50.0;
  double time_limit_factor = 3.0;  // give up after this many times the plan's duration (+ 30 s)
  std::optional<Pose2> start;      // where the robot is at the start; default: the plan's first pose
  // Obstacles reported while the robot drives: called before each control
  // step with the simulated time and the robot's true pose, it returns the
  // reports that arrive then, which the tracker's ObstacleGuard takes at
  // once. Unset: none.
  std::function<std::vector<maps::ObstacleReport>(double t_s, const Pose2& pose)> obstacles;
  // The field's: obstacles that do not meet it are refused (default: plan_area).
  std::optional<maps::Polygon> boundary;
  // Dodges obstacles in lanes before stopping for them (ObstacleGuard::set_replanner); null: stops only.
  std::shared_ptr<const planner::Replanner> replanner;
};

struct RunLogRow {
  double t_s = 0.0;
  Pose2 pose{};      // true
  Pose2 measured{};  // what the controller saw
  PathPoint reference{};
  double cross_track_m = 0.0;  // true pose to the path
  double heading_error_rad = 0.0;
  WheelStates setpoints{};
  WheelStates actual{};
  TrackerPhase phase = TrackerPhase::drive;
  std::size_t segment = 0;
  bool rtk_fixed = true;  // the pose error's RTK fix held (always for white noise)
};

// The cross-track error over the steps that drive: what both the simulated
// runs (against the true pose) and the live closed loop (against odometry)
// report.
class CrossTrackStats {
 public:
  void add(double cross_track_m) { abs_m_.push_back(std::abs(cross_track_m)); }
  [[nodiscard]] std::size_t count() const noexcept { return abs_m_.size(); }
  // Each 0 without a step.
  [[nodiscard]] double rms_m() const noexcept;
  [[nodiscard]] double p95_m() const;  // the 95th percentile (nearest rank below)
  [[nodiscard]] double max_m() const noexcept;

 private:
  std::vector<double> abs_m_;
};

// Which lanes a run has driven to their end. A lane is done once the robot
// is past its last sample: a segment may drive several lanes, and the
// transitions between them, without stopping.
class LaneTally {
 public:
  explicit LaneTally(const planner::Trajectory& plan);
  // Every lane whose drive ends at or before sample `i` is done: those
  // newly done, in order.
  std::vector<int> passed(std::size_t i);
  // The lane sample `i` drives, and how far into that drive it lies (m), if it is a lane's.
  [[nodiscard]] std::optional<std::pair<int, double>> lane_at(std::size_t i) const;
  // Counts on along `plan`, a splice of the plan counted so far
  // (PathTracker::replace_path): the same lanes' drives in the same order,
  // the samples of those already passed unchanged. `plan` must outlive it.
  void follow(const planner::Trajectory& plan);
  [[nodiscard]] const std::vector<int>& done() const noexcept { return done_; }  // each once, in the order done
  [[nodiscard]] std::size_t total() const noexcept { return total_; }            // lanes the plan drives

 private:
  struct Drive {
    std::size_t first, last;  // samples
    int lane;
  };
  const planner::Trajectory* plan_;
  std::vector<Drive> drives_;  // in order
  std::size_t next_ = 0;       // the first drive not passed
  std::vector<int> done_;
  std::size_t total_ = 0;
};

struct RunMetrics {
  double cross_track_rms_m = 0.0, cross_track_p95_m = 0.0, cross_track_max_m = 0.0;
  double heading_rms_rad = 0.0;
  std::array<double, 4> wheel_speed_error_pct{};  // mean |actual - setpoint| / |setpoint| while driving
  double scrub_rms_mps = 0.0;                     // mean forward-kinematics residual while driving
  double time_s = 0.0;
  double distance_m = 0.0;
  int lanes_completed = 0;
  int lanes_total = 0;
  int limited_steps = 0;    // the envelope moved the controller's command
  int non_rigid_steps = 0;  // no rigid twist fitted the envelope: the wheels were set one by one
  int stopped_steps = 0;    // steps that returned a safe stop with a reason
  // Of the setpoints sent, over every step of the run (all phases): the
  // fastest steering rate and change of rate of any wheel, the fastest
  // change of any wheel's speed, and the steering travel (mean over the
  // four wheels of the summed |angle change|).
  double peak_steer_rate_radps = 0.0;
  double peak_steer_accel_radps2 = 0.0;
  double peak_wheel_accel_mps2 = 0.0;
  double steer_travel_rad = 0.0;
  bool finished = false;
};

// How a run with obstacles went (RunOptions::obstacles).
struct ObstacleRunReport {
  ObstacleCounts counts;
  std::vector<ObstacleEvent> events;
  // The true footprint's least clearance from any obstacle standing, over
  // the run (none: no obstacle stood), and the steps it touched one.
  std::optional<double> min_clearance_m;
  std::size_t collision_steps = 0;
  std::size_t held_steps = 0;  // steps held for an obstacle ahead
};

struct RunResult {
  RunMetrics metrics;
  ObstacleRunReport obstacles;
  std::vector<RunLogRow> log;
};

// Throws rowpilot::Error (bad_input) as make_tracker does.
[[nodiscard]] RunResult run_closed_loop(const planner::Trajectory& plan, const VehicleProfile& profile, const TrackerConfig& tracker,
                                        const SimOptions& sim, const RunOptions& options = {});

}  // namespace rowpilot::tracker
