#pragma once
// A vehicle profile: geometry, actuator limits and firmware parameters of one
// 4WIS/4WID robot. All members are SI (metres, seconds, radians); the YAML file
// uses degrees where a name says _deg (see docs/vehicle-profile.md).

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "rowpilot/core/geometry.hpp"
#include "rowpilot/core/named.hpp"

namespace rowpilot {

// Wheel order everywhere: front-left, front-right, rear-left, rear-right.
enum class Wheel : std::uint8_t { fl = 0, fr = 1, rl = 2, rr = 3 };
inline constexpr std::array<Wheel, 4> kWheels{Wheel::fl, Wheel::fr, Wheel::rl, Wheel::rr};

template <typename T>
using WheelArray = std::array<T, 4>;

[[nodiscard]] constexpr std::size_t index(Wheel w) noexcept { return static_cast<std::size_t>(w); }
[[nodiscard]] const char* wheel_name(Wheel w) noexcept;

struct Geometry {
  double wheelbase_m = 0.0;         // L: front to rear axle
  double track_m = 0.0;             // W: left to right wheel contact points
  double wheel_radius_m = 0.0;      // R_w
  double wheel_width_m = 0.0;       // tyre width across the contact patch
  double footprint_length_m = 0.0;  // outer body rectangle, centred on the body origin
  double footprint_width_m = 0.0;
  double ground_clearance_m = 0.0;  // free height under the body between the wheels

  // Contact point of a wheel in the body frame (origin at the geometric centre).
  [[nodiscard]] constexpr Vec2 wheel_position(Wheel w) const noexcept {
    const double x = (w == Wheel::fl || w == Wheel::fr) ? 0.5 * wheelbase_m : -0.5 * wheelbase_m;
    const double y = (w == Wheel::fl || w == Wheel::rl) ? 0.5 * track_m : -0.5 * track_m;
    return {x, y};
  }
};

struct SteeringLimits {
  double angle_min_rad = 0.0;  // every wheel's steering angle lies in [min, max]; left is +
  double angle_max_rad = 0.0;
  double rate_max_radps = 0.0;  // at the wheel, after the worm gear
  double accel_max_radps2 = 0.0;
  double backlash_rad = 0.0;  // dead band of the worm gear and linkage
  // Per wheel: the angle at which its home switch's edge lies (where homing
  // puts the axis), left is +. Only used when the board has home switches.
  std::array<double, 4> home_offset_rad{};
};

struct Stepper {
  int steps_per_rev = 0;          // full steps of the motor
  int microsteps = 0;             // driver microstepping
  double gear_ratio = 0.0;        // motor turns per wheel-module turn (the 1:15 worm gear gives 15)
  double max_step_rate_hz = 0.0;  // highest (micro)step pulse rate the firmware generates
};

struct Drive {
  double max_speed_mps = 0.0;  // wheel rim speed limit
  double max_accel_mps2 = 0.0;
  double motor_time_constant_s = 0.0;  // first-order hub motor + driver response
  // How the firmware stops the wheels: braking under this deceleration (the
  // PID following a falling setpoint), or, when the drivers have a brake
  // input, cutting the drive and asserting it.
  double brake_decel_mps2 = 0.0;
  bool driver_brake = false;
};

struct Encoder {
  int ppr = 0;              // pulses per encoder revolution, per channel
  int quadrature = 0;       // edges counted per pulse: 1, 2 or 4
  double gear_ratio = 0.0;  // encoder turns per wheel turn (the 1:2 speed-up gear gives 2)
};

struct PidGains {
  double kp = 0.0;            // duty per (m/s) of speed error
  double ki = 0.0;            // duty per (m/s * s)
  double kd = 0.0;            // duty per (m/s / s)
  double output_limit = 0.0;  // |duty| <= limit, 1 = full PWM
};

struct Control {
  double tick_hz = 0.0;  // firmware wheel-speed loop rate
  PidGains pid;
};

// Planning speed limits per steering mode (measured at the body origin).
struct ModeSpeedLimits {
  double counter_phase_mps = 0.0;
  double crab_mps = 0.0;
  double general_4ws_mps = 0.0;
  double front_ackermann_mps = 0.0;
  double pivot_yaw_rate_radps = 0.0;
};

// Which way the robot may drive, as its sensors decide: a camera or LiDAR
// that looks forwards wants the lanes driven forwards and little reversing.
enum class ReverseUse {
  anywhere,     // lanes and transitions may be driven backwards
  transitions,  // lanes forwards; a transition may reverse up to max_reverse_m at a time
  never,        // no reversing at all
};
inline constexpr std::array<Named<ReverseUse>, 3> kReverseUses{{
    {"anywhere", ReverseUse::anywhere, "lanes and transitions"},
    {"transitions", ReverseUse::transitions, "lanes forwards, at most max_reverse_m at a time"},
    {"never", ReverseUse::never, ""},
}};
[[nodiscard]] const char* to_string(ReverseUse use) noexcept;
[[nodiscard]] std::optional<ReverseUse> parse_reverse_use(std::string_view name) noexcept;  // "anywhere", "transitions", "never"
// The use named `name`; else rowpilot::Error (bad input) "<what>: 'name' is
// not anywhere, transitions or never".
[[nodiscard]] ReverseUse reverse_use_named(std::string_view name, std::string_view what);

// The default, for a profile without a `driving` section: lanes forwards,
// reversing at most 3 m at a time in transitions.
struct DrivingPolicy {
  ReverseUse reverse = ReverseUse::transitions;
  double max_reverse_m = 3.0;  // with `transitions`: the longest stretch driven backwards in one go
  // When candidates are compared, each metre driven backwards (a lane
  // entered reversed counts its length) costs this many seconds: a plan
  // reverses only where that saves more time than this, and equal plans
  // are driven forwards.
  double reverse_cost_s_per_m = 1.0;
  // Where the policy came from, for reports: "default" (no `driving`
  // section), "profile", or the option that set it ("--reverse").
  std::string origin = "default";

