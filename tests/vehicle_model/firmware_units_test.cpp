#include "rowpilot/vehicle_model/firmware_units.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "rowpilot/core/angles.hpp"
#include "test_profiles.hpp"

namespace rowpilot {
namespace {

class FirmwareUnitsTest : public testing::Test {
 protected:
  VehicleProfile p = test::paper_prototype();
  FirmwareUnits u{p};
};

TEST_F(FirmwareUnitsTest, ScalesComeFromTheDrivetrain) {
  // 200 full steps * 8 microsteps * 15:1 worm gear per wheel-module turn.
  EXPECT_NEAR(u.steps_per_rad() * 2.0 * kPi, 24000.0, 1e-9);
  EXPECT_EQ(u.angle_to_steps(deg_to_rad(15.0)), 1000);
  // 600 ppr * 4 edges * 1:2 speed-up gear per wheel turn.
  EXPECT_DOUBLE_EQ(u.counts_per_wheel_rev(), 4800.0);
  // 2.778 m/s on R_w = 0.065 m: 6.802 wheel turns/s = 32650 counts/s = 326.5 per 10 ms tick.
  EXPECT_NEAR(u.speed_to_counts_per_tick(2.778), 2.778 / 0.065 / (2.0 * kPi) * 4800.0 / 100.0, 1e-12);
  EXPECT_NEAR(u.speed_to_counts_per_tick(2.778), 326.5, 0.1);
}

TEST_F(FirmwareUnitsTest, AngleRoundingErrorIsAtMostHalfAStep) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  double worst = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const double a = angle(rng);
    const double err = std::abs(u.steps_to_angle_rad(u.angle_to_steps(a)) - a);
    ASSERT_LE(err, u.max_angle_error_rad() * (1.0 + 1e-12));
    worst = std::max(worst, err);
  }
  EXPECT_GT(worst, 0.9 * u.max_angle_error_rad());  // the bound is tight, not loose
  EXPECT_EQ(u.angle_to_steps(-0.3), -u.angle_to_steps(0.3));
}

TEST_F(FirmwareUnitsTest, SpeedRoundingErrorIsBounded) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> speed(-p.drive.max_speed_mps, p.drive.max_speed_mps);
  double worst = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const double v = speed(rng);
    const double err = std::abs(u.counts_per_tick_fixed_to_speed_mps(u.speed_to_counts_per_tick_fixed(v)) - v);
    ASSERT_LE(err, u.max_speed_error_mps() * (1.0 + 1e-12));
    worst = std::max(worst, err);
  }
  EXPECT_GT(worst, 0.9 * u.max_speed_error_mps());
  EXPECT_LT(u.max_speed_error_mps(), 3e-4);  // a tenth of the 0.003 m/s the paper resolves
  EXPECT_NEAR(u.counts_per_tick_to_speed_mps(u.speed_to_counts_per_tick(1.234)), 1.234, 1e-12);
}

TEST_F(FirmwareUnitsTest, SaturatesInsteadOfOverflowing) {
  EXPECT_EQ(u.angle_to_steps(1e30), std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(u.angle_to_steps(-1e30), std::numeric_limits<std::int32_t>::min());
  EXPECT_EQ(u.speed_to_counts_per_tick_fixed(1e30), std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(u.angle_to_steps(NAN), 0);
}

}  // namespace
}  // namespace rowpilot

namespace rowpilot {
namespace {

TEST(FirmwareUnitsQuantized, IsTheFixedPointValueAsANumber) {
  const FirmwareUnits u(test::paper_prototype());
  EXPECT_DOUBLE_EQ(u.quantized_counts_per_tick(2.778), u.speed_to_counts_per_tick_fixed(2.778) / 16.0);
  EXPECT_NEAR(u.quantized_counts_per_tick(2.778), u.speed_to_counts_per_tick(2.778), 1.0 / 32.0);
}

}  // namespace
}  // namespace rowpilot
