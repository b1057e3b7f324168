// Properties of the exact kinematics over thousands of seeded random commands,
// plus the edge cases: limits, flips, desaturation, rest, NaN, ICR on a wheel.

#include "rowpilot/vehicle_model/kinematics.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/vehicle_model/steering_mode.hpp"
#include "test_profiles.hpp"

namespace rowpilot {
namespace {

constexpr int kSamples = 5000;

Vec2 direction(double angle_rad) { return {std::cos(angle_rad), std::sin(angle_rad)}; }

// The wheel's velocity vector as the setpoint commands it.
Vec2 wheel_velocity(const WheelState& s) { return direction(s.angle_rad) * s.speed_mps; }

Twist2 random_twist(std::mt19937& rng, double v_max = 3.0, double w_max = 4.0) {
  std::uniform_real_distribution<double> v(-v_max, v_max), w(-w_max, w_max);
  return {v(rng), v(rng), w(rng)};
}

WheelAngles random_angles(std::mt19937& rng, double limit_rad) {
  std::uniform_real_distribution<double> a(-limit_rad, limit_rad);
  return {a(rng), a(rng), a(rng), a(rng)};
}

testing::AssertionResult rigid_body_rule_holds(const IkResult& r, const InverseKinematics& ik, double tol) {
  for (Wheel w : kWheels) {
    const Vec2 expected = r.twist.velocity_at(ik.wheel_positions()[index(w)]);
    const Vec2 got = wheel_velocity(r.wheels[index(w)]);
    if ((expected - got).norm() > tol) {
      return testing::AssertionFailure() << "wheel " << wheel_name(w) << " velocity (" << got.x << ", " << got.y << ") != v + omega x r = ("
                                         << expected.x << ", " << expected.y << ")";
    }
  }
  return testing::AssertionSuccess();
}

class ExactKinematics : public testing::Test {
 protected:
  // A full-circle steering range makes every twist feasible.
  VehicleProfile wide = test::with_range(180.0);
  VehicleProfile paper = test::paper_prototype();
  InverseKinematics ik_wide{wide};
  InverseKinematics ik_paper{paper};
  ForwardKinematics fk{wide.geometry};
  std::mt19937 rng{12345};
};

TEST_F(ExactKinematics, EveryWheelMovesWithTheRigidBody) {
  for (int i = 0; i < kSamples; ++i) {
    const Twist2 t = random_twist(rng);
    const IkResult r = ik_wide.solve(t, random_angles(rng, kPi));
    ASSERT_TRUE(r.ok());
    ASSERT_EQ(r.speed_scale, 1.0);
    ASSERT_TRUE(rigid_body_rule_holds(r, ik_wide, 1e-12)) << "sample " << i;
  }
}

TEST_F(ExactKinematics, WheelAxesMeetAtTheIcr) {
  for (int i = 0; i < kSamples; ++i) {
    const Twist2 t = random_twist(rng);
    const auto c = icr(t);
    ASSERT_TRUE(c.has_value());
    const IkResult r = ik_wide.solve(t, {});
    ASSERT_TRUE(r.ok());
    for (Wheel w : kWheels) {
      // The rolling direction is perpendicular to the ray from the ICR to the
      // contact point, i.e. the wheel's axle line passes through the ICR.
      const Vec2 ray = ik_wide.wheel_positions()[index(w)] - *c;
      if (ray.norm() < 1e-6) continue;
      ASSERT_NEAR(direction(r.wheels[index(w)].angle_rad).dot(ray) / ray.norm(), 0.0, 1e-9) << "sample " << i << " wheel " << wheel_name(w);
    }
  }
}

TEST_F(ExactKinematics, ForwardOfInverseIsTheIdentity) {
  for (int i = 0; i < kSamples; ++i) {
    const Twist2 t = random_twist(rng);
    const IkResult r = ik_wide.solve(t, random_angles(rng, kPi));
    ASSERT_TRUE(r.ok());
    const FkResult f = fk.solve(r.wheels);
    ASSERT_NEAR(f.twist.vx_mps, t.vx_mps, 1e-12);
    ASSERT_NEAR(f.twist.vy_mps, t.vy_mps, 1e-12);
    ASSERT_NEAR(f.twist.omega_radps, t.omega_radps, 1e-11);
    ASSERT_LT(f.residual_rms_mps, 1e-12);
  }
}

TEST_F(ExactKinematics, ForwardResidualMeasuresScrub) {
  // One wheel spinning 10% fast cannot belong to any rigid motion.
  IkResult r = ik_wide.solve({1.0, 0.0, 0.0}, {});
  r.wheels[index(Wheel::fl)].speed_mps *= 1.1;
  const FkResult f = fk.solve(r.wheels);
  EXPECT_GT(f.residual_rms_mps, 0.03);
  EXPECT_GT(f.residual_mps[index(Wheel::fl)], f.residual_mps[index(Wheel::rr)]);
  EXPECT_NEAR(f.twist.vx_mps, 1.025, 1e-12);  // the mean of the four rim speeds
}

TEST_F(ExactKinematics, CrabGivesEqualAnglesAndSpeeds) {
  std::uniform_real_distribution<double> speed(-3.0, 3.0), crab(-deg_to_rad(60.0), deg_to_rad(60.0));
  for (int i = 0; i < kSamples; ++i) {
    const auto t = to_twist(Crab{speed(rng), crab(rng)}, paper.geometry);
    ASSERT_TRUE(t);
    const IkResult r = ik_paper.solve(*t, {});
    ASSERT_TRUE(r.ok()) << describe_failure(r, paper.steering);
    for (Wheel w : kWheels) {
      ASSERT_NEAR(r.wheels[index(w)].angle_rad, r.wheels[0].angle_rad, 1e-12);
      ASSERT_NEAR(r.wheels[index(w)].speed_mps, r.wheels[0].speed_mps, 1e-12);
    }
  }
}

TEST_F(ExactKinematics, PivotGivesEqualSpeedsAndTangentAngles) {
  std::uniform_real_distribution<double> yaw_rate(-3.0, 3.0);
  for (int i = 0; i < kSamples; ++i) {
    const double w = yaw_rate(rng);
    const IkResult r = ik_paper.solve(*to_twist(Pivot{w}, paper.geometry), {});
    ASSERT_TRUE(r.ok()) << describe_failure(r, paper.steering);
    const double expected_speed = std::abs(w) * std::hypot(0.25, 0.22);
    for (Wheel k : kWheels) {
      const WheelState& s = r.wheels[index(k)];
      ASSERT_NEAR(std::abs(s.speed_mps), expected_speed, 1e-12);
      const Vec2 r_i = ik_paper.wheel_positions()[index(k)];
      ASSERT_NEAR(direction(s.angle_rad).dot(r_i), 0.0, 1e-12);  // tangent to the circle about the origin
    }
  }
}

TEST_F(ExactKinematics, LeftAndRightTurnsMirror) {
  // Mirroring about the body x axis: (vx, vy, w) -> (vx, -vy, -w) swaps left and right wheels and negates angles.
  const std::pair<Wheel, Wheel> mirror[] = {{Wheel::fl, Wheel::fr}, {Wheel::fr, Wheel::fl}, {Wheel::rl, Wheel::rr}, {Wheel::rr, Wheel::rl}};
  for (int i = 0; i < kSamples; ++i) {
    const Twist2 t = random_twist(rng);
    const IkResult a = ik_wide.solve(t, {});
    const IkResult b = ik_wide.solve({t.vx_mps, -t.vy_mps, -t.omega_radps}, {});
    ASSERT_TRUE(a.ok() && b.ok());
    for (auto [w, m] : mirror) {
      const Vec2 va = wheel_velocity(a.wheels[index(w)]);
      const Vec2 vb = wheel_velocity(b.wheels[index(m)]);
      ASSERT_NEAR(va.x, vb.x, 1e-12);
      ASSERT_NEAR(va.y, -vb.y, 1e-12);
    }
  }
}

TEST_F(ExactKinematics, ResultsStayInRangeOrNameTheWheelThatCannot) {
  const double lo = paper.steering.angle_min_rad, hi = paper.steering.angle_max_rad;
  const auto in_range = [&](double a) { return a >= lo - 1e-9 && a <= hi + 1e-9; };
  int feasible = 0, infeasible = 0;
  for (int i = 0; i < kSamples; ++i) {
    const Twist2 t = random_twist(rng, 1.0, 3.0);
    const WheelAngles current = random_angles(rng, deg_to_rad(60.0));
    const IkResult r = ik_paper.solve(t, current);
    if (r.ok()) {
      ++feasible;
      for (const WheelState& s : r.wheels) ASSERT_TRUE(in_range(s.angle_rad)) << s.angle_rad;
      ASSERT_TRUE(rigid_body_rule_holds(r, ik_paper, 1e-12));
    } else {
      ++infeasible;
      ASSERT_EQ(r.status, IkStatus::angle_out_of_range);
      const Vec2 v = t.velocity_at(ik_paper.wheel_positions()[index(r.failed_wheel)]);
      const double forward = std::atan2(v.y, v.x);
      ASSERT_NEAR(r.required_angle_rad, forward, 1e-12);
      ASSERT_FALSE(in_range(forward));
      ASSERT_FALSE(in_range(wrap_to_pi(forward + kPi)));
      // The safe stop: wheels keep their angles and stand still.
      for (Wheel w : kWheels) {
        ASSERT_EQ(r.wheels[index(w)].angle_rad, current[index(w)]);
        ASSERT_EQ(r.wheels[index(w)].speed_mps, 0.0);
      }
    }
  }
  // Both outcomes must actually occur for the test to mean something.
  EXPECT_GT(feasible, kSamples / 10);
  EXPECT_GT(infeasible, kSamples / 10);
}

TEST_F(ExactKinematics, ReverseFlipsByPiInsteadOfLeavingTheRange) {
  const IkResult r = ik_paper.solve({-1.0, 0.0, 0.0}, {});
  ASSERT_TRUE(r.ok());
  for (Wheel w : kWheels) {
    EXPECT_NEAR(r.wheels[index(w)].angle_rad, 0.0, 1e-12);
    EXPECT_DOUBLE_EQ(r.wheels[index(w)].speed_mps, -1.0);
    EXPECT_TRUE(r.flipped[index(w)]);
  }
  // Crab backwards-left at 150 deg: the wheels point at -30 deg and roll backwards.
  const IkResult c = ik_paper.solve(*to_twist(Crab{1.0, deg_to_rad(150.0)}, paper.geometry), {});
  ASSERT_TRUE(c.ok());
  EXPECT_NEAR(rad_to_deg(c.wheels[0].angle_rad), -30.0, 1e-9);
  EXPECT_NEAR(c.wheels[0].speed_mps, -1.0, 1e-12);
}

TEST_F(ExactKinematics, WhenBothWaysAreInRangeTheNearerAngleWins) {
  const Twist2 t = *to_twist(Crab{1.0, deg_to_rad(-10.0)}, wide.geometry);
  const IkResult keep = ik_wide.solve(t, {deg_to_rad(-5.0), 0.0, 0.0, 0.0});
  EXPECT_NEAR(rad_to_deg(keep.wheels[0].angle_rad), -10.0, 1e-9);
  EXPECT_GT(keep.wheels[0].speed_mps, 0.0);
  const IkResult flip = ik_wide.solve(t, {deg_to_rad(175.0), 0.0, 0.0, 0.0});
  EXPECT_NEAR(rad_to_deg(flip.wheels[0].angle_rad), 170.0, 1e-9);
  EXPECT_LT(flip.wheels[0].speed_mps, 0.0);
  EXPECT_TRUE(flip.flipped[0]);
  EXPECT_FALSE(flip.flipped[1]);
}

TEST_F(ExactKinematics, InfeasibleCommandIsReportedNotClipped) {
  const VehicleProfile narrow = test::with_range(30.0);
  const InverseKinematics ik(narrow);
  const IkResult r = ik.solve(*to_twist(Pivot{1.0}, narrow.geometry), {});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status, IkStatus::angle_out_of_range);
  EXPECT_EQ(r.failed_wheel, Wheel::fl);
  EXPECT_THAT(describe_failure(r, narrow.steering),
              testing::AllOf(testing::HasSubstr("wheel fl"), testing::HasSubstr("[-30.0, 30.0] deg")));
}

TEST_F(ExactKinematics, DesaturationScalesTheWholeTwistAndKeepsTheGeometry) {
  const VehicleProfile slow = test::with_range(180.0, 1.5);
  const InverseKinematics ik(slow);
  for (int i = 0; i < kSamples; ++i) {
    const Twist2 t = random_twist(rng, 5.0, 6.0);
    const IkResult r = ik.solve(t, {});
    const IkResult unlimited = ik_wide.solve(t, {});
    ASSERT_TRUE(r.ok());
    double fastest = 0.0;
    for (Wheel w : kWheels) {
      fastest = std::max(fastest, std::abs(r.wheels[index(w)].speed_mps));
      ASSERT_NEAR(r.wheels[index(w)].angle_rad, unlimited.wheels[index(w)].angle_rad, 1e-12);
    }
    ASSERT_LE(fastest, 1.5 + 1e-12);
    if (r.speed_scale < 1.0) {
      ASSERT_NEAR(fastest, 1.5, 1e-12);
      const auto c0 = icr(t), c1 = icr(r.twist);
      ASSERT_NEAR(c0->x, c1->x, 1e-9);
      ASSERT_NEAR(c0->y, c1->y, 1e-9);
    }
    ASSERT_TRUE(rigid_body_rule_holds(r, ik, 1e-12));
  }
}

TEST_F(ExactKinematics, AtRestTheWheelsKeepTheirAngles) {
  const WheelAngles current{0.1, -0.2, 0.3, -0.4};
  const IkResult r = ik_paper.solve({0.0, 0.0, 0.0}, current);
  ASSERT_TRUE(r.ok());
  for (Wheel w : kWheels) {
    EXPECT_EQ(r.wheels[index(w)].angle_rad, current[index(w)]);
    EXPECT_EQ(r.wheels[index(w)].speed_mps, 0.0);
  }
}

TEST_F(ExactKinematics, IcrOnAWheelLeavesThatWheelStillAndAngled) {
  // Pivot about the front-left contact point (0.25, 0.22): v = -omega x r_fl.
  const double w = 1.0;
  const Twist2 t{w * 0.22, -w * 0.25, w};
  const IkResult r = ik_wide.solve(t, {0.7, 0.0, 0.0, 0.0});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.wheels[index(Wheel::fl)].angle_rad, 0.7);
  EXPECT_NEAR(r.wheels[index(Wheel::fl)].speed_mps, 0.0, 1e-15);
  EXPECT_NEAR(std::abs(r.wheels[index(Wheel::rr)].speed_mps), std::hypot(0.5, 0.44), 1e-12);
}