  // The longest reverse stretch allowed, nullopt for any (0 for never).
  [[nodiscard]] std::optional<double> reverse_limit_m() const noexcept {
    if (reverse == ReverseUse::anywhere) return std::nullopt;
    return reverse == ReverseUse::never ? 0.0 : max_reverse_m;
  }
  [[nodiscard]] bool lanes_forwards() const noexcept { return reverse != ReverseUse::anywhere; }
};
// How the options that override a profile's policy are named where they
// are given, for messages: the CLI's flags by default.
struct ReverseOptionNames {
  std::string reverse = "--reverse";
  std::string max_reverse_m = "--max-reverse-m";
  std::string transitions = "--reverse transitions";  // how the use `transitions` is asked for
};
// `base` (a profile's policy) with a reverse use and a longest reverse
// stretch over it, as `rowpilot plan --reverse` and `--max-reverse-m` set
// them: a stretch alone means `transitions`, and with another use it is bad
// input, as is a stretch outside [0, 1000] m or an unknown use. The origin
// names the CLI's flags that set it (the Python API's summaries are the
// CLI's too).
[[nodiscard]] DrivingPolicy with_reverse_options(DrivingPolicy base, const std::optional<std::string>& reverse,
                                                 std::optional<double> max_reverse_m, const ReverseOptionNames& names = {});

// "anywhere", "in transitions, at most 3.0 m at a time", "never".
[[nodiscard]] std::string describe(const DrivingPolicy& d);
// describe() with the reversing cost and where the policy came from:
// "in transitions, at most 3.0 m at a time, 1.00 s per metre reversed (the default: ...)".
[[nodiscard]] std::string describe_with_origin(const DrivingPolicy& d);

// How the robot meets the ground, for the simulator's tyre model
// (docs/vehicle-profile.md, "dynamics"). Optional in the file; the defaults
// are assumed values for the paper's prototype.
struct Dynamics {
  double mass_kg = 45.0;
  double yaw_inertia_kgm2 = 3.75;  // about the vertical axis through the body origin
  double cog_height_m = 0.30;      // above the ground
  double cog_x_m = 0.0;            // ahead of the body origin (shifts the static wheel loads)
  double cog_y_m = 0.0;            // left of it
  // Tyre: lateral force per unit wheel load per radian of slip angle (linear
  // range), and longitudinal force per unit load per unit slip ratio; both
  // saturate at mu times the load (the friction circle).
  double cornering_stiffness_per_rad = 6.0;
  double longitudinal_stiffness = 10.0;
  double rolling_resistance = 0.04;  // rolling-resistance force per unit load
  double drive_force_max_n = 300.0;  // one hub motor's force at the rim, at full duty from rest
};

// The RTK-GNSS pose error (docs/vehicle-profile.md, "gnss"): a first-order
// Gauss-Markov process per axis plus white noise per fix, and an optional
// loss of fix to RTK float.
struct GnssErrorModel {
  double sigma_m = 0.012;                      // RTK fixed: stationary std of the correlated error, per axis
  double tau_s = 5.0;                          // its correlation time
  double white_sigma_m = 0.004;                // uncorrelated part, per axis, per fix
  double heading_sigma_rad = deg_to_rad(0.2);  // correlated heading error (dual antenna), stationary std
  double float_sigma_m = 0.15;                 // RTK float: stationary std of the added error
  double float_tau_s = 30.0;
  double fix_losses_per_hour = 0.0;  // mean rate of losing the fix (0: it is never lost)
  double float_duration_s = 20.0;    // mean time until the fix returns
};

// What the robot keeps from obstacles reported while it drives
// (docs/vehicle-profile.md, "safety"). Optional in the file.
struct Safety {
  // The tracker stops with its footprint at least this far from a reported
  // obstacle, and the rest of the field is replanned this far clear of it.
  double obstacle_margin_m = 0.30;
};

struct VehicleProfile {
  std::string name;
  Geometry geometry;
  SteeringLimits steering;
  Stepper stepper;
  Drive drive;
  Encoder encoder;
  Control control;
  ModeSpeedLimits mode_limits;
  DrivingPolicy driving;  // optional section; anywhere when left out
  Dynamics dynamics;      // optional section
  GnssErrorModel gnss;    // optional section
  Safety safety;          // optional section
};

// Cross-field checks that a field-by-field range check cannot make (angle range
// contains straight ahead, the footprint covers the wheels, the steering rate is
// reachable by the stepper). Throws rowpilot::Error (bad_input) naming the YAML
// fields involved.
void validate(const VehicleProfile& profile);

}  // namespace rowpilot
