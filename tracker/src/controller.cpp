#include "rowpilot/tracker/controller.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/vehicle_model/capabilities.hpp"

namespace rowpilot::tracker {

namespace {

std::string range_text(const GainSpec& s) { return "[" + compact(s.min) + ", " + compact(s.max) + "]"; }

constexpr GainSpec kTrackerGains[] = {
    {"min_speed_mps", 0.05, 0.001, 1.0, "creep speed, so that a segment's end is reached (m/s)"},
    {"end_tolerance_m", 0.003, 0.0005, 0.5, "a segment ends this close to its end (m)"},
    {"resteer_tolerance_rad", 0.02, 0.001, 0.5, "the measured wheels have re-steered when within this of the next segment's setting (rad)"},
    {"pivot_tolerance_rad", 0.01, 0.001, 0.5, "a pivot ends this close to its heading (rad)"},
};

}  // namespace

GainValues::GainValues(std::span<const GainSpec> specs, const Gains& given, std::string_view owner) {
  for (const GainSpec& s : specs) {
    double v = s.default_value;
    if (const auto it = given.find(s.name); it != given.end()) {
      v = it->second;
      if (!(std::isfinite(v) && v >= s.min && v <= s.max)) {
        throw_bad_input("gain " + std::string(s.name) + " of " + std::string(owner) + " must be in " + range_text(s) + ", not " +
                        compact(v));
      }
    }
    values_.emplace(std::string(s.name), v);
  }
}

double GainValues::operator[](std::string_view name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) throw std::out_of_range("no gain " + std::string(name));
  return it->second;
}

Controller::Controller(const ControllerSetup& setup) : profile_(setup.profile), ik_(setup.profile) {}

WheelAngles Controller::start_setting(const PathReference& path, std::size_t k, const WheelAngles& current) const {
  const Segment& g = path.segments()[k];
  const planner::TrajectorySample& s = path.trajectory().samples[std::min(g.first + 1, g.last)];
  Twist2 unit = s.body_twist();
  if (g.pivot) unit = {0.0, 0.0, s.yaw_rate_radps >= 0.0 ? 1.0 : -1.0};
  const double n = std::max({std::abs(unit.vx_mps), std::abs(unit.vy_mps), std::abs(unit.omega_radps)});
  if (n > 0.0) unit = unit.scaled(0.1 / n);
  const IkResult r = ik_.solve(unit, current);
  return r.ok() ? angles_of(r.wheels) : current;
}

ControlOutput Controller::realise(const ControlContext& c, const Twist2& twist, bool front_only) noexcept {
  const Realised r = c.envelope.realise(twist, front_only);
  ControlOutput out;
  out.wish = r.wish;
  out.setpoints = r.setpoints;
  out.twist = r.twist;
  out.limited = r.changed;
  out.rigid = r.rigid;
  return out;
}

namespace {

std::vector<const ControllerInfo*>& registry() {
#define ROWPILOT_LIST_CONTROLLER(id) &id##_controller(),
  static std::vector<const ControllerInfo*> all{ROWPILOT_CONTROLLERS(ROWPILOT_LIST_CONTROLLER)};
#undef ROWPILOT_LIST_CONTROLLER
  return all;
}

}  // namespace

std::span<const ControllerInfo* const> controllers() { return registry(); }

void register_controller(const ControllerInfo& info) {
  if (info.name.empty()) throw_bad_input("register_controller: a controller needs a name");
  if (find_controller(info.name) != nullptr) throw_bad_input("register_controller: '" + std::string(info.name) + "' is taken");
  if (info.make == nullptr) throw_bad_input("register_controller: '" + std::string(info.name) + "' has no factory");
  registry().push_back(&info);
}

const ControllerInfo* find_controller(std::string_view name) noexcept {
  for (const ControllerInfo* c : controllers()) {
    if (c->name == name) return c;
  }
  return nullptr;
}

std::string controller_names() {
  std::string out;
  const auto all = controllers();
  for (std::size_t i = 0; i < all.size(); ++i) {
    out += (i == 0 ? "" : i + 1 == all.size() ? " or " : ", ") + std::string(all[i]->name);
  }
  return out;
}

const ControllerInfo& controller_named(std::string_view name, std::string_view what) {
  if (const ControllerInfo* c = find_controller(name)) return *c;
  throw_bad_input(std::string(what) + ": '" + std::string(name) + "' is not " + controller_names());
}

std::span<const GainSpec> tracker_gain_specs() { return kTrackerGains; }

void check_gains(const Gains& given, std::span<const ControllerInfo* const> taking) {
  for (const auto& entry : given) {
    // Named, not bound: clang 14 (the linter's) cannot capture a structured binding.
    const std::string& name = entry.first;
    const double value = entry.second;
    bool known = false;
    const auto check = [&](std::span<const GainSpec> specs, std::string_view owner) {
      for (const GainSpec& s : specs) {
        if (s.name != name) continue;
        known = true;
        if (!(std::isfinite(value) && value >= s.min && value <= s.max)) {
          throw_bad_input("gain " + name + " of " + std::string(owner) + " must be in " + range_text(s) + ", not " + compact(value));
        }
      }
    };
    check(tracker_gain_specs(), "the tracker");
    for (const ControllerInfo* c : taking) check(c->gains, c->name);
    if (!known) {
      std::string owners;
      for (const ControllerInfo* c : taking) owners += (owners.empty() ? "" : ", ") + std::string(c->name);
      throw_bad_input("unknown gain '" + name + "' (not the tracker's nor one of " + owners + "'s; rowpilot controllers lists them)");
    }
  }
}

std::optional<std::string> why_not_driveable(const ControllerInfo& c, const planner::Trajectory& t, const VehicleProfile& profile) {
  if (c.can.steers_rear) return std::nullopt;
  const Capabilities caps = capabilities(profile);
  // Front-only steering turns the body about a point on the rear axle line:
  // the tightest path of the body origin is the Ackermann radius.
  const double k_max = 1.0 / caps.min_radius_ackermann_m;
  for (const planner::TrajectorySample& s : t.samples) {
    const std::string at = " (sample at t = " + fixed(s.t_s, 2) + " s)";
    if (s.mode == SteeringMode::crab || std::abs(s.crab_rad) > 1e-6) {
      return std::string(c.name) + " steers the front wheels only and cannot crab" + at;
    }
    if (s.mode == SteeringMode::pivot) return std::string(c.name) + " steers the front wheels only and cannot pivot" + at;
    if (std::abs(s.curvature_1pm) > k_max * (1.0 + 1e-6)) {
      return std::string(c.name) + " steers the front wheels only: the path turns at radius " + fixed(1.0 / std::abs(s.curvature_1pm), 3) +
             " m, tighter than its " + fixed(caps.min_radius_ackermann_m, 3) + " m" + at;
    }
  }
  return std::nullopt;
}

}  // namespace rowpilot::tracker
