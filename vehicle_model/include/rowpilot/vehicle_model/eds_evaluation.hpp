#pragma once
// One steering command through both wheel-speed mappings: the exact rigid-body
// inverse kinematics (rowpilot's default) and the paper's eq. (1)-(4), with the
// slip the paper's speeds imply against the exact ones. `rowpilot eds` prints
// these; docs/kinematics.md derives them.

#include <optional>
#include <string>

#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/profile.hpp"
#include "rowpilot/vehicle_model/steering_mode.hpp"

namespace rowpilot {

enum class EdsModel { exact, paper };

[[nodiscard]] const char* to_string(EdsModel model) noexcept;

// What one mapping makes of one command.
struct EdsEvaluation {
  EdsModel model = EdsModel::exact;
  std::optional<std::string> error;  // set when the command is infeasible for this mapping
  WheelStates wheels{};
  Twist2 twist{};                                       // exact: the realised twist; paper: the least-squares fit of its setpoints
  double speed_scale = 1.0;                             // exact only: < 1 where the fastest wheel was held to the drive limit
  double fk_residual_rms_mps = 0.0;                     // how far the setpoints are from one rigid-body motion (0 = no scrub)
  std::optional<WheelArray<double>> slip_vs_exact_pct;  // paper only
};

// The paper's inputs (V, delta_front, delta_rear) of a command; its mapping
// covers counter-phase (delta_rear = delta_front) and general 4WS only.
struct PaperCommand {
  double speed_mps = 0.0;
  double delta_front_rad = 0.0;
  double delta_rear_rad = 0.0;
};
[[nodiscard]] std::optional<PaperCommand> paper_command(const ModeCommand& command) noexcept;

// The exact inverse kinematics of the command, from the present wheel angles
// (a flip prefers the nearer solution).
[[nodiscard]] EdsEvaluation evaluate_exact(const ModeCommand& command, const VehicleProfile& profile, const WheelAngles& current = {});

// The paper's mapping of the command, and its slip against the exact rim
// speed of the same command before any wheel-speed limit:
// 100 * (|v_paper| - v_exact) / v_exact per wheel (0 for a wheel at rest).
[[nodiscard]] EdsEvaluation evaluate_paper(const ModeCommand& command, const VehicleProfile& profile);

// "counter-phase, speed 2.778 m/s, delta_front 15.000 deg, delta_rear 15.000 deg":
// the mode as the user asked for it (counter-phase with its own rear angle is a
// General4ws command), then the command's values.
[[nodiscard]] std::string describe(SteeringMode mode, const ModeCommand& command);

}  // namespace rowpilot
