#include "rowpilot/vehicle_model/eds_evaluation.hpp"

#include <cmath>
#include <type_traits>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/vehicle_model/paper_eds.hpp"

namespace rowpilot {

const char* to_string(EdsModel model) noexcept { return model == EdsModel::exact ? "exact" : "paper"; }

std::optional<PaperCommand> paper_command(const ModeCommand& command) noexcept {
  if (const auto* c = std::get_if<CounterPhase>(&command)) return PaperCommand{c->speed_mps, c->delta_front_rad, c->delta_front_rad};
  if (const auto* g = std::get_if<General4ws>(&command)) return PaperCommand{g->speed_mps, g->delta_front_rad, g->delta_rear_rad};
  return std::nullopt;
}

EdsEvaluation evaluate_exact(const ModeCommand& command, const VehicleProfile& profile, const WheelAngles& current) {
  EdsEvaluation e;
  e.model = EdsModel::exact;
  const auto twist = to_twist(command, profile.geometry);
  if (!twist) {
    e.error = "the command has no body twist (axle angle at 90 deg or a non-finite value)";
    return e;
  }
  const IkResult r = InverseKinematics(profile).solve(*twist, current);
  if (!r.ok()) {
    e.error = describe_failure(r, profile.steering);
    return e;
  }
  e.wheels = r.wheels;
  e.twist = r.twist;
  e.speed_scale = r.speed_scale;
  e.fk_residual_rms_mps = ForwardKinematics(profile.geometry).solve(r.wheels).residual_rms_mps;
  return e;
}

EdsEvaluation evaluate_paper(const ModeCommand& command, const VehicleProfile& profile) {
  EdsEvaluation e;
  e.model = EdsModel::paper;
  const auto in = paper_command(command);
  if (!in) {
    e.error = "the paper's mapping (eq. 1-4) covers the counter-phase and general modes only";
    return e;
  }
  const auto p = paper_eds(profile.geometry, in->speed_mps, in->delta_front_rad, in->delta_rear_rad);
  if (!p) {
    e.error = "eq. (1) is undefined for this command (delta_rear = 0, delta_front = 0 with delta_rear != 0, or c = -1)";
    return e;
  }
  e.wheels = p->wheels;
  const FkResult fit = ForwardKinematics(profile.geometry).solve(p->wheels);
  e.twist = fit.twist;
  e.fk_residual_rms_mps = fit.residual_rms_mps;
  if (const auto exact_twist = to_twist(command, profile.geometry)) {
    WheelArray<double> slip{};
    for (Wheel w : kWheels) {
      const double exact = exact_twist->velocity_at(profile.geometry.wheel_position(w)).norm();
      slip[index(w)] = exact > kWheelAtRestMps ? 100.0 * (std::abs(p->wheels[index(w)].speed_mps) - exact) / exact : 0.0;
    }
    e.slip_vs_exact_pct = slip;
  }
  return e;
}

std::string describe(SteeringMode mode, const ModeCommand& command) {
  std::string s(to_string(mode));
  std::visit(
      [&](const auto& c) {
        using T = std::decay_t<decltype(c)>;
        if constexpr (requires { c.speed_mps; }) s += ", speed " + fixed(c.speed_mps, 3) + " m/s";
        if constexpr (std::is_same_v<T, CounterPhase>) {
          s += ", delta_front " + fixed(rad_to_deg(c.delta_front_rad), 3) + " deg, delta_rear " + fixed(rad_to_deg(c.delta_front_rad), 3) +
               " deg";
        } else if constexpr (std::is_same_v<T, General4ws>) {
          s += ", delta_front " + fixed(rad_to_deg(c.delta_front_rad), 3) + " deg, delta_rear " + fixed(rad_to_deg(c.delta_rear_rad), 3) +
               " deg";
        } else if constexpr (std::is_same_v<T, FrontAckermann>) {
          s += ", delta_front " + fixed(rad_to_deg(c.delta_front_rad), 3) + " deg, rear straight";
        } else if constexpr (std::is_same_v<T, Crab>) {
          s += ", crab " + fixed(rad_to_deg(c.crab_rad), 3) + " deg";
        } else if constexpr (std::is_same_v<T, Pivot>) {
          s += ", yaw rate " + fixed(c.yaw_rate_radps, 4) + " rad/s";
        } else if constexpr (std::is_same_v<T, BodyTwist>) {
          s += ", vx " + fixed(c.twist.vx_mps, 3) + " m/s, vy " + fixed(c.twist.vy_mps, 3) + " m/s, omega " +
               fixed(c.twist.omega_radps, 4) + " rad/s";
        }
      },
      command);
  return s;
}

}  // namespace rowpilot
