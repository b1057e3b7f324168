#include "rowpilot/vehicle_model/capabilities.hpp"

#include <gtest/gtest.h>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/steering_mode.hpp"
#include "test_profiles.hpp"

namespace rowpilot {
namespace {

TEST(Capabilities, CounterPhaseLimitIsWhereTheInnerWheelReachesItsStop) {
  const VehicleProfile p = test::paper_prototype();
  const Capabilities c = capabilities(p);
  // Inner wheel at 60 deg: tan 60 = (L/2) / (R - W/2)  =>  R = W/2 + (L/2) / tan 60.
  const double R = 0.22 + 0.25 / std::tan(deg_to_rad(60.0));
  EXPECT_NEAR(c.min_radius_counter_phase_m, R, 1e-9);
  EXPECT_NEAR(c.max_delta_front_counter_phase_rad, std::atan(0.25 / R), 1e-9);
  const IkResult at_limit = InverseKinematics(p).solve(*to_twist(CounterPhase{1.0, c.max_delta_front_counter_phase_rad}, p.geometry), {});
  ASSERT_TRUE(at_limit.ok());
  EXPECT_NEAR(rad_to_deg(at_limit.wheels[index(Wheel::fl)].angle_rad), 60.0, 1e-6);
  // The front-only tractor needs a much larger radius than counter-phase.
  EXPECT_GT(c.min_radius_ackermann_m, 1.5 * c.min_radius_counter_phase_m);
  EXPECT_NEAR(rad_to_deg(c.max_crab_rad), 60.0, 1e-6);
  EXPECT_TRUE(c.can_pivot);  // tangent angle atan(0.5/0.44) = 48.7 deg < 60
}

TEST(Capabilities, NarrowSteeringCannotPivot) {
  EXPECT_FALSE(capabilities(test::with_range(45.0)).can_pivot);
  EXPECT_TRUE(capabilities(test::with_range(49.0)).can_pivot);
}

TEST(SteeringMoveTime, TrapezoidAndTriangle) {
  SteeringLimits s;
  s.rate_max_radps = 1.0;
  s.accel_max_radps2 = 2.0;
  // Long move: 0.5 s ramping up and down (covering 0.5 rad), the rest at 1 rad/s.
  EXPECT_NEAR(steering_move_time_s(s, 2.0), 2.5, 1e-12);
  // Short move, never reaching the rate: two halves of a*t^2/2.
  EXPECT_NEAR(steering_move_time_s(s, 0.125), 0.5, 1e-12);
  EXPECT_NEAR(steering_move_time_s(s, -0.125), 0.5, 1e-12);
  EXPECT_EQ(steering_move_time_s(s, 0.0), 0.0);
}

}  // namespace
}  // namespace rowpilot
