#pragma once
// Closed-loop streaming: the tracker follows a plan on the robot's wheel
// odometry (the firmware's TELEMETRY: measured wheel angles and speeds,
// through forward kinematics), reset to each external pose when a pose input
// gives them, and its setpoints go to the firmware, one per send period. It is the streamer's setpoint source and, for the telemetry,
// one of its observers; the streamer calls both from its one thread.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "rowpilot/pipeline/pose_input.hpp"
#include "rowpilot/link/streamer.hpp"
#include "rowpilot/planner/trajectory.hpp"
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
  double end_error_m = 0.0;        // the odometry's last pose to the plan's end
  double distance_m = 0.0;
  std::size_t feedback_reduced = 0;
  std::size_t stopped = 0;
  std::string last_stop_reason;
  bool finished = false;
  std::size_t fixes = 0;      // external poses used
  double max_fix_gap_s = 0.0;  // longest time without one, once the first came
};

class TrackingSource final : public link::SetpointSource, public link::StreamObserver {
 public:
  // The robot starts at the plan's first pose with its wheels straight.
  // Throws rowpilot::Error (bad_input) for a plan that does not validate.
  // On wheel odometry alone:
  TrackingSource(const planner::Trajectory& plan, const VehicleProfile& vehicle, tracker::ControllerKind kind);
  // With external poses too (`poses` outlives the source), which reset the odometry:
  TrackingSource(const planner::Trajectory& plan, const VehicleProfile& vehicle, tracker::ControllerKind kind, PoseInput& poses);

  link::SourceStep next(double t_s) override;
  [[nodiscard]] double duration_s() const noexcept override { return duration_s_; }
  void on_frame(double host_time_s, link::Direction direction, const link::protocol::Frame& frame, double stream_time_s) override;

  [[nodiscard]] LiveTrackingSummary summary() const;
  [[nodiscard]] const Pose2& pose() const noexcept { return odometry_.pose(); }
  // The odometry's path, a point every 5 cm.
  [[nodiscard]] const std::vector<Vec2>& path() const noexcept { return path_points_; }

 private:
  tracker::PathReference path_;
  FirmwareUnits units_;
  tracker::PathTracker tracker_;
  tracker::WheelOdometry odometry_;
  PoseInput* poses_ = nullptr;  // none: odometry only
  std::optional<double> last_fix_s_;
  WheelAngles wheel_angles_{};
  double duration_s_;
  LiveTrackingSummary s_;
  std::vector<Vec2> path_points_;
  tracker::CrossTrackStats cross_track_;  // against odometry, while driving
};

}  // namespace rowpilot::pipeline
