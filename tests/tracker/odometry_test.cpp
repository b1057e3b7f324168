// Wheel odometry against the closed-form arc: the wheel states of a constant
// body twist (exact inverse kinematics), integrated at 50 Hz, end where the
// arc ends; a crab moves without turning; a clock that goes back or jumps
// (a firmware reboot) restarts the integration without moving the pose.

#include "rowpilot/tracker/odometry.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "support/test_data.hpp"

namespace rowpilot::tracker {
namespace {

WheelStates wheels_for(const Twist2& t, const VehicleProfile& p) {
  const InverseKinematics ik(p);
  const IkResult r = ik.solve(t, WheelAngles{});
  EXPECT_TRUE(r.ok());
  return r.wheels;
}

class OdometryArcs : public testing::TestWithParam<Twist2> {};

TEST_P(OdometryArcs, EndWhereTheClosedFormArcEnds) {
  const VehicleProfile p = test::paper_prototype();
  const Twist2 t = GetParam();
  const Pose2 start{3.0, -2.0, 0.7};
  WheelOdometry odo(p.geometry, start);
  const WheelStates w = wheels_for(t, p);
  const double T = 6.0, dt = 0.02;
  for (int k = 0; k <= static_cast<int>(T / dt + 0.5); ++k) odo.update(w, k * dt);
  // Body-frame velocity (vx, vy) turning at omega from yaw0: the exact arc.
  const double w0 = t.omega_radps, yaw_end = start.yaw_rad + w0 * T;
  double dx = 0.0, dy = 0.0;
  if (std::abs(w0) < 1e-12) {
    dx = (t.vx_mps * std::cos(start.yaw_rad) - t.vy_mps * std::sin(start.yaw_rad)) * T;
    dy = (t.vx_mps * std::sin(start.yaw_rad) + t.vy_mps * std::cos(start.yaw_rad)) * T;
  } else {
    dx = (t.vx_mps * (std::sin(yaw_end) - std::sin(start.yaw_rad)) + t.vy_mps * (std::cos(yaw_end) - std::cos(start.yaw_rad))) / w0;
    dy = (t.vx_mps * (std::cos(start.yaw_rad) - std::cos(yaw_end)) + t.vy_mps * (std::sin(yaw_end) - std::sin(start.yaw_rad))) / w0;
  }
  EXPECT_NEAR(odo.pose().x_m, start.x_m + dx, 1e-6);
  EXPECT_NEAR(odo.pose().y_m, start.y_m + dy, 1e-6);
  EXPECT_NEAR(angle_diff(odo.pose().yaw_rad, yaw_end), 0.0, 1e-9);
  EXPECT_LT(odo.scrub_rms_mps(), 1e-9);  // rigid-body wheel states: no scrub
  EXPECT_NEAR(odo.distance_m(), std::hypot(t.vx_mps, t.vy_mps) * T, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Twists, OdometryArcs,
                         testing::Values(Twist2{1.0, 0.0, 0.0},    // straight
                                         Twist2{1.0, 0.0, 1.5},    // counter-phase arc, R 0.67 m
                                         Twist2{-0.5, 0.0, -0.8},  // reversing arc
                                         Twist2{0.8, 0.5, 0.0},    // crab
                                         Twist2{0.6, 0.2, 0.4}));  // general 4WS

TEST(Odometry, ARebootRestartsTheClockNotThePose) {
  const VehicleProfile p = test::paper_prototype();
  WheelOdometry odo(p.geometry, {0.0, 0.0, 0.0});
  const WheelStates w = wheels_for({1.0, 0.0, 0.0}, p);
  odo.update(w, 10.0);  // the first measurement only starts the clock
  EXPECT_EQ(odo.pose().x_m, 0.0);
  odo.update(w, 10.5);
  EXPECT_NEAR(odo.pose().x_m, 0.5, 1e-12);
  odo.update(w, 0.02);  // the firmware rebooted: its clock starts again
  EXPECT_NEAR(odo.pose().x_m, 0.5, 1e-12);
  odo.update(w, 0.04);
  EXPECT_NEAR(odo.pose().x_m, 0.52, 1e-12);
  odo.update(w, 5.0);  // a gap over 0.5 s: not integrated
  EXPECT_NEAR(odo.pose().x_m, 0.52, 1e-12);
  odo.reset({7.0, 8.0, 1.0});
  EXPECT_EQ(odo.pose().x_m, 7.0);
}

}  // namespace
}  // namespace rowpilot::tracker
