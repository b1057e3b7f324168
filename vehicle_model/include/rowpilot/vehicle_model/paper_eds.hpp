#pragma once
// The electronic differential of the paper ("Investigation of Steering Angle Influence on
// the Velocities of Four Independently Driven Wheels for a Mobile Robot",
// eq. (1) to (4)),
// implemented verbatim for comparison. It is NOT the zero-slip distribution:
// eq. (4) scales each wheel's speed by R_i * delta_i / (R_axle * delta_axle),
// and the extra angle factor nearly cancels the radius ratio. See
// docs/kinematics.md. rowpilot's default is the exact InverseKinematics.

#include <optional>

#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot {

struct PaperEdsResult {
  WheelStates wheels{};  // eq. (2) angles and eq. (4) speeds (V * ratio)
  double C1_m = 0.0;     // eq. (1): front axle line to the ICR axis
  double C2_m = 0.0;     // rear axle line to the ICR axis
  double R1_m = 0.0;     // lateral distance of the ICR from the body axis (+ left); infinite when straight
};

// V_mps: the paper's "global linear velocity"; delta_front_rad, delta_rear_rad
// in the paper's signs (delta_rear > 0 is counter-phase). The paper's eq. (4)
// names the factor omega; the values it reports (Table 2) are wheel rim speeds
// of V times the ratio, which is what this returns.
//
// nullopt where eq. (1) is undefined: non-finite input, an axle angle at or
// beyond 90 degrees, delta_rear = 0 (c infinite), c = -1 (front and rear in
// phase, i.e. crab: 1 + c = 0). With delta_front = delta_rear = 0 all wheels run
// straight at V, the limit of eq. (4).
[[nodiscard]] std::optional<PaperEdsResult> paper_eds(const Geometry& geometry, double V_mps, double delta_front_rad,
                                                      double delta_rear_rad) noexcept;

}  // namespace rowpilot
