// Each mode against an independent closed-form oracle: the textbook geometry of
// the turn (ICR position, wheel radii about it) rather than v + omega x r.

#include <gtest/gtest.h>

#include <cctype>
#include <ostream>
#include <string>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/steering_mode.hpp"
#include "test_profiles.hpp"

namespace rowpilot {
namespace {

constexpr double L = 0.5, W = 0.44;

struct Case {
  std::string name;
  ModeCommand command;
  WheelStates expected;  // angles and |speed|
};

// Counter-phase: ICR at (0, R1), R1 = (L/2) / tan(delta). Wheel angle
// atan((L/2) / (R1 -/+ W/2)), rear negated; rim speed V * rho_i / R1.
Case counter_phase(double V, double delta_deg) {
  const double d = deg_to_rad(delta_deg);
  const double R1 = 0.5 * L / std::tan(d);
  const double in = R1 - 0.5 * W, out = R1 + 0.5 * W;
  const double a_in = std::atan(0.5 * L / in), a_out = std::atan(0.5 * L / out);
  const double s_in = std::abs(V) * std::hypot(0.5 * L, in) / std::abs(R1);
  const double s_out = std::abs(V) * std::hypot(0.5 * L, out) / std::abs(R1);
  return {"counter_phase_" + std::to_string(static_cast<int>(delta_deg)),
          CounterPhase{V, d},
          {{{a_in, s_in}, {a_out, s_out}, {-a_in, s_in}, {-a_out, s_out}}}};
}

// Front-only Ackermann: ICR at (-L/2, R), R = L / tan(delta); front wheels
// atan(L / (R -/+ W/2)), rear straight; the body origin, at distance
// hypot(L/2, R) from the ICR, moves at V.
Case ackermann(double V, double delta_deg) {
  const double d = deg_to_rad(delta_deg);
  const double R = L / std::tan(d);
  const double omega = std::abs(V) / std::hypot(0.5 * L, R);  // magnitude
  const double in = R - 0.5 * W, out = R + 0.5 * W;
  return {"ackermann_" + std::to_string(static_cast<int>(delta_deg)),
          FrontAckermann{V, d},
          {{{std::atan(L / in), omega * std::hypot(L, in)},
            {std::atan(L / out), omega * std::hypot(L, out)},
            {0.0, omega * std::abs(in)},
            {0.0, omega * std::abs(out)}}}};
}

Case crab(double V, double crab_deg) {
  const double b = deg_to_rad(crab_deg);
  const double s = std::abs(V);
  return {"crab_" + std::to_string(static_cast<int>(crab_deg)), Crab{V, b}, {{{b, s}, {b, s}, {b, s}, {b, s}}}};
}

// Pivot: every wheel at distance hypot(L/2, W/2), perpendicular to its radius;
// with a +-60 deg range the front-left wheel points at -atan(L/W) and rolls backwards.
Case pivot(double w) {
  const double a = std::atan(L / W), s = std::abs(w) * std::hypot(0.5 * L, 0.5 * W);
  return {"pivot", Pivot{w}, {{{-a, s}, {a, s}, {a, s}, {-a, s}}}};
}

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class ClosedForm : public testing::TestWithParam<Case> {};

TEST_P(ClosedForm, MatchesTheTurnGeometry) {
  const VehicleProfile p = test::paper_prototype();
  const Case& c = GetParam();
  const IkResult r = InverseKinematics(p).solve(*to_twist(c.command, p.geometry), {});
  ASSERT_TRUE(r.ok()) << describe_failure(r, p.steering);
  for (Wheel w : kWheels) {
    EXPECT_NEAR(r.wheels[index(w)].angle_rad, c.expected[index(w)].angle_rad, 1e-12) << wheel_name(w);
    EXPECT_NEAR(std::abs(r.wheels[index(w)].speed_mps), c.expected[index(w)].speed_mps, 1e-12) << wheel_name(w);
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, ClosedForm,
                         testing::Values(counter_phase(2.778, 5), counter_phase(2.778, 15), counter_phase(2.778, 30),
                                         counter_phase(1.0, -20), counter_phase(-1.0, 12), ackermann(1.5, 10), ackermann(1.5, 40),
                                         ackermann(1.0, -25), crab(2.0, 30), crab(1.0, -45), pivot(0.8)),
                         [](const testing::TestParamInfo<Case>& param_info) {
                           std::string n = param_info.param.name + "_" + std::to_string(param_info.index);
                           for (char& ch : n) ch = std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
                           return n;
                         });

}  // namespace
}  // namespace rowpilot
