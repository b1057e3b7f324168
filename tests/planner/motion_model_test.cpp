// The motion model against an independent oracle: advance() must agree with
// integrating the primitive's own body twist; costs and wheel settings follow
// the profile's limits.

#include "rowpilot/planner/motion_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rowpilot/core/angles.hpp"
#include "support/test_data.hpp"

namespace rowpilot::planner {
namespace {

// Euler integration of the body twist in the field frame, 1e5 steps (a
// crab ramp's twist at each step's crab angle).
Pose2 integrate(const Pose2& from, const Primitive& p) {
  const double total = p.kind == PrimitiveKind::pivot ? std::abs(p.turn_rad) : p.length_m;
  const int n = 100000;
  const double dt = total / n;
  double x = from.x_m, y = from.y_m, h = from.yaw_rad;
  for (int i = 0; i < n; ++i) {
    Primitive at = p;
    if (p.kind == PrimitiveKind::crab_ramp) at.crab_rad = p.crab_at((i + 0.5) * dt);
    const Twist2 tw = MotionModel::unit_twist(at);
    const double hm = h + 0.5 * dt * tw.omega_radps;  // midpoint rule
    x += dt * (tw.vx_mps * std::cos(hm) - tw.vy_mps * std::sin(hm));
    y += dt * (tw.vx_mps * std::sin(hm) + tw.vy_mps * std::cos(hm));
    h += dt * tw.omega_radps;
  }
  return {x, y, wrap_to_pi(h)};
}

TEST(MotionModel, AdvanceAgreesWithIntegratingTheTwist) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 250; ++k) {
    Primitive p;
    p.kind = static_cast<PrimitiveKind>(k % 5);
    p.direction = k % 10 < 5 ? DrivingDirection::forward : DrivingDirection::reverse;
    p.length_m = p.kind == PrimitiveKind::pivot ? 0.0 : 0.1 + 3.0 * std::abs(u(rng));
    if (p.kind == PrimitiveKind::arc) p.curvature_1pm = 2.5 * u(rng);
    if (p.kind == PrimitiveKind::crab || p.kind == PrimitiveKind::crab_ramp) p.crab_rad = 1.0 * u(rng);
    if (p.kind == PrimitiveKind::crab_ramp) p.crab_end_rad = 1.0 * u(rng);
    if (p.kind == PrimitiveKind::pivot) p.turn_rad = 3.0 * u(rng);
    const Pose2 from{5 * u(rng), 5 * u(rng), kPi * u(rng)};
    const Pose2 a = advance(from, p, p.kind == PrimitiveKind::pivot ? 1.0 : p.length_m);
    const Pose2 b = integrate(from, p);
    EXPECT_NEAR(a.x_m, b.x_m, 1e-6) << k;
    EXPECT_NEAR(a.y_m, b.y_m, 1e-6) << k;
    EXPECT_NEAR(angle_diff(a.yaw_rad, b.yaw_rad), 0.0, 1e-6) << k;
  }
}

TEST(MotionModel, TheTightestArcIsFeasibleAndATighterOneIsNot) {
  const MotionModel m(test::paper_prototype(), {});
  // Through the exact kinematics: 0.364 m for the prototype's +-60 deg wheels, not Ackermann's 0.567 m.
  EXPECT_NEAR(m.min_turning_radius_m(), 0.365, 0.002);
  Primitive arc;
  arc.kind = PrimitiveKind::arc;
  arc.curvature_1pm = 1.0 / m.min_turning_radius_m();
  EXPECT_TRUE(m.wheel_angles(arc, {}).has_value());
  arc.direction = DrivingDirection::reverse;
  arc.curvature_1pm = -arc.curvature_1pm;
  EXPECT_TRUE(m.wheel_angles(arc, {}).has_value());
  arc.curvature_1pm = 1.1 / m.capabilities().min_radius_counter_phase_m;
  EXPECT_FALSE(m.wheel_angles(arc, {}).has_value());
  Primitive crab;
  crab.kind = PrimitiveKind::crab;
  crab.crab_rad = m.max_crab_rad() * 0.99;
  EXPECT_TRUE(m.wheel_angles(crab, {}).has_value());
  crab.crab_rad = m.max_crab_rad() + 0.05;
  EXPECT_FALSE(m.wheel_angles(crab, {}).has_value());
}

TEST(MotionModel, CostsCountEveryResteerAndStayWithinTheSpeedLimits) {
  const VehicleProfile prof = test::paper_prototype();
  const MotionModel m(prof, {});
  Primitive crab;
  crab.kind = PrimitiveKind::crab;
  crab.crab_rad = deg_to_rad(45);
  crab.length_m = 2.0;
  Maneuver one{{crab}};
  const auto c = m.cost(one);
  ASSERT_TRUE(c.has_value());
  // Out to 45 deg and back: two moves of 45 deg at 90 deg/s, 360 deg/s^2.
  EXPECT_NEAR(c->resteer_s, 2.0 * steering_move_time_s(prof.steering, deg_to_rad(45)), 1e-9);
  EXPECT_NEAR(c->time_s, c->resteer_s + m.drive_time_s(crab), 1e-9);
  EXPECT_GT(m.drive_time_s(crab), 2.0 / m.top_speed(crab));
  EXPECT_LE(m.top_speed(crab), prof.mode_limits.crab_mps);
  Primitive arc;
  arc.kind = PrimitiveKind::arc;
  arc.curvature_1pm = 2.0;
  EXPECT_LE(m.top_speed(arc), std::sqrt(1.0 / 2.0) + 1e-12);  // lateral acceleration 1 m/s^2 at r = 0.5 m
  Primitive pivot;
  pivot.kind = PrimitiveKind::pivot;
  pivot.turn_rad = kPi;
  EXPECT_LE(m.top_speed(pivot), prof.mode_limits.pivot_yaw_rate_radps);
  EXPECT_TRUE(m.can_pivot());
}

