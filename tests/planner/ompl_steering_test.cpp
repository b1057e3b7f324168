// The Dubins curves behind the uturn candidates and the forward-only
// searches: each ends exactly at its goal, is never shorter than the
// straight line and no longer than a known way there, on pairs where
// OMPL 1.5.2's own DubinsStateSpace aborts on an assertion too.

#include "ompl_steering.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rowpilot/core/angles.hpp"

namespace rowpilot::planner {
namespace {

void expect_reaches(const Pose2& from, const Pose2& to, double radius, double at_most_m) {
  const Maneuver m = dubins_maneuver(from, to, radius);
  const Pose2 end = end_pose(from, m);
  EXPECT_NEAR(end.x_m, to.x_m, 1e-6);
  EXPECT_NEAR(end.y_m, to.y_m, 1e-6);
  EXPECT_NEAR(angle_diff(end.yaw_rad, to.yaw_rad), 0.0, 1e-6);
  EXPECT_GE(m.length_m() + 1e-9, std::hypot(to.x_m - from.x_m, to.y_m - from.y_m));
  EXPECT_LE(m.length_m(), at_most_m + 1e-9);
  for (const Primitive& p : m.primitives) {
    EXPECT_EQ(p.direction, DrivingDirection::forward);
    if (p.kind == PrimitiveKind::arc) {
      EXPECT_NEAR(std::abs(p.curvature_1pm), 1.0 / radius, 1e-12);
    }
  }
}

TEST(Dubins, ANearlyStraightLongWordThatOmplAssertsOn) {
  // 20.6 m at a 1.6 deg heading difference: OMPL 1.5.2's RSL word snaps its
  // first angle to 0 and its assertion fails (the process aborts).
  const Pose2 from{-3.6055649170950721, 47.856299119334352, 1.3495328400748701};
  const Pose2 to{0.89874446487529269, 67.995100049677902, 1.7231628391057612};
  expect_reaches(from, to, 0.3653375669640731, 21.0);
}

TEST(Dubins, StraightAheadAndTurningBack) {
  expect_reaches({0, 0, 0}, {5, 0, 0}, 0.5, 5.0);
  // A U-turn into the lane beside at twice the radius: a half circle.
  expect_reaches({0, 0, 0}, {0, 1.0, kPi}, 0.5, kPi * 0.5);
}

TEST(Dubins, EveryRandomPairIsReachedWithinAKnownWay) {
  std::mt19937_64 rng(20261218);
  const auto uniform = [&rng](double lo, double hi) { return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  for (int i = 0; i < 2000; ++i) {
    const double radius = uniform(0.2, 2.0);
    const Pose2 from{uniform(-50, 50), uniform(-50, 50), uniform(-kPi, kPi)};
    const Pose2 to{uniform(-50, 50), uniform(-50, 50), uniform(-kPi, kPi)};
    SCOPED_TRACE(i);
    // Known: turn on a circle to face the goal's circle, go straight, turn in:
    // at most the straight line between the circles' centres plus two full turns.
    const double d = std::hypot(to.x_m - from.x_m, to.y_m - from.y_m);
    expect_reaches(from, to, radius, d + 2.0 * radius + 4.0 * kPi * radius);
  }
}

}  // namespace
}  // namespace rowpilot::planner
