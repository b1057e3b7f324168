#pragma once
// The 4WIS motion model of the planner: the primitives the robot can drive in
// a headland, what each costs in time, and what switching between them costs.
//
//  - counter-phase arcs at the tightest radius the wheel-angle limits allow
//    through the exact kinematics (capabilities.hpp), forwards and in reverse,
//    and straights (counter-phase at delta = 0);
//  - crab segments: a translation at a crab angle within the limit, heading
//    unchanged; and crab ramps, over which the crab angle moves from one
//    value to another along a smoothstep of the distance (its rate and
//    acceleration within the steering's at the crab's top speed), so that
//    the robot rolls from straight wheels into a crab and out of it, or
//    from one crab angle to another;
//  - pivot turns on the spot, where the profile allows them.
//
// As planned, every joint where the wheels must take other angles, or the
// driving direction reverses, is a stop: the robot re-steers at rest. Its
// cost is the re-steering time of the slowest wheel at the profile's
// steering rate and acceleration; each primitive is driven rest to rest with
// a trapezoidal speed profile. A plan that is to be smoothed
// (MotionLimits::rolling_joins) is costed as the smoother drives it: arcs
// and straights in one direction, and the lanes they leave and enter
// forwards, are rolled through, the wheels turning on the move; so is every
// joint in one direction where the wheels keep their angles (a crab ramp
// into or out of a crab, or from straight wheels); a reversal, a pivot or
// a joint where the wheels would jump stops the robot.

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rowpilot/core/geometry.hpp"
#include "rowpilot/planner/trajectory.hpp"
#include "rowpilot/vehicle_model/capabilities.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::planner {

// Curvatures closer than this (1/m) are one wheel setting: a radius beyond
// a kilometre, the wheels within a third of a milliradian of each other. A
// lane drawn from surveyed points starts and ends straight to within it, so
// the robot rolls into it from straight wheels without re-steering.
inline constexpr double kSameSettingCurvature_1pm = 1e-3;

enum class PrimitiveKind { arc, straight, crab, crab_ramp, pivot };

struct Primitive {
  PrimitiveKind kind = PrimitiveKind::straight;
  DrivingDirection direction = DrivingDirection::forward;
  double length_m = 0.0;       // path length (arc, straight, crab); 0 for a pivot
  double curvature_1pm = 0.0;  // arc: d heading / d s, CCW + (its sign includes the direction)
  double crab_rad = 0.0;       // crab: travel direction relative to the heading when driving forwards; a ramp's at its start
  double crab_end_rad = 0.0;   // crab ramp: the crab angle at its end
  double turn_rad = 0.0;       // pivot: heading change, CCW +

  [[nodiscard]] SteeringMode mode() const noexcept;
  // The crab angle after `u_m` along the primitive: a ramp's moves from
  // crab_rad to crab_end_rad along 3x^2 - 2x^3 of x = u / length (its rate
  // 0 at both ends, at most 1.5 (end - start) / length in the middle).
  [[nodiscard]] double crab_at(double u_m) const noexcept;
};

// The primitive whose wheel setting the robot holds at the primitive's end:
// for a crab ramp, a crab at its end angle; any other primitive itself.
[[nodiscard]] Primitive end_setting(const Primitive& p) noexcept;

// The primitive whose wheel setting drives a path point of this mode,
// direction, curvature and crab angle (length and turn unset): what the
// wheels hold, or are turning to, at a trajectory sample.
[[nodiscard]] Primitive setting_primitive(SteeringMode mode, DrivingDirection direction, double curvature_1pm, double crab_rad) noexcept;
[[nodiscard]] inline Primitive setting_primitive(const TrajectorySample& s) noexcept {
  return setting_primitive(s.mode, s.direction, s.curvature_1pm, s.crab_rad);
}

struct Maneuver {
  std::vector<Primitive> primitives;
  [[nodiscard]] double length_m() const noexcept;
  [[nodiscard]] bool empty() const noexcept { return primitives.empty(); }
};

