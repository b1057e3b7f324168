#pragma once
// Path-following controllers behind one interface, and the table of them.
//
// A controller drives one segment of a trajectory (reference.hpp) at a time:
// PathTracker (tracker.hpp) runs the segment state machine (re-steer at rest,
// drive, pivot, end) and asks the controller for two things: the wheel
// setting a segment starts from, and, each control tick while driving, the
// wheel setpoints from the measured pose, the path at the robot and the
// actuator envelope (envelope.hpp: where the wheels are and where they can
// be at the next tick). Setpoints come from the envelope, so they are within
// the steering's rate and acceleration and the drive's limits by design.
//
// Adding a controller: one file in tracker/src/controllers/ that defines
// `const ControllerInfo& <name>_controller()` (its name, what it can drive,
// its gains with ranges and defaults, and a factory), and one line in
// ROWPILOT_CONTROLLERS below; or, in a program of its own that links
// rowpilot, its file and one register_controller call. The CLI (track, bench, stream --closed-loop,
// controllers), the Python package and the bench list controllers and gains
// from this table (docs/tracker.md, "Adding a controller").

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "rowpilot/planner/trajectory.hpp"
#include "rowpilot/tracker/envelope.hpp"
#include "rowpilot/tracker/reference.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::tracker {

// One tunable number: its name (with its unit), default and allowed range (inclusive).
struct GainSpec {
  std::string_view name;
  double default_value = 0.0;
  double min = 0.0;
  double max = 0.0;
  std::string_view help;
};

// Gains by name as a user gives them (CLI --gain NAME=VALUE, Python gains={...}).
using Gains = std::map<std::string, double, std::less<>>;

// Every gain of `specs` with its value: the given one or the default.
class GainValues {
 public:
  GainValues() = default;
  // Throws rowpilot::Error (bad_input) for a given value out of its range (naming `owner`).
  GainValues(std::span<const GainSpec> specs, const Gains& given, std::string_view owner);
  // The value of a gain of the specs; throws std::out_of_range for another name (a programming error).
  [[nodiscard]] double operator[](std::string_view name) const;
  [[nodiscard]] const Gains& all() const noexcept { return values_; }

 private:
  Gains values_;
};

// What a controller can drive. The tracker drives pivots itself (at rest
// between segments), so a controller that cannot steer the rear wheels
// cannot take plans with pivots either.
struct DriveCapability {
  bool steers_rear = true;  // false: front-only Ackermann, rear wheels straight
};

// Everything a controller is made with.
struct ControllerSetup {
  VehicleProfile profile;
  double dt_s = 0.02;      // control period
  double latency_s = 0.0;  // setpoint-to-actuator latency the controller may predict through
  std::uint64_t seed = 1;  // for sampling controllers (deterministic per seed)
  GainValues gains;        // the controller's own gains, resolved
};

// One control tick while driving a segment.
struct ControlContext {
  const PathReference& path;
  std::size_t segment = 0;
  Pose2 measured{};        // the pose the controller sees
  PathPoint reference{};   // the path nearest it on the segment
  double speed_mps = 0.0;  // the speed to drive at now (the plan's, braking to the segment's end, >= a creep)
  double direction = 1.0;  // +1 forwards, -1 reversing
  WheelStates wheels{};    // as measured: angles, and rim speeds from the encoders
  const ActuatorEnvelope& envelope;
};

struct ControlOutput {
  WheelStates setpoints{};                      // from the envelope
  std::optional<Twist2> wish;                   // the twist the envelope was asked to realise, if it was
  Twist2 twist{};                               // the body twist they realise
  bool limited = false;                         // the envelope moved the controller's wish
  bool rigid = true;                            // false: no rigid twist fitted the envelope (Realised::rigid)
  std::optional<std::string_view> stop_reason;  // the controller had to stop the robot (a static text)
};