// Costed as the smoother drives it, a forward U-turn rolls out of one lane,
// through its joints and into the next without a stop and is faster than
// stopping at every joint; a fishtail still stops at each reversal; a crab
// shift still stops to change mode.
TEST(MotionModel, RollingJoinsStopOnlyWhereTheRobotMust) {
  const VehicleProfile prof = test::paper_prototype();
  MotionLimits rolling;
  rolling.rolling_joins = true;
  const MotionModel stops(prof, {}), rolls(prof, rolling);
  const double k = 1.0 / (1.25 * stops.min_turning_radius_m());
  const auto arc = [](double curvature, double length, DrivingDirection d = DrivingDirection::forward) {
    return Primitive{.kind = PrimitiveKind::arc, .direction = d, .length_m = length, .curvature_1pm = curvature};
  };
  const Primitive straight{.kind = PrimitiveKind::straight, .length_m = 1.0};
  const Maneuver uturn{{arc(k, kPi / (2 * k)), straight, arc(k, kPi / (2 * k))}};
  const auto a = stops.cost(uturn), b = rolls.cost(uturn);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->stops, 3);
  EXPECT_EQ(b->stops, 0);
  EXPECT_LT(b->time_s, a->time_s - 2.0);
  // Never faster than the path at each primitive's top speed.
  double cruise = 0.0;
  for (const Primitive& p : uturn.primitives) cruise += p.length_m / stops.top_speed(p);
  EXPECT_GE(b->time_s, cruise);
  const Maneuver fishtail{{arc(k, 1.0), arc(-k, 1.0, DrivingDirection::reverse), arc(k, 1.0)}};
  const auto f = rolls.cost(fishtail);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->stops, 2);  // at the reversal, and again where it drives forwards
  Primitive crab;
  crab.kind = PrimitiveKind::crab;
  crab.crab_rad = deg_to_rad(45);
  crab.length_m = 2.0;
  const auto c = rolls.cost(Maneuver{{crab}}), d = stops.cost(Maneuver{{crab}});
  ASSERT_TRUE(c && d);
  EXPECT_EQ(c->stops, 1);
  EXPECT_NEAR(c->time_s, d->time_s, 1e-9);
  // Ramped into and out of, the same crab rolls from the lane and back into
  // the next: no stop, no re-steer at rest, faster than stopping at each end.
  const Maneuver ramped{{rolls.crab_ramp(0.0, crab.crab_rad, DrivingDirection::forward), crab,
                         rolls.crab_ramp(crab.crab_rad, 0.0, DrivingDirection::forward)}};
  const auto r = rolls.cost(ramped), s = stops.cost(ramped);
  ASSERT_TRUE(r && s);
  EXPECT_EQ(r->stops, 0);
  EXPECT_DOUBLE_EQ(r->resteer_s, 0.0);
  EXPECT_EQ(s->stops, 3);
  EXPECT_LT(r->time_s, s->time_s);
  EXPECT_NEAR(r->time_s, ramped.length_m() / rolls.top_speed(crab), 1e-9);
  // A jump of the crab angle between two crabs, or a reversal, still stops.
  Primitive other = crab;
  other.crab_rad = -crab.crab_rad;
  const auto jump = rolls.cost(Maneuver{{ramped.primitives[0], crab, other}});
  ASSERT_TRUE(jump);
  EXPECT_EQ(jump->stops, 1);
}

// A crab ramp is what the steering follows at the crab's top speed: from
// its start angle to its end angle, the rate never beyond the limit, the
// change of rate between intervals within the acceleration limit, and
// rate 0 at both ends (it joins straight wheels or a crab without a jump).
TEST(MotionModel, CrabRampsStayWithinTheSteeringLimits) {
  const VehicleProfile prof = test::paper_prototype();
  for (const double speed : {0.5, 1.0, 3.5}) {
    MotionLimits limits;
    limits.transition_speed_mps = speed;
    const MotionModel m(prof, limits);
    Primitive crab;
    crab.kind = PrimitiveKind::crab;
    const double v = m.top_speed(crab);
    for (const auto& [from, to] : {std::pair{0.0, 1.0}, std::pair{0.3, -0.9}, std::pair{-1.0, 0.0}, std::pair{0.0, 0.05}}) {
      const Primitive ramp = m.crab_ramp(from, to, DrivingDirection::forward);
      EXPECT_EQ(ramp.mode(), SteeringMode::crab);
      EXPECT_DOUBLE_EQ(ramp.crab_at(0.0), from);
      EXPECT_DOUBLE_EQ(ramp.crab_at(ramp.length_m), to);
      EXPECT_DOUBLE_EQ(end_setting(ramp).crab_rad, to);
      const int n = 2000;
      const double dt = ramp.length_m / v / n;
      double rate_before = 0.0;
      for (int i = 0; i < n; ++i) {
        const double rate = (ramp.crab_at((i + 1) * dt * v) - ramp.crab_at(i * dt * v)) / dt;
        EXPECT_LE(std::abs(rate), prof.steering.rate_max_radps) << from << " -> " << to << " at " << v << " m/s";
        EXPECT_LE(std::abs(rate - rate_before) / dt, prof.steering.accel_max_radps2 * 1.001)
            << from << " -> " << to << " at " << v << " m/s";
        rate_before = rate;
      }
      EXPECT_LT(std::abs(rate_before), 1e-3 * prof.steering.rate_max_radps);
    }
  }
}

}  // namespace
}  // namespace rowpilot::planner