TEST_F(ExactKinematics, NonFiniteInputGivesASafeStop) {
  const WheelAngles current{0.1, 0.2, 0.3, 0.4};
  for (const Twist2 t : {Twist2{NAN, 0, 0}, Twist2{0, INFINITY, 0}, Twist2{0, 0, NAN}}) {
    const IkResult r = ik_paper.solve(t, current);
    EXPECT_EQ(r.status, IkStatus::non_finite_input);
    for (Wheel w : kWheels) {
      EXPECT_EQ(r.wheels[index(w)].speed_mps, 0.0);
      EXPECT_EQ(r.wheels[index(w)].angle_rad, current[index(w)]);
    }
  }
  EXPECT_EQ(ik_paper.solve({1, 0, 0}, {NAN, 0, 0, 0}).status, IkStatus::non_finite_input);
}

// A finite twist whose squares overflow: scaled to the drive's limit, finite
// speeds, the direction kept; one whose wheel speeds no double holds: a safe stop.
TEST_F(ExactKinematics, AHugeFiniteTwistIsScaledNotNaN) {
  const IkResult r = ik_paper.solve({1e308, 0.0, 0.0}, {});
  ASSERT_TRUE(r.ok());
  for (const WheelState& w : r.wheels) {
    EXPECT_TRUE(std::isfinite(w.speed_mps));
    EXPECT_NEAR(std::abs(w.speed_mps), paper.drive.max_speed_mps, 1e-9);
  }
  EXPECT_EQ(ik_paper.solve({1.7e308, 0.0, 1.7e308}, {}).status, IkStatus::non_finite_input);
}

