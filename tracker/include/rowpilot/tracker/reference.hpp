#pragma once
// A trajectory prepared for tracking: its segments (stretches driven without
// stopping, in one direction; or pivots) and, within a segment, the nearest
// point to a pose with the path's heading, curvature, crab angle and speed
// there. Lookups are windowed around the last one: O(1) per control step.

#include <optional>
#include <vector>

#include "rowpilot/core/geometry.hpp"
#include "rowpilot/planner/trajectory.hpp"

namespace rowpilot::tracker {

struct Segment {
  std::size_t first = 0;  // sample indices, inclusive
  std::size_t last = 0;
  bool pivot = false;
  planner::DrivingDirection direction = planner::DrivingDirection::forward;
  SteeringMode mode = SteeringMode::counter_phase;
  double length_m = 0.0;
};

// The path at the point nearest a pose.
struct PathPoint {
  std::size_t segment = 0;
  double s_m = 0.0;          // along the segment from its start
  Vec2 point;                // on the path
  double heading_rad = 0.0;  // the planned body heading there
  double travel_rad = 0.0;   // direction of travel (heading, + crab, + pi reversing)
  double curvature_1pm = 0.0;
  double crab_rad = 0.0;  // interpolated between the samples (it moves along a crab ramp)
  double speed_mps = 0.0;
  SteeringMode mode = SteeringMode::counter_phase;  // the next sample's (a rolled joint changes it on the move)
  int lane_id = -1;
  planner::SegmentKind kind = planner::SegmentKind::lane;
  double cross_track_m = 0.0;  // signed: + when the pose is left of the travel direction
  double remaining_m = 0.0;    // to the segment's end
  std::size_t sample = 0;      // the sample whose span holds it: the next search's hint
};

class PathReference {
 public:
  // Throws rowpilot::Error (bad_input) for a trajectory that does not validate.
  explicit PathReference(planner::Trajectory trajectory);

  [[nodiscard]] const planner::Trajectory& trajectory() const noexcept { return trajectory_; }
  [[nodiscard]] const std::vector<Segment>& segments() const noexcept { return segments_; }

  // Nearest point of segment `k` to `p`, searching over a window around
  // `hint_sample` (a sample index, clamped into the segment): pass the
  // previous result's `sample`.
  [[nodiscard]] PathPoint nearest(std::size_t k, Vec2 p, std::size_t hint_sample) const noexcept;
  // How far sample `i` lies along the samples from the first (m, by their
  // positions: a pivot adds nothing); within a segment, minus the value at
  // its first sample, it is PathPoint::s_m.
  [[nodiscard]] double distance_m(std::size_t i) const noexcept { return seg_s_[i]; }
  // The point `ahead_m` further along segment k from `from` (clamped at its end).
  [[nodiscard]] PathPoint ahead(const PathPoint& from, double ahead_m) const noexcept;

 private:
  [[nodiscard]] PathPoint at(std::size_t k, std::size_t i, double f) const noexcept;
  planner::Trajectory trajectory_;
  std::vector<Segment> segments_;
  std::vector<double> seg_s_;  // per sample: distance along the samples from the first
};

}  // namespace rowpilot::tracker
