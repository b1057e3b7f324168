#pragma once
// The path tracker: a trajectory's segments (reference.hpp) driven one at a
// time by a controller (controller.hpp). Each segment is driven from rest to
// rest: before it the robot stands and re-steers to the segment's first
// setting; it then drives, braking to the segment's end; a pivot turns on the
// spot to the plan's heading; the end of the plan is a stop. Every setpoint,
// in every phase, comes from the actuator envelope (envelope.hpp): a stop
// brakes the wheels and their steering as fast as the actuators allow, never
// faster.
//
// step() never throws: a pose that is not finite, or a command the
// controller cannot give, brakes to a stop and says why.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "rowpilot/tracker/controller.hpp"
#include "rowpilot/tracker/envelope.hpp"
#include "rowpilot/tracker/reference.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::tracker {

// The tracker's own gains (tracker_gain_specs() gives their ranges).
struct TrackerOptions {
  double dt_s = 0.02;                   // control period
  double min_speed_mps = 0.05;          // creep speed, so that a segment's end is reached
  double end_tolerance_m = 0.003;       // a segment ends this close to its end
  double resteer_tolerance_rad = 0.02;  // the measured wheels have re-steered when within this
  double pivot_tolerance_rad = 0.01;    // a pivot ends this close to its heading
  // From a setpoint to the wheels' speed following it: the known latency
  // and the hub motors' time constant. Braking to a segment's end starts
  // this much earlier, so that the robot stops there rather than beyond.
  double lag_s = 0.0;
};

// How to build a tracker by name: the controller, the gains (its own and the
// tracker's, by name), and what a predictive or sampling controller is told.
struct TrackerConfig {
  std::string controller = "mpc";
  Gains gains;
  double latency_s = 0.0;  // the known setpoint-to-actuator latency
  std::uint64_t seed = 1;
};

enum class TrackerPhase { resteer, drive, pivot, done };
[[nodiscard]] std::string_view to_string(TrackerPhase phase) noexcept;

struct StepResult {
  WheelStates setpoints{};  // the four wheels' angles and rim speeds, inside the envelope
  Twist2 twist{};           // the body command they realise
  TrackerPhase phase = TrackerPhase::done;
  std::size_t segment = 0;
  PathPoint reference{};  // the path at the robot
  double heading_error_rad = 0.0;
  bool limited = false;                         // the envelope moved the controller's command
  bool rigid = true;                            // false: the wheels were set one by one (no rigid twist fitted)
  std::optional<Twist2> wish;                   // the twist the envelope was asked for, if it was
  std::optional<std::string_view> stop_reason;  // set when the step had to stop the robot (a static text)
  bool held = false;                            // at the hold point (hold_at): braked, or standing
};

// Where the robot must stand until told otherwise (an obstacle ahead,
// obstacle_guard.hpp): sample `sample` of segment `segment`. At the
// segment's first sample the segment is not started (its re-steer may run).
struct HoldPoint {
  std::size_t segment = 0;
  std::size_t sample = 0;
  [[nodiscard]] bool operator==(const HoldPoint&) const noexcept = default;
};

// The deceleration the tracker brakes at, m/s^2: 90 % of the drive's
// (the larger of max_accel_mps2 and brake_decel_mps2), at the body origin on
// a straight path; the ObstacleGuard's braking distance uses the same.
[[nodiscard]] double braking_decel_mps2(const VehicleProfile& profile) noexcept;

class PathTracker {
 public:
  // Throws rowpilot::Error (bad_input) for a null path or controller or a period outside (0, 1] s.
  PathTracker(std::shared_ptr<const PathReference> path, const VehicleProfile& profile, std::unique_ptr<Controller> controller,
              const TrackerOptions& options);

  // One control step from the measured pose and the wheels as measured
  // (angles, and rim speeds from the encoders). The setpoints returned are
  // taken as sent (the envelope's next tick starts from them).
  [[nodiscard]] StepResult step(const Pose2& measured, const WheelStates& wheels) noexcept;
  // The wheels as they are before the robot drives (the robot's, not the
  // straight ones the envelope assumes): setpoints start from their angles.
  // Ignored once the setpoints have moved.
  void start_from(const WheelStates& wheels) noexcept;
  // Brakes to stand at `hold` (reached along the path from where the robot
  // is; one already behind it stops at once, as fast as the envelope
  // allows) and stands there until the hold is lifted (nullopt) or moved.
  void hold_at(std::optional<HoldPoint> hold) noexcept { hold_ = hold; }
  [[nodiscard]] const std::optional<HoldPoint>& hold() const noexcept { return hold_; }
  // Drives `path` from here on, where it agrees with the path driven:
  // samples before `first_changed` the same (a splice, planner/replan.hpp),
  // the robot's nearest sample and the segment it drives starting before
  // it. The segment, the phase, the controller's state and the setpoints
  // go on as they were: no stop, no gap. False, and nothing changed, when
  // the robot has already passed first_changed - 1 or the new path does
  // not share the segment's start.
  [[nodiscard]] bool replace_path(std::shared_ptr<const PathReference> path, std::size_t first_changed) noexcept;
  [[nodiscard]] bool finished() const noexcept { return phase_ == TrackerPhase::done; }
  [[nodiscard]] std::size_t segment() const noexcept { return k_; }
  // The sample whose span holds the robot's nearest point, as of the last step.
  [[nodiscard]] std::size_t sample() const noexcept { return hint_; }
  [[nodiscard]] TrackerPhase phase() const noexcept { return phase_; }
  [[nodiscard]] const TrackerOptions& options() const noexcept { return o_; }
  [[nodiscard]] const PathReference& path() const noexcept { return *path_; }
  [[nodiscard]] const std::shared_ptr<const PathReference>& shared_path() const noexcept { return path_; }
  [[nodiscard]] const ActuatorEnvelope& envelope() const noexcept { return envelope_; }
  [[nodiscard]] const Controller& controller() const noexcept { return *controller_; }

 private:
  void start_segment(std::size_t k) noexcept;
  void finish_segment() noexcept;
  // The phases of a step; each fills in the result.
  void resteer_step(const WheelStates& wheels, StepResult& r) noexcept;
  void pivot_step(const Pose2& measured, StepResult& r) noexcept;
  void drive_step(const Pose2& measured, const WheelStates& wheels, StepResult& r) noexcept;
  void stop(StepResult& r, std::optional<std::string_view> why = std::nullopt) const noexcept;
  // How far along segment k_ the hold point lies from the robot's nearest point, if it is in k_.
  [[nodiscard]] std::optional<double> to_hold_m(const PathPoint& at) const noexcept;

  std::shared_ptr<const PathReference> path_;
  VehicleProfile profile_;
  std::unique_ptr<Controller> controller_;
  TrackerOptions o_;
  ActuatorEnvelope envelope_;
  std::size_t k_ = 0;
  std::size_t hint_ = 0;
  TrackerPhase phase_ = TrackerPhase::resteer;
  WheelAngles resteer_target_{};
  std::optional<HoldPoint> hold_;
};

// A tracker by name (config): the controller from the table with its gains,
// the tracker's gains from the same map. Throws rowpilot::Error (bad_input)
// for an unknown controller or gain, a gain out of range, or a trajectory the
// controller cannot drive (why_not_driveable).
[[nodiscard]] PathTracker make_tracker(std::shared_ptr<const PathReference> path, const VehicleProfile& profile,
                                       const TrackerConfig& config, double dt_s);

}  // namespace rowpilot::tracker
