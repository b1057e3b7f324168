#pragma once
// Path trackers: one control step turns the measured pose into four wheel
// setpoints through the exact inverse kinematics, segment by segment.
// A segment (reference.hpp) is driven from rest to rest; between segments the
// robot stops and waits until the wheels have re-steered to the next
// segment's setting (stop, re-steer, go); the end of the plan is a stop.
//
// Controllers:
//  - four_ws: heading and lateral position controlled separately, as in the
//    decoupled front/rear laws for 4WS farm robots (Lenain et al., INRAE):
//    the yaw rate is the speed times (the path's curvature, as feedforward,
//    minus k_heading times the heading error); the direction of travel is the
//    path's, turned back toward it by atan(k_lateral * cross-track error).
//    The lateral correction therefore comes from crabbing, not from turning,
//    and crab segments keep their heading.
//  - pure_pursuit and stanley: the classic laws, driving the same robot as a
//    front-only Ackermann vehicle (rear wheels straight): the baselines.
//
// step() never throws: a command no wheel setting can realise (even with
// the feedback reduced) returns a safe stop and says why.

#include <optional>
#include <string>
#include <string_view>

#include "rowpilot/tracker/reference.hpp"
#include "rowpilot/vehicle_model/capabilities.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::tracker {

enum class ControllerKind { four_ws, pure_pursuit, stanley };
[[nodiscard]] std::optional<ControllerKind> parse_controller(std::string_view name) noexcept;
[[nodiscard]] std::string_view to_string(ControllerKind k) noexcept;

struct TrackerGains {
  double k_lateral_1pm = 2.0;      // four_ws: travel direction turned by atan(k * cross-track)
  double k_heading_1pm = 2.0;      // four_ws: yaw rate per rad of heading error, per m/s of speed
  double lookahead_s = 0.8;        // pure pursuit: lookahead distance = max(min, speed * this)
  double lookahead_min_m = 0.4;
  double k_stanley = 1.5;          // stanley: cross-track gain
  double min_speed_mps = 0.05;     // creep speed so that a segment's end is reached
  double end_tolerance_m = 0.01;   // a segment ends this close to its end
  double resteer_tolerance_rad = 0.02;  // the wheels have re-steered when within this
  double pivot_tolerance_rad = 0.01;
};

enum class TrackerPhase { resteer, drive, pivot, done };

struct StepResult {
  WheelStates setpoints{};  // the four wheels' angles and rim speeds
  Twist2 twist{};           // the body command they realise
  TrackerPhase phase = TrackerPhase::done;
  std::size_t segment = 0;
  PathPoint reference{};    // the path at the robot
  double heading_error_rad = 0.0;
  bool feedback_reduced = false;  // the full correction had no wheel setting
  std::optional<std::string_view> stop_reason;  // set when the step had to stop the robot (a static text)
};

class PathTracker {
 public:
  PathTracker(const PathReference& path, const VehicleProfile& profile, ControllerKind kind, const TrackerGains& gains = {});

  // One control step from the measured pose and the wheels' present angles.
  [[nodiscard]] StepResult step(const Pose2& measured, const WheelAngles& wheel_angles) noexcept;
  [[nodiscard]] bool finished() const noexcept { return phase_ == TrackerPhase::done; }
  [[nodiscard]] std::size_t segment() const noexcept { return k_; }

 private:
  [[nodiscard]] Twist2 drive_twist(const Pose2& pose, const PathPoint& ref, double speed, double feedback) const noexcept;
  [[nodiscard]] WheelStates setting_for_segment(std::size_t k, const WheelAngles& current) const noexcept;
  void start_segment(std::size_t k) noexcept;
  void finish_segment() noexcept;
  // The three phases of a step; each fills in the result.
  void resteer_step(const WheelAngles& wheels, StepResult& r) noexcept;
  void pivot_step(const Pose2& measured, const WheelAngles& wheels, StepResult& r) noexcept;
  void drive_step(const Pose2& measured, const WheelAngles& wheels, StepResult& r) noexcept;

  const PathReference& path_;
  VehicleProfile profile_;
  ControllerKind kind_;
  TrackerGains g_;
  InverseKinematics ik_;
  Capabilities caps_;
  std::size_t k_ = 0;
  std::size_t hint_ = 0;
  TrackerPhase phase_ = TrackerPhase::resteer;
};

}  // namespace rowpilot::tracker
