#include "rowpilot/vehicle_model/profile_yaml.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot {
namespace {

enum class Bound { inclusive, exclusive };

struct Range {
  double min;
  double max;
  Bound min_bound = Bound::inclusive;
};

std::string describe(const Range& r) {
  return std::string(r.min_bound == Bound::inclusive ? "[" : "(") + fixed(r.min, 6) + ", " + fixed(r.max, 6) + "]";
}

// Reads one mapping of the profile, remembering which keys it consumed so that
// the rest can be reported as unknown.
class Section {
 public:
  Section(const YAML::Node& root, std::string name) : name_(std::move(name)) {
    node_ = root[name_];
    if (!node_) throw_bad_input(name_ + ": missing section");
    if (!node_.IsMap()) throw_bad_input(name_ + ": must be a mapping of fields");
  }

  // A present value: a finite number within `range`, or an error naming `field`.
  static double checked_number(const YAML::Node& value, const std::string& field, Range range) {
    if (!value.IsScalar()) throw_bad_input(field + ": must be a number");
    double x = 0.0;
    try {
      x = value.as<double>();
    } catch (const YAML::Exception&) {
      throw_bad_input(field + ": '" + value.Scalar() + "' is not a number");
    }
    if (!std::isfinite(x)) throw_bad_input(field + ": must be finite, got " + value.Scalar());
    const bool below = range.min_bound == Bound::inclusive ? x < range.min : x <= range.min;
    if (below || x > range.max) throw_bad_input(field + ": " + value.Scalar() + " is outside " + describe(range));
    return x;
  }

  double number(const std::string& key, Range range) {
    const std::string field = name_ + "." + key;
    const YAML::Node value = node_[key];
    seen_.insert(key);
    if (!value) throw_bad_input(field + ": missing");
    return checked_number(value, field, range);
  }

  // A field that may be left out: `fallback` then.
  double optional_number(const std::string& key, Range range, double fallback) {
    if (!node_[key]) {
      seen_.insert(key);
      return fallback;
    }
    return number(key, range);
  }

  std::string optional_text(const std::string& key, const std::string& fallback) {
    const std::string field = name_ + "." + key;
    const YAML::Node value = node_[key];
    seen_.insert(key);
    if (!value) return fallback;
    if (!value.IsScalar()) throw_bad_input(field + ": must be a word");
    return value.Scalar();
  }

  bool optional_flag(const std::string& key, bool fallback) {
    const std::string field = name_ + "." + key;
    const YAML::Node value = node_[key];
    seen_.insert(key);
    if (!value) return fallback;
    if (!value.IsScalar()) throw_bad_input(field + ": must be true or false");
    try {
      return value.as<bool>();
    } catch (const YAML::Exception&) {
      throw_bad_input(field + ": '" + value.Scalar() + "' is not true or false");
    }
  }

  // Four numbers, one per wheel fl, fr, rl, rr, each in range; `fallback` when left out.
  WheelArray<double> optional_per_wheel(const std::string& key, Range range, double fallback) {
    const std::string field = name_ + "." + key;
    const YAML::Node value = node_[key];
    seen_.insert(key);
    WheelArray<double> out{fallback, fallback, fallback, fallback};
    if (!value) return out;
    if (!value.IsSequence() || value.size() != 4) throw_bad_input(field + ": must be a list of four numbers, fl, fr, rl, rr");
    for (std::size_t i = 0; i < 4; ++i) out[i] = checked_number(value[i], field + "[" + std::to_string(i) + "]", range);
    return out;
  }

  int integer(const std::string& key, Range range) {
    const double x = number(key, range);
    if (x != std::floor(x)) throw_bad_input(name_ + "." + key + ": must be a whole number, got " + fixed(x, 6));
    return static_cast<int>(x);
  }

  void reject_unknown_keys() const {
    for (const auto& item : node_) {
      const auto key = item.first.as<std::string>();
      if (!seen_.contains(key)) throw_bad_input(name_ + "." + key + ": unknown field");
    }
  }