class Controller {
 public:
  explicit Controller(const ControllerSetup& setup);
  virtual ~Controller() = default;
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  [[nodiscard]] virtual std::string_view name() const noexcept = 0;
  // The wheel angles to re-steer to, at rest, before driving segment k:
  // by default the plan's own setting at its start.
  [[nodiscard]] virtual WheelAngles start_setting(const PathReference& path, std::size_t k, const WheelAngles& current) const;
  // Segment k starts driving (after its re-steer): reset any state.
  virtual void begin_segment(const PathReference& /*path*/, std::size_t /*k*/) {}
  // One control tick. Never throws.
  [[nodiscard]] virtual ControlOutput drive(const ControlContext& c) noexcept = 0;

 protected:
  // Setpoints for a body twist, through the envelope.
  [[nodiscard]] static ControlOutput realise(const ControlContext& c, const Twist2& twist, bool front_only = false) noexcept;
  [[nodiscard]] const VehicleProfile& profile() const noexcept { return profile_; }
  [[nodiscard]] const InverseKinematics& ik() const noexcept { return ik_; }

 private:
  VehicleProfile profile_;
  InverseKinematics ik_;
};

struct ControllerInfo {
  std::string_view name;     // as the CLI and Python take it: "4ws"
  std::string_view label;    // how reports describe it: "decoupled 4WS law (rowpilot)"
  std::string_view summary;  // one line: what it does
  DriveCapability can;
  std::span<const GainSpec> gains;
  std::unique_ptr<Controller> (*make)(const ControllerSetup&);
};

// The registration list: one line per controller, in the order reports give them.
#define ROWPILOT_CONTROLLERS(X) \
  X(four_ws)                    \
  X(mpc)                        \
  X(pure_pursuit_4ws)           \
  X(mppi_omni)                  \
  X(pure_pursuit)               \
  X(stanley)

#define ROWPILOT_DECLARE_CONTROLLER(id) const ControllerInfo& id##_controller();
ROWPILOT_CONTROLLERS(ROWPILOT_DECLARE_CONTROLLER)
#undef ROWPILOT_DECLARE_CONTROLLER

// Every controller, in the registration order: ROWPILOT_CONTROLLERS', then
// those registered. The span holds until the next register_controller.
[[nodiscard]] std::span<const ControllerInfo* const> controllers();
// Adds a controller of a program's own after the built-in ones: from then on
// the tracker, the benchmark suite, the gain checks and the listings take it
// as they take those. Register before tracking starts (it is not safe
// against lookups on other threads); `info` must outlive every use. Throws
// rowpilot::Error (bad_input) for an empty name, a name already taken or no
// factory.
void register_controller(const ControllerInfo& info);
// nullptr for an unknown name.
[[nodiscard]] const ControllerInfo* find_controller(std::string_view name) noexcept;
// The named controller; throws rowpilot::Error (bad_input) for an unknown
// name, naming `what` ("--controller") and listing the known ones.
[[nodiscard]] const ControllerInfo& controller_named(std::string_view name, std::string_view what);
// "4ws, mpc, ..., or stanley"
[[nodiscard]] std::string controller_names();

// The gains every controller shares: the tracker's own (creep speed, end and
// re-steer tolerances).
[[nodiscard]] std::span<const GainSpec> tracker_gain_specs();
// Checks given gains against the controllers that will take them: each name
// is the tracker's or one of theirs, each value within its range. Throws
// rowpilot::Error (bad_input) naming the gain.
void check_gains(const Gains& given, std::span<const ControllerInfo* const> taking);

// Why `controller` cannot drive `trajectory` with `profile` (a crab or pivot
// segment for a front-steered controller; a turn tighter than front-only
// steering allows), or nullopt.
[[nodiscard]] std::optional<std::string> why_not_driveable(const ControllerInfo& controller, const planner::Trajectory& trajectory,
                                                           const VehicleProfile& profile);

}  // namespace rowpilot::tracker