// The longest run of consecutive primitives driven in reverse, m (a pivot
// ends a run: the robot then faces another way).
[[nodiscard]] double longest_reverse_m(const Maneuver& m) noexcept;
// The metres a maneuver drives backwards in all (pivots excluded); with
// back_leads the robot drives it with its back leading, so that the
// maneuver's forward primitives are the ones driven backwards.
[[nodiscard]] double reversed_m(const Maneuver& m, bool back_leads = false) noexcept;

// The pose after driving `u_m` along a primitive (for a pivot, u is the
// fraction of the turn in [0, 1]).
[[nodiscard]] Pose2 advance(const Pose2& from, const Primitive& p, double u) noexcept;
[[nodiscard]] Pose2 end_pose(const Pose2& from, const Maneuver& m) noexcept;

// Rest-to-rest motion over `length` at top speed `v_max` and acceleration
// `accel` (trapezoidal, or triangular when too short to reach v_max): the
// time at which position u is reached, the speed there, the whole duration.
// Lengths may be metres or radians (a pivot), speeds per second of either.
struct RestToRest {
  double length, v_max, accel;
  [[nodiscard]] double ramp() const noexcept { return std::min(0.5 * length, 0.5 * v_max * v_max / accel); }
  [[nodiscard]] double peak() const noexcept { return std::sqrt(2.0 * accel * ramp()); }
  [[nodiscard]] double duration() const noexcept { return time_at(length); }
  [[nodiscard]] double time_at(double u) const noexcept {
    const double r = ramp(), vp = peak();
    if (length <= 0.0 || vp <= 0.0) return 0.0;
    if (u <= r) return std::sqrt(2.0 * u / accel);
    const double t_ramp = vp / accel;
    if (u <= length - r) return t_ramp + (u - r) / vp;
    return 2.0 * t_ramp + (length - 2.0 * r) / vp - std::sqrt(2.0 * std::max(0.0, length - u) / accel);
  }
  [[nodiscard]] double speed_at(double u) const noexcept {
    const double r = ramp();
    if (u <= r) return std::sqrt(2.0 * accel * std::max(0.0, u));
    if (u <= length - r) return peak();
    return std::sqrt(2.0 * accel * std::max(0.0, length - u));
  }
};

struct MotionLimits {
  double max_lateral_accel_mps2 = 1.0;  // bounds the speed on arcs: v <= sqrt(a * R)
  // A cap of its own on the speed in the transitions between lanes of one
  // region (SegmentKind::transition), below which the mode's limit, the
  // lateral acceleration on arcs, the wheel speed limit and (in the
  // smoother's timing) the steering rate set it. 1 m/s by default: the
  // trackers' margin in tight turns, not the robot's limit. Under the
  // benchmark's base condition (2 cm pose noise, 50 ms latency) the reactive
  // 4ws law loses the vineyard's plan at 1.5 m/s and finishes it at 1 m/s
  // (docs/planner.md, "Motion model").
  double transition_speed_mps = 1.0;
  // The cap on transits (SegmentKind::transit: from the start, to the end
  // and between regions, through open headland). None by default: there the
  // mode's limit, the lateral acceleration, the wheel speed limit and the
  // steering rate and acceleration alone set the speed (2.8 m/s
  // counter-phase on the prototype's straights; docs/planner.md, "Motion
  // model"). The mpc tracker follows that; the 4ws law needs 1 m/s.
  std::optional<double> transit_speed_mps;
  // The plan will be smoothed: a maneuver's cost assumes the robot rolls
  // through the joints the smoother blends (MotionModel::cost).
  bool rolling_joins = false;

  // The cap on the speed in a segment of this kind (infinite: none; a lane's
  // speed is the plan's lane speed, not a limit of the motion model).
  [[nodiscard]] double speed_cap_mps(SegmentKind kind) const noexcept;
  // Throws rowpilot::Error (bad input) for a value out of its range, naming
  // it by the key `owner` + "." + member ("MotionLimits.transit_speed_mps";
  // Error::options): speeds in (0, 20] m/s, the lateral acceleration in
  // (0, 20] m/s^2.
  void validate(std::string_view owner = "MotionLimits") const;
};

