#pragma once
// The Trajectory: what the planner produces and the tracker and streamer
// consume. A sequence of samples along the path, each with its time, pose,
// geometry, speed and the steering mode that drives it (docs/formats.md,
// "Trajectory").
//
// Conventions: the path tangent at a sample points along crab_rad relative to
// the heading when driving forwards and opposite to it in reverse; speed_mps
// is the speed along the path (>= 0, at the body origin); curvature is
// d heading / d s (1/m, CCW is +), so the yaw rate is speed * curvature except
// in a pivot, where the body turns on the spot (speed 0, s constant) and
// yaw_rate_radps carries the rate.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rowpilot/core/geometry.hpp"
#include "rowpilot/vehicle_model/steering_mode.hpp"

namespace rowpilot::planner {

// A lane; a transition between lanes of one region (and the lane stretches a
// transition drives back along or through as a corridor); a transit from
// the start, to the end or between regions, through open headland.
enum class SegmentKind { lane, transition, transit };
enum class DrivingDirection { forward, reverse };

[[nodiscard]] std::string_view to_string(SegmentKind kind) noexcept;
[[nodiscard]] std::string_view to_string(DrivingDirection direction) noexcept;

struct TrajectorySample {
  double t_s = 0.0;
  double s_m = 0.0;  // path length so far
  double x_m = 0.0;  // field frame (local ENU)
  double y_m = 0.0;
  double heading_rad = 0.0;  // body x axis, CCW from east
  double curvature_1pm = 0.0;
  double crab_rad = 0.0;
  double speed_mps = 0.0;
  double yaw_rate_radps = 0.0;
  DrivingDirection direction = DrivingDirection::forward;
  SteeringMode mode = SteeringMode::counter_phase;
  SegmentKind kind = SegmentKind::lane;
  int lane_id = -1;  // the lane driven, or for a transition or transit the lane it leads to

  [[nodiscard]] Pose2 pose() const noexcept { return {x_m, y_m, heading_rad}; }
  // The body twist the sample asks for (body frame, at the origin).
  [[nodiscard]] Twist2 body_twist() const noexcept;
};

// How much of a trajectory is driven backwards: in lanes, in transitions,
// and the longest stretch without a forward sample between (m, by the
// samples' path length), with the time it starts.
struct ReverseStats {
  double lanes_m = 0.0;
  double transitions_m = 0.0;
  double longest_m = 0.0;
  double longest_from_s = 0.0;
};

// A lane a partial plan (plan --allow-partial) does not drive, and why.
struct SkippedLane {
  std::string lane;  // its id (maps::Lane::id)
  std::string reason;
};

struct Trajectory;
[[nodiscard]] ReverseStats reverse_stats(const Trajectory& t) noexcept;

struct Trajectory {
  std::string vehicle;  // the profile's name it was planned for
  // Set when the field came in WGS84: the local frame's origin, so outputs can go back.
  std::optional<double> origin_lat_deg;
  std::optional<double> origin_lon_deg;
  // What it was planned on, when the planner wrote it: the field's name, and
  // the lanes of its layout by index (TrajectorySample::lane_id), by id. A
  // progress file is checked against them (pipeline/progress.hpp).
  std::string field;
  std::vector<std::string> lanes;
  std::vector<TrajectorySample> samples;
  std::vector<SkippedLane> skipped_lanes;  // empty for a plan that drives every lane

  [[nodiscard]] double duration_s() const noexcept { return samples.empty() ? 0.0 : samples.back().t_s - samples.front().t_s; }
  [[nodiscard]] double length_m() const noexcept { return samples.empty() ? 0.0 : samples.back().s_m - samples.front().s_m; }
};

// The same plan without its samples: its vehicle, origin, field, lanes and
// skipped lanes (what a re-timed or spliced trajectory keeps).
[[nodiscard]] Trajectory without_samples(const Trajectory& trajectory);

// Checks what every consumer relies on: at least one sample, all values
// finite, t and s non-decreasing, speeds >= 0, headings and crab angles in
// (-pi, pi]. Throws rowpilot::Error (bad_input) naming the sample and field.
void validate(const Trajectory& trajectory);

}  // namespace rowpilot::planner