 private:
  std::string name_;
  YAML::Node node_;
  std::set<std::string> seen_;
};

constexpr Range kPositiveLength{0.0, 20.0, Bound::exclusive};

VehicleProfile parse_root(const YAML::Node& root) {
  if (!root.IsMap()) throw_bad_input("the document must be a mapping with the sections of a vehicle profile");
  static const std::set<std::string> kSections{"name",    "geometry",          "steering", "stepper",  "drive", "encoder",
                                               "control", "mode_speed_limits", "driving",  "dynamics", "gnss",  "safety"};
  for (const auto& item : root) {
    const auto key = item.first.as<std::string>();
    if (!kSections.contains(key)) throw_bad_input(key + ": unknown section");
  }

  VehicleProfile p;
  if (!root["name"] || !root["name"].IsScalar() || root["name"].Scalar().empty()) {
    throw_bad_input("name: missing (a short name for the vehicle)");
  }
  p.name = root["name"].Scalar();
  // It goes into every trajectory file (JSON) and message: text, not bytes.
  if (!valid_utf8(p.name)) throw_bad_input("name: not UTF-8 text");

  Section g(root, "geometry");
  p.geometry.wheelbase_m = g.number("wheelbase_m", kPositiveLength);
  p.geometry.track_m = g.number("track_m", kPositiveLength);
  p.geometry.wheel_radius_m = g.number("wheel_radius_m", {0.0, 2.0, Bound::exclusive});
  p.geometry.wheel_width_m = g.number("wheel_width_m", {0.0, 2.0, Bound::exclusive});
  p.geometry.footprint_length_m = g.number("footprint_length_m", kPositiveLength);
  p.geometry.footprint_width_m = g.number("footprint_width_m", kPositiveLength);
  p.geometry.ground_clearance_m = g.number("ground_clearance_m", {0.0, 5.0});
  g.reject_unknown_keys();

  Section s(root, "steering");
  p.steering.angle_min_rad = deg_to_rad(s.number("angle_min_deg", {-180.0, 0.0}));
  p.steering.angle_max_rad = deg_to_rad(s.number("angle_max_deg", {0.0, 180.0}));
  p.steering.rate_max_radps = deg_to_rad(s.number("rate_max_deg_s", {0.0, 7200.0, Bound::exclusive}));
  p.steering.accel_max_radps2 = deg_to_rad(s.number("accel_max_deg_s2", {0.0, 1.0e6, Bound::exclusive}));
  p.steering.backlash_rad = deg_to_rad(s.number("backlash_deg", {0.0, 20.0}));
  const WheelArray<double> home_deg = s.optional_per_wheel("home_offset_deg", {-360.0, 360.0}, 0.0);
  for (std::size_t i = 0; i < 4; ++i) p.steering.home_offset_rad[i] = deg_to_rad(home_deg[i]);
  s.reject_unknown_keys();

  Section st(root, "stepper");
  p.stepper.steps_per_rev = st.integer("steps_per_rev", {1.0, 100000.0});
  p.stepper.microsteps = st.integer("microsteps", {1.0, 256.0});
  p.stepper.gear_ratio = st.number("gear_ratio", {0.0, 1000.0, Bound::exclusive});
  p.stepper.max_step_rate_hz = st.number("max_step_rate_hz", {0.0, 1.0e6, Bound::exclusive});
  st.reject_unknown_keys();

  Section d(root, "drive");
  p.drive.max_speed_mps = d.number("max_speed_mps", {0.0, 50.0, Bound::exclusive});
  p.drive.max_accel_mps2 = d.number("max_accel_mps2", {0.0, 100.0, Bound::exclusive});
  p.drive.motor_time_constant_s = d.number("motor_time_constant_s", {0.0, 10.0, Bound::exclusive});
  p.drive.brake_decel_mps2 = d.optional_number("brake_decel_mps2", {0.0, 100.0, Bound::exclusive}, p.drive.max_accel_mps2);
  p.drive.driver_brake = d.optional_flag("driver_brake", false);
  d.reject_unknown_keys();

  Section e(root, "encoder");
  p.encoder.ppr = e.integer("ppr", {1.0, 1.0e6});
  p.encoder.quadrature = e.integer("quadrature", {1.0, 4.0});
  p.encoder.gear_ratio = e.number("gear_ratio", {0.0, 100.0, Bound::exclusive});
  e.reject_unknown_keys();

  Section c(root, "control");
  p.control.tick_hz = c.number("tick_hz", {0.0, 10000.0, Bound::exclusive});
  p.control.pid.kp = c.number("pid_kp", {0.0, 1.0e6});
  p.control.pid.ki = c.number("pid_ki", {0.0, 1.0e6});
  p.control.pid.kd = c.number("pid_kd", {0.0, 1.0e6});
  p.control.pid.output_limit = c.number("pid_output_limit", {0.0, 1.0, Bound::exclusive});
  c.reject_unknown_keys();

  Section m(root, "mode_speed_limits");
  constexpr Range kSpeed{0.0, 50.0, Bound::exclusive};
  p.mode_limits.counter_phase_mps = m.number("counter_phase_mps", kSpeed);
  p.mode_limits.crab_mps = m.number("crab_mps", kSpeed);
  p.mode_limits.general_4ws_mps = m.number("general_4ws_mps", kSpeed);
  p.mode_limits.front_ackermann_mps = m.number("front_ackermann_mps", kSpeed);
  p.mode_limits.pivot_yaw_rate_radps = m.number("pivot_yaw_rate_radps", {0.0, 100.0, Bound::exclusive});
  m.reject_unknown_keys();

  if (root["driving"]) {
    Section dr(root, "driving");
    p.driving.origin = "profile";
    const std::string use = dr.optional_text("reverse", to_string(p.driving.reverse));
    p.driving.reverse = reverse_use_named(use, "driving.reverse");
    p.driving.max_reverse_m = dr.optional_number("max_reverse_m", {0.0, 1000.0}, p.driving.max_reverse_m);
    p.driving.reverse_cost_s_per_m = dr.optional_number("reverse_cost_s_per_m", {0.0, 1000.0}, p.driving.reverse_cost_s_per_m);
    dr.reject_unknown_keys();
  }

  if (root["dynamics"]) {
    Section dy(root, "dynamics");
    Dynamics& q = p.dynamics;
    q.mass_kg = dy.optional_number("mass_kg", {0.0, 100000.0, Bound::exclusive}, q.mass_kg);
    q.yaw_inertia_kgm2 = dy.optional_number("yaw_inertia_kgm2", {0.0, 1.0e6, Bound::exclusive}, q.yaw_inertia_kgm2);
    q.cog_height_m = dy.optional_number("cog_height_m", {0.0, 10.0}, q.cog_height_m);
    q.cog_x_m = dy.optional_number("cog_x_m", {-10.0, 10.0}, q.cog_x_m);
    q.cog_y_m = dy.optional_number("cog_y_m", {-10.0, 10.0}, q.cog_y_m);
    q.cornering_stiffness_per_rad =
        dy.optional_number("cornering_stiffness_per_rad", {0.0, 100.0, Bound::exclusive}, q.cornering_stiffness_per_rad);
    q.longitudinal_stiffness = dy.optional_number("longitudinal_stiffness", {0.0, 100.0, Bound::exclusive}, q.longitudinal_stiffness);
    q.rolling_resistance = dy.optional_number("rolling_resistance", {0.0, 1.0}, q.rolling_resistance);
    q.drive_force_max_n = dy.optional_number("drive_force_max_n", {0.0, 1.0e6, Bound::exclusive}, q.drive_force_max_n);
    dy.reject_unknown_keys();
  }

  if (root["gnss"]) {
    Section gn(root, "gnss");
    GnssErrorModel& q = p.gnss;
    q.sigma_m = gn.optional_number("sigma_m", {0.0, 100.0}, q.sigma_m);
    q.tau_s = gn.optional_number("tau_s", {0.0, 1.0e5, Bound::exclusive}, q.tau_s);
    q.white_sigma_m = gn.optional_number("white_sigma_m", {0.0, 100.0}, q.white_sigma_m);
    q.heading_sigma_rad = deg_to_rad(gn.optional_number("heading_sigma_deg", {0.0, 45.0}, rad_to_deg(q.heading_sigma_rad)));
    q.float_sigma_m = gn.optional_number("float_sigma_m", {0.0, 100.0}, q.float_sigma_m);
    q.float_tau_s = gn.optional_number("float_tau_s", {0.0, 1.0e5, Bound::exclusive}, q.float_tau_s);
    q.fix_losses_per_hour = gn.optional_number("fix_losses_per_hour", {0.0, 3600.0}, q.fix_losses_per_hour);
    q.float_duration_s = gn.optional_number("float_duration_s", {0.0, 1.0e5, Bound::exclusive}, q.float_duration_s);
    gn.reject_unknown_keys();
  }

  if (root["safety"]) {
    Section sa(root, "safety");
    p.safety.obstacle_margin_m = sa.optional_number("obstacle_margin_m", {0.0, 10.0}, p.safety.obstacle_margin_m);
    sa.reject_unknown_keys();
  }

  validate(p);
  return p;
}

}  // namespace

VehicleProfile parse_vehicle_profile(const std::string& yaml_text, const std::string& source_name) {
  try {
    YAML::Node root;
    try {
      root = YAML::Load(yaml_text);
    } catch (const YAML::ParserException& e) {
      throw_bad_input("not valid YAML (line " + std::to_string(e.mark.line + 1) + "): " + e.msg);
    }
    return parse_root(root);
  } catch (const Error& e) {
    throw e.with_context(source_name);
  } catch (const YAML::Exception& e) {
    throw Error(ErrorKind::bad_input, source_name + ": " + e.what());
  }
}

VehicleProfile load_vehicle_profile(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(ErrorKind::bad_input, path.string() + ": cannot open vehicle profile");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw Error(ErrorKind::bad_input, path.string() + ": read error");
  return parse_vehicle_profile(text.str(), path.string());
}

}  // namespace rowpilot