class MotionModel {
 public:
  MotionModel(const VehicleProfile& profile, const MotionLimits& limits);

  [[nodiscard]] const VehicleProfile& profile() const noexcept { return profile_; }
  [[nodiscard]] const Capabilities& capabilities() const noexcept { return caps_; }
  [[nodiscard]] const MotionLimits& limits() const noexcept { return limits_; }
  // The tightest counter-phase radius, 1 mm wider so that rounding never puts a wheel past its limit.
  [[nodiscard]] double min_turning_radius_m() const noexcept { return caps_.min_radius_counter_phase_m + 1e-3; }
  [[nodiscard]] double max_crab_rad() const noexcept { return caps_.max_crab_rad; }
  [[nodiscard]] bool can_pivot() const noexcept { return caps_.can_pivot; }

  // Top speed of a primitive (m/s; rad/s for a pivot): the mode's limit, the
  // cap of the segment it is driven in (the transition speed by default), the
  // lateral acceleration on an arc, and the wheel speed limit.
  [[nodiscard]] double top_speed(const Primitive& p, SegmentKind in = SegmentKind::transition) const noexcept;
  // The model a transit is planned with: its transition cap is the transit's
  // (so its candidates are costed, and its crab ramps sized, at that speed).
  [[nodiscard]] MotionModel for_transits() const;
  // The length of a crab ramp between two crab angles that the steering
  // follows at the crab's top speed: the ramp's peak rate 1.5 d / L times
  // the speed within the rate limit, its peak acceleration 6 d / L^2 times
  // the speed squared within the acceleration limit (d = |to - from|), with
  // 10 % to spare for the sampling.
  [[nodiscard]] double crab_ramp_length_m(double from_rad, double to_rad) const noexcept;
  // A crab ramp from one crab angle to another, that long.
  [[nodiscard]] Primitive crab_ramp(double from_rad, double to_rad, DrivingDirection direction) const noexcept;
  // Rest-to-rest time of one primitive (trapezoidal profile at max_accel).
  [[nodiscard]] double drive_time_s(const Primitive& p) const noexcept;
  // The wheel angles a primitive needs (flipped as the IK chooses, nearest to `current`).
  [[nodiscard]] std::optional<WheelAngles> wheel_angles(const Primitive& p, const WheelAngles& current) const noexcept;
  // Time to re-steer from one set of wheel angles to another, at rest.
  [[nodiscard]] double resteer_time_s(const WheelAngles& from, const WheelAngles& to) const noexcept;

  // Whole maneuver from straight wheels to straight wheels (how a lane is
  // left and entered): drive times plus every re-steer at rest; nullopt when
  // a primitive has no wheel setting (beyond the limits). With rolling
  // joins, a run in one direction costs its length at each primitive's top
  // speed, plus accelerating from and braking to rest at an end that stops
  // (one leaving or entering a lane forwards on straight wheels does not),
  // plus, at each joint between arcs and straights it rolls through, a
  // quarter of the time the wheels need to turn to the next setting at rest
  // (the speed the steering rate allows there). A run goes on through every
  // joint between arcs and straights, and through every joint where the
  // wheels keep their angles (into, out of and between crab ramps); any
  // other joint, a reversal or a pivot stops the robot.
  struct Cost {
    double time_s = 0.0;
    double resteer_s = 0.0;  // of which re-steering
    int stops = 0;           // joints that stop the robot
  };
  [[nodiscard]] std::optional<Cost> cost(const Maneuver& m) const noexcept;

  // The body twist of a primitive at unit speed (1 m/s; 1 rad/s for a pivot).
  [[nodiscard]] static Twist2 unit_twist(const Primitive& p) noexcept;

 private:
  [[nodiscard]] std::optional<Cost> rolling_cost(const Maneuver& m) const noexcept;
  VehicleProfile profile_;
  Capabilities caps_;
  MotionLimits limits_;
  InverseKinematics ik_;
};

}  // namespace rowpilot::planner
