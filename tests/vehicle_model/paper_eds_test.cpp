// The paper's mapping (eq. (1)-(4)) against its own Table 2, and
// against the exact kinematics.

#include "rowpilot/vehicle_model/paper_eds.hpp"

#include "rowpilot/vehicle_model/eds_evaluation.hpp"

#include <gtest/gtest.h>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/vehicle_model/steering_mode.hpp"
#include "test_profiles.hpp"

namespace rowpilot {
namespace {

constexpr double kV = 2.778;  // the paper's nominal speed, m/s

class PaperEds : public testing::Test {
 protected:
  VehicleProfile p = test::paper_prototype();
};

TEST_F(PaperEds, ReproducesCase2FrontWheelsOfTable2) {
  const auto r = paper_eds(p.geometry, kV, deg_to_rad(15.0), deg_to_rad(15.0));
  ASSERT_TRUE(r);
  // Table 2, Case 2, delta = 15 deg, Sim.: 2.768 and 2.797 m/s at the front.
  // The printed equations give the larger speed to the inner (left) wheel,
  // whose eq. (2) angle is the larger one; the paper's text and table put it on
  // the outer (right) wheel. Same pair of numbers, wheels swapped.
  EXPECT_NEAR(r->wheels[index(Wheel::fl)].speed_mps, 2.797, 0.003);
  EXPECT_NEAR(r->wheels[index(Wheel::fr)].speed_mps, 2.768, 0.003);
  EXPECT_GT(r->wheels[index(Wheel::fl)].angle_rad, r->wheels[index(Wheel::fr)].angle_rad);
  EXPECT_DOUBLE_EQ(r->C1_m, 0.25);
  EXPECT_NEAR(r->R1_m, 0.25 / std::tan(deg_to_rad(15.0)), 1e-12);
}

TEST_F(PaperEds, RightTurnMirrorsLeftTurn) {
  const auto left = paper_eds(p.geometry, kV, deg_to_rad(20.0), deg_to_rad(20.0));
  const auto right = paper_eds(p.geometry, kV, deg_to_rad(-20.0), deg_to_rad(-20.0));
  ASSERT_TRUE(left && right);
  EXPECT_NEAR(left->wheels[index(Wheel::fl)].speed_mps, right->wheels[index(Wheel::fr)].speed_mps, 1e-12);
  EXPECT_NEAR(left->wheels[index(Wheel::rl)].speed_mps, right->wheels[index(Wheel::rr)].speed_mps, 1e-12);
  EXPECT_NEAR(left->wheels[index(Wheel::fl)].angle_rad, -right->wheels[index(Wheel::fr)].angle_rad, 1e-12);
}

TEST_F(PaperEds, StraightAheadEveryWheelRunsAtV) {
  const auto r = paper_eds(p.geometry, kV, 0.0, 0.0);
  ASSERT_TRUE(r);
  for (const WheelState& s : r->wheels) {
    EXPECT_EQ(s.angle_rad, 0.0);
    EXPECT_EQ(s.speed_mps, kV);
  }
  // And it is continuous there: a tiny angle gives nearly V.
  const auto tiny = paper_eds(p.geometry, kV, 1e-6, 1e-6);
  for (const WheelState& s : tiny->wheels) EXPECT_NEAR(s.speed_mps, kV, 1e-6);
}

TEST_F(PaperEds, AnglesOfEq2AreTheExactIcrAnglesButSpeedsOfEq4AreNot) {
  const InverseKinematics ik(test::with_range(90.0));
  for (double d_deg = 5.0; d_deg <= 30.0; d_deg += 5.0) {
    const double d = deg_to_rad(d_deg);
    const auto paper = paper_eds(p.geometry, kV, d, d);
    const IkResult exact = ik.solve(*to_twist(CounterPhase{kV, d}, p.geometry), {});
    ASSERT_TRUE(paper && exact.ok());
    for (Wheel w : kWheels) {
      EXPECT_NEAR(paper->wheels[index(w)].angle_rad, exact.wheels[index(w)].angle_rad, 1e-12);
    }
    // The exact inner wheel is much slower than the paper's; the paper's inner wheel is even faster than V.
    EXPECT_LT(exact.wheels[index(Wheel::fl)].speed_mps, 0.95 * paper->wheels[index(Wheel::fl)].speed_mps);
    EXPECT_GT(paper->wheels[index(Wheel::fl)].speed_mps, kV);
  }
}

TEST_F(PaperEds, GeneralAxleAnglesPlaceTheIcrWhereTheExactModelDoes) {
  const double df = deg_to_rad(20.0), dr = deg_to_rad(8.0);
  const auto r = paper_eds(p.geometry, kV, df, dr);
  const auto c = icr(*to_twist(General4ws{kV, df, dr}, p.geometry));
  ASSERT_TRUE(r && c);
  EXPECT_NEAR(0.5 * p.geometry.wheelbase_m - r->C1_m, c->x, 1e-12);  // C1 is measured from the front axle
  EXPECT_NEAR(r->R1_m, c->y, 1e-12);
  EXPECT_NEAR(r->C1_m + r->C2_m, p.geometry.wheelbase_m, 1e-15);
}

TEST_F(PaperEds, UndefinedCasesAreRefused) {
  EXPECT_FALSE(paper_eds(p.geometry, kV, deg_to_rad(10.0), 0.0));                // c infinite
  EXPECT_FALSE(paper_eds(p.geometry, kV, 0.0, deg_to_rad(10.0)));                // R1 = 0/0
  EXPECT_FALSE(paper_eds(p.geometry, kV, deg_to_rad(10.0), deg_to_rad(-10.0)));  // crab: 1 + c = 0
  EXPECT_FALSE(paper_eds(p.geometry, NAN, 0.1, 0.1));
  EXPECT_FALSE(paper_eds(p.geometry, kV, deg_to_rad(90.0), 0.1));
}

// The slip `rowpilot eds --model both` prints: the paper's rim speed against
// the exact model's for the same command, wheel by wheel. Slowly, so that no
// wheel reaches the drive limit and the exact speeds are the rigid-body ones.
TEST_F(PaperEds, SlipIsThePaperSpeedAgainstTheExactOne) {
  for (double deg = 2.0; deg <= 30.0; deg += 4.0) {
    const ModeCommand command = CounterPhase{0.5, deg_to_rad(deg)};
    const EdsEvaluation exact = evaluate_exact(command, p);
    const EdsEvaluation paper = evaluate_paper(command, p);
    ASSERT_FALSE(exact.error) << *exact.error;
    ASSERT_FALSE(paper.error) << *paper.error;
    ASSERT_DOUBLE_EQ(exact.speed_scale, 1.0);
    ASSERT_TRUE(paper.slip_vs_exact_pct);
    EXPECT_FALSE(exact.slip_vs_exact_pct);
    EXPECT_LT(exact.fk_residual_rms_mps, 1e-9);
    EXPECT_GT(paper.fk_residual_rms_mps, 0.0);
    for (Wheel w : kWheels) {
      const double e = exact.wheels[index(w)].speed_mps, q = paper.wheels[index(w)].speed_mps;
      EXPECT_NEAR(std::abs(q), e * (1.0 + (*paper.slip_vs_exact_pct)[index(w)] / 100.0), 1e-9) << wheel_name(w) << " at " << deg;
      // Both mappings steer the wheels alike (eq. 2 is the exact angle).
      EXPECT_NEAR(exact.wheels[index(w)].angle_rad, paper.wheels[index(w)].angle_rad, 1e-9) << wheel_name(w);
    }
    // Eq. (4) drives the inner (left) wheels too fast and the outer ones too slow.
    EXPECT_GT((*paper.slip_vs_exact_pct)[index(Wheel::fl)], 0.0) << deg;
    EXPECT_LT((*paper.slip_vs_exact_pct)[index(Wheel::fr)], 0.0) << deg;
  }
}

TEST_F(PaperEds, EvaluationsSayWhatTheyCannotDo) {
  const EdsEvaluation crab = evaluate_paper(Crab{1.0, deg_to_rad(30.0)}, p);
  ASSERT_TRUE(crab.error);
  EXPECT_NE(crab.error->find("counter-phase and general"), std::string::npos);
  EXPECT_FALSE(evaluate_exact(Crab{1.0, deg_to_rad(30.0)}, p).error);
  const EdsEvaluation out_of_range = evaluate_exact(Crab{1.0, deg_to_rad(70.0)}, p);
  ASSERT_TRUE(out_of_range.error);
  EXPECT_NE(out_of_range.error->find("steering range"), std::string::npos);
  EXPECT_FALSE(paper_command(Pivot{0.5}));
  const auto general = paper_command(General4ws{1.0, 0.2, 0.1});
  ASSERT_TRUE(general);
  EXPECT_DOUBLE_EQ(general->delta_rear_rad, 0.1);
  EXPECT_EQ(describe(SteeringMode::counter_phase, CounterPhase{2.778, deg_to_rad(15.0)}),
            "counter-phase, speed 2.778 m/s, delta_front 15.000 deg, delta_rear 15.000 deg");
}

}  // namespace
}  // namespace rowpilot
