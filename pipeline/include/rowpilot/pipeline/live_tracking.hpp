#pragma once
// Closed-loop streaming: the tracker follows a plan on the robot's wheel
// odometry (the firmware's TELEMETRY: measured wheel angles and speeds,
// through forward kinematics), reset to each external pose when a pose input
// gives them, and its setpoints go to the firmware, one per send period. It is the streamer's setpoint source and, for the telemetry,
// one of its observers; the streamer calls both from its one thread.

#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "rowpilot/inputs/obstacle_input.hpp"
#include "rowpilot/inputs/pose_input.hpp"
#include "rowpilot/link/streamer.hpp"
#include "rowpilot/maps/live_obstacles.hpp"
#include "rowpilot/pipeline/progress.hpp"
#include "rowpilot/planner/trajectory.hpp"
#include "rowpilot/tracker/obstacle_guard.hpp"
#include "rowpilot/tracker/odometry.hpp"
#include "rowpilot/tracker/run.hpp"
#include "rowpilot/tracker/tracker.hpp"
#include "rowpilot/vehicle_model/firmware_units.hpp"

namespace rowpilot::pipeline {

struct LiveTrackingSummary {
  std::size_t steps = 0;
  std::size_t telemetry = 0;
  std::size_t segments_total = 0;
  std::size_t segments_done = 0;
  double cross_track_rms_m = 0.0;  // while driving, odometry against the plan
  double cross_track_max_m = 0.0;
  double end_error_m = 0.0;  // the odometry's last pose to the plan's end
  double distance_m = 0.0;
  std::size_t limited = 0;  // steps whose command the actuator envelope moved
  std::size_t stopped = 0;
  std::string last_stop_reason;
  bool finished = false;
  std::size_t fixes = 0;           // external poses used
  double max_fix_gap_s = 0.0;      // longest time without one, once the first came
  std::size_t steps_waiting = 0;   // held still, no external pose accepted yet
  std::size_t jumps_rejected = 0;  // external poses beyond the gate (inputs::PoseGateOptions)
  std::string last_jump;           // the last one's description
  // Why the source ended the run before the plan's end (empty: it did not):
  // external poses rejected too often in a row or none accepted for too
  // long, or a setpoint the wire cannot carry.
  std::string abort_reason;
  // Obstacles reported while driving (tracker/obstacle_guard.hpp): what
  // was applied, refused, held for, and every event, with its stream time.
  tracker::ObstacleCounts obstacles;
  std::vector<tracker::ObstacleEvent> obstacle_events;
  std::size_t held_steps = 0;  // steps standing (or braking to stand) for an obstacle ahead
  // Lanes of the plan driven to their end (as LaneTally counts them), and
  // why the progress file could not be written, if it could not.
  std::size_t lanes_done = 0;
  std::size_t lanes_total = 0;
  std::string progress_error;
};

class TrackingSource final : public link::SetpointSource, public link::StreamObserver {
 public:
  // The robot starts at the plan's first pose with its wheels straight; the
  // tracker steps once per send period (1 / rate_hz). Throws rowpilot::Error
  // (bad_input) for a plan that does not validate, or as tracker::make_tracker.
  // On wheel odometry alone:
  TrackingSource(const planner::Trajectory& plan, const VehicleProfile& vehicle, const tracker::TrackerConfig& config, double rate_hz);
  // With external poses too (`poses` outlives the source), which reset the
  // odometry when they pass `gate`. Nothing moves before the first one has
  // passed (the odometry starts at the plan's first pose, so the first must
  // be near it).
  TrackingSource(const planner::Trajectory& plan, const VehicleProfile& vehicle, const tracker::TrackerConfig& config, double rate_hz,
                 inputs::PoseInput& poses, const inputs::PoseGateOptions& gate = {});