// Each mode is the constraint on the twist the architecture table gives.
TEST(SteeringModes, AreConstraintsOnTheTwist) {
  const VehicleProfile p = test::paper_prototype();
  const Geometry& g = p.geometry;
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> speed(-3.0, 3.0), angle(-1.4, 1.4);
  for (int i = 0; i < kSamples; ++i) {
    const double V = speed(rng), df = angle(rng), dr = angle(rng);
    const Twist2 cp = *to_twist(CounterPhase{V, df}, g);
    ASSERT_EQ(cp.vy_mps, 0.0);
    ASSERT_NEAR(std::atan2(cp.velocity_at({0.5 * g.wheelbase_m, 0}).y, cp.velocity_at({0.5 * g.wheelbase_m, 0}).x),
                V >= 0 ? df : wrap_to_pi(df + kPi), 1e-9);
    const Twist2 gen = *to_twist(General4ws{V, df, dr}, g);
    ASSERT_NEAR(std::hypot(gen.vx_mps, gen.vy_mps), std::abs(V), 1e-12);  // V is the body-origin speed
    const Vec2 front = gen.velocity_at({0.5 * g.wheelbase_m, 0}), rear = gen.velocity_at({-0.5 * g.wheelbase_m, 0});
    ASSERT_NEAR(front.y / front.x, std::tan(df), 1e-9);
    ASSERT_NEAR(rear.y / rear.x, std::tan(-dr), 1e-9);  // the paper's delta_rear: + is counter-phase
    const Twist2 ack = *to_twist(FrontAckermann{V, df}, g);
    ASSERT_NEAR(ack.velocity_at({-0.5 * g.wheelbase_m, 0}).y, 0.0, 1e-12);  // rear axle rolls straight
    const Twist2 crab = *to_twist(Crab{V, df}, g);
    ASSERT_EQ(crab.omega_radps, 0.0);
    const Twist2 pivot = *to_twist(Pivot{V}, g);
    ASSERT_EQ(pivot.vx_mps, 0.0);
    ASSERT_EQ(pivot.vy_mps, 0.0);
  }
  EXPECT_FALSE(to_twist(CounterPhase{1.0, 0.5 * kPi}, g));
  EXPECT_FALSE(to_twist(General4ws{1.0, 0.1, -0.5 * kPi}, g));
  EXPECT_FALSE(to_twist(Crab{NAN, 0.0}, g));
  EXPECT_EQ(mode_of(Pivot{1.0}), SteeringMode::pivot);
  for (SteeringMode m : {SteeringMode::counter_phase, SteeringMode::crab, SteeringMode::general_4ws, SteeringMode::pivot,
                         SteeringMode::front_ackermann, SteeringMode::twist}) {
    EXPECT_EQ(parse_steering_mode(to_string(m)), m);
  }
  EXPECT_FALSE(parse_steering_mode("sideways"));
}

}  // namespace
}  // namespace rowpilot
