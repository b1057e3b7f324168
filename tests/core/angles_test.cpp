#include "rowpilot/core/angles.hpp"

#include <gtest/gtest.h>

#include <random>

#include "rowpilot/core/format.hpp"

namespace rowpilot {
namespace {

TEST(WrapToPi, RangeIsHalfOpenAtMinusPi) {
  EXPECT_DOUBLE_EQ(wrap_to_pi(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_to_pi(-kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_to_pi(3.0 * kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_to_pi(0.0), 0.0);
  EXPECT_NEAR(wrap_to_pi(2.0 * kPi + 0.1), 0.1, 1e-12);
  EXPECT_NEAR(wrap_to_pi(-2.0 * kPi - 0.1), -0.1, 1e-12);
}

TEST(WrapToPi, RandomAnglesLandInRangeAndKeepTheirDirection) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> any(-100.0, 100.0);
  for (int i = 0; i < 10000; ++i) {
    const double a = any(rng);
    const double w = wrap_to_pi(a);
    ASSERT_GT(w, -kPi);
    ASSERT_LE(w, kPi);
    ASSERT_NEAR(std::cos(w), std::cos(a), 1e-9);
    ASSERT_NEAR(std::sin(w), std::sin(a), 1e-9);
  }
}

TEST(AngleDiff, IsTheShortestSignedRotation) {
  EXPECT_NEAR(angle_diff(deg_to_rad(10), deg_to_rad(350)), deg_to_rad(20), 1e-12);
  EXPECT_NEAR(angle_diff(deg_to_rad(350), deg_to_rad(10)), deg_to_rad(-20), 1e-12);
  EXPECT_NEAR(angle_diff(deg_to_rad(-170), deg_to_rad(170)), deg_to_rad(20), 1e-12);
}

TEST(Degrees, RoundTrip) {
  EXPECT_DOUBLE_EQ(rad_to_deg(deg_to_rad(37.5)), 37.5);
  EXPECT_DOUBLE_EQ(deg_to_rad(180.0), kPi);
}

TEST(Fixed, FormatsAndNeverPrintsMinusZero) {
  EXPECT_EQ(fixed(1.23456, 2), "1.23");
  EXPECT_EQ(fixed(-0.0001, 3), "0.000");
  EXPECT_EQ(fixed(-1.5, 1), "-1.5");
  EXPECT_EQ(fixed(std::nan(""), 2), "nan");
  EXPECT_EQ(fixed(-INFINITY, 2), "-inf");
}

}  // namespace
}  // namespace rowpilot

namespace rowpilot {
namespace {

TEST(OppositeDirection, AddsPiAndStaysWrapped) {
  EXPECT_DOUBLE_EQ(opposite_direction(0.0), kPi);
  EXPECT_DOUBLE_EQ(opposite_direction(kPi), 0.0);
  EXPECT_DOUBLE_EQ(opposite_direction(-kPi), 0.0);
  EXPECT_NEAR(opposite_direction(deg_to_rad(30.0)), deg_to_rad(-150.0), 1e-12);
  EXPECT_NEAR(opposite_direction(deg_to_rad(-30.0)), deg_to_rad(150.0), 1e-12);
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> any(-10.0, 10.0);
  for (int i = 0; i < 10000; ++i) {
    const double a = any(rng);
    ASSERT_NEAR(opposite_direction(a), wrap_to_pi(a + kPi), 1e-12);
  }
}

}  // namespace
}  // namespace rowpilot

namespace rowpilot {
namespace {

TEST(DirectionOf, MatchesAtan2InsideTheWrappedRange) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> any(-5.0, 5.0);
  std::uniform_int_distribution<int> exponent(-30, 30);
  for (int i = 0; i < 200000; ++i) {
    const double y = std::ldexp(any(rng), exponent(rng)), x = std::ldexp(any(rng), exponent(rng));
    ASSERT_NEAR(direction_of(y, x), std::atan2(y, x), 1e-15 * std::max(1.0, std::abs(std::atan2(y, x)))) << y << ", " << x;
  }
  EXPECT_EQ(direction_of(0.0, 0.0), 0.0);
  EXPECT_EQ(direction_of(0.0, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(direction_of(0.0, -1.0), kPi);
  EXPECT_DOUBLE_EQ(direction_of(-0.0, -1.0), kPi);  // std::atan2 gives -pi here, outside (-pi, pi]
  EXPECT_DOUBLE_EQ(direction_of(1.0, 0.0), 0.5 * kPi);
  EXPECT_DOUBLE_EQ(direction_of(-1.0, 0.0), -0.5 * kPi);
  EXPECT_DOUBLE_EQ(direction_of(1.0, 1.0), 0.25 * kPi);
  EXPECT_DOUBLE_EQ(direction_of(-1.0, -1.0), -0.75 * kPi);
}

}  // namespace
}  // namespace rowpilot