  // Obstacles: reports from `input` (outliving the source) are taken at
  // each step, like those of report_obstacle; one that does not meet
  // `area` is refused. Without a call the area is the plan's samples'
  // bounding box grown by 20 m (docs/formats.md, "Obstacle input").
  void watch_obstacles(inputs::ObstacleInput* input, std::optional<maps::Polygon> area = std::nullopt);
  // Dodges obstacles in lanes where the field leaves room, before stopping
  // for them (tracker::ObstacleGuard::set_replanner; the replanner is made
  // on the plan's field, planner/replan.hpp). Without a call: stops only.
  void dodge_with(std::shared_ptr<const planner::Replanner> replanner) { guard_.set_replanner(std::move(replanner)); }
  // Keeps `progress` (progress_of the plan, or a resumed run's with the
  // lanes done before) in `path` while streaming: rewritten whole when a
  // lane is done, every second, and when the plan ends. A write that fails
  // is reported in the summary and the stream goes on.
  void keep_progress(std::filesystem::path path, FieldProgress progress);
  [[nodiscard]] const std::optional<FieldProgress>& progress() const noexcept { return progress_; }

  // An obstacle report from the program (any thread): taken at the next step.
  void report_obstacle(const maps::ObstacleReport& report);
  // Called from the streaming thread with each obstacle event as it happens
  // and the streamer's host time then (the CLI prints and logs them); the
  // summary keeps them all too, at stream time.
  void on_obstacle_event(std::function<void(double host_time_s, const tracker::ObstacleEvent&)> tell) { tell_ = std::move(tell); }

  link::SourceStep next(double t_s) override;
  [[nodiscard]] double duration_s() const noexcept override { return duration_s_; }
  void on_frame(double host_time_s, link::Direction direction, const link::protocol::Frame& frame, double stream_time_s) override;

  [[nodiscard]] LiveTrackingSummary summary() const;
  [[nodiscard]] const Pose2& pose() const noexcept { return odometry_.pose(); }
  // The odometry's path, a point every 5 cm.
  [[nodiscard]] const std::vector<Vec2>& path() const noexcept { return path_points_; }

 private:
  // An external pose, if one came: used, or rejected as a jump. False when
  // too many in a row were rejected.
  bool take_pose(double t_s);
  // Wheels stopped where they are: what is sent until the first external pose is accepted.
  link::SourceStep hold();
  // The reports received since the last step, to the guard, and its hold point to the tracker.
  void take_obstacles(double t_s);
  // The lanes the step drove to their end, and the progress file when it is due.
  void record_progress(const tracker::StepResult& r, std::size_t segment_before, double t_s);

  std::shared_ptr<const tracker::PathReference> path_;
  FirmwareUnits units_;
  tracker::PathTracker tracker_;
  tracker::WheelOdometry odometry_;
  inputs::PoseInput* poses_ = nullptr;  // none: odometry only
  inputs::PoseGateOptions gate_;
  std::optional<double> last_fix_s_;
  std::optional<double> first_step_s_;  // when the source first stepped (the silence limit counts from there)
  double distance_at_fix_m_ = 0.0;      // the odometry's distance and turn at the last accepted pose
  double turned_at_fix_rad_ = 0.0;
  std::size_t rejected_in_a_row_ = 0;
  WheelStates wheels_{};      // as the last TELEMETRY measured them
  bool from_wheels_ = false;  // the tracker has started from them
  double duration_s_;
  LiveTrackingSummary s_;
  std::vector<Vec2> path_points_;
  tracker::CrossTrackStats cross_track_;  // against odometry, while driving
  tracker::ObstacleGuard guard_;
  inputs::ObstacleInput* obstacle_input_ = nullptr;
  std::mutex reported_mutex_;  // report_obstacle may be called from another thread
  std::vector<maps::ObstacleReport> reported_;
  std::function<void(double, const tracker::ObstacleEvent&)> tell_;
  double host_minus_stream_s_ = 0.0;  // the streamer's clocks, from the last frame
  tracker::LaneTally lanes_;
  std::optional<FieldProgress> progress_;
  std::filesystem::path progress_path_;
  std::optional<double> progress_written_s_;
  std::size_t told_ = 0;  // events told so far
};

}  // namespace rowpilot::pipeline
