// Pose integration is the exact SE(2) exponential of a constant twist:
// arcs of every turn up to and past pi end on the circle, composition over
// steps equals one step, and the small-angle series joins the exact formula.

#include "rowpilot/core/geometry.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rowpilot/core/angles.hpp"

namespace rowpilot {
namespace {

TEST(Integrate, ArcsEndOnTheirCircle) {
  for (const double turn : {0.3, 1.0, kPi, 2.5 * kPi, -kPi / 2}) {
    const double v = 1.2, omega = turn / 2.0;  // 2 s
    const Pose2 end = integrate({1.0, 2.0, 0.0}, {v, 0.0, omega}, 2.0);
    const double r = v / omega;
    EXPECT_NEAR(end.x_m, 1.0 + r * std::sin(turn), 1e-12) << turn;
    EXPECT_NEAR(end.y_m, 2.0 + r * (1.0 - std::cos(turn)), 1e-12) << turn;
    EXPECT_NEAR(angle_diff(end.yaw_rad, turn), 0.0, 1e-12) << turn;
  }
}

TEST(Integrate, StepsComposeAndTheSmallAngleSeriesJoinsTheExactFormula) {
  const Twist2 t{0.7, -0.3, 0.9};
  Pose2 stepped{0.5, -1.0, 2.0};
  for (int k = 0; k < 1000; ++k) stepped = integrate(stepped, t, 0.003);
  const Pose2 once = integrate({0.5, -1.0, 2.0}, t, 3.0);
  EXPECT_NEAR(stepped.x_m, once.x_m, 1e-9);
  EXPECT_NEAR(stepped.y_m, once.y_m, 1e-9);
  EXPECT_NEAR(angle_diff(stepped.yaw_rad, once.yaw_rad), 0.0, 1e-9);
  // Either side of the series' threshold (|omega dt| = 1e-6) the results
  // differ by what the 2e-9 rad between them moves: dy = vx dth / 2, dx = -vy dth / 2.
  const Pose2 a = integrate({}, {1.0, 0.5, 0.999e-6}, 1.0), b = integrate({}, {1.0, 0.5, 1.001e-6}, 1.0);
  EXPECT_NEAR(b.y_m - a.y_m, 1.0e-9, 1e-11);
  EXPECT_NEAR(b.x_m - a.x_m, -0.5e-9, 1e-11);
  const Pose2 straight = integrate({0.0, 0.0, kPi / 2}, {2.0, 0.0, 0.0}, 1.5);
  EXPECT_NEAR(straight.x_m, 0.0, 1e-12);
  EXPECT_NEAR(straight.y_m, 3.0, 1e-12);
}

}  // namespace
}  // namespace rowpilot
