// SI <-> wire fields: rounding within the firmware units' bounds, no silent
// wrap of int16, and the CONFIG of the paper's prototype.

#include "rowpilot/link/wire_units.hpp"

#include <gtest/gtest.h>

#include <functional>

#include <cmath>
#include <random>

#include "rowpilot/core/error.hpp"
#include "support/test_data.hpp"

namespace rowpilot::link {
namespace {

TEST(WireUnits, SetpointsRoundTripWithinHalfAStepAndHalfAFixedPointCount) {
  const VehicleProfile p = test::paper_prototype();
  const FirmwareUnits units(p);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(p.steering.angle_min_rad, p.steering.angle_max_rad);
  std::uniform_real_distribution<double> speed(-p.drive.max_speed_mps, p.drive.max_speed_mps);
  for (int k = 0; k < 1000; ++k) {
    WheelStates w{};
    for (auto& s : w) s = {angle(rng), speed(rng)};
    const auto wire = to_wire_setpoint(SteeringMode::crab, w, units, 80);
    ASSERT_TRUE(wire.has_value());
    EXPECT_EQ(wire->mode, protocol::WireMode::crab);
    EXPECT_EQ(wire->valid_ms, 80);
    const WheelStates back = wheels_of(*wire, units);
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_LE(std::abs(back[i].angle_rad - w[i].angle_rad), units.max_angle_error_rad() + 1e-12);
      EXPECT_LE(std::abs(back[i].speed_mps - w[i].speed_mps), units.max_speed_error_mps() + 1e-12);
    }
  }
}

TEST(WireUnits, ValuesBeyondInt16AreRefusedNotWrapped) {
  const FirmwareUnits units(test::paper_prototype());
  WheelStates w{};
  w[2].speed_mps = 100.0;  // ~11,750 counts per tick x 16 x ... far beyond int16
  EXPECT_FALSE(to_wire_setpoint(SteeringMode::twist, w, units, 0).has_value());
  w[2] = {10.0, 0.0};  // 10 rad of steering: 38,197 steps
  EXPECT_FALSE(to_wire_setpoint(SteeringMode::twist, w, units, 0).has_value());
  w[2] = {std::nan(""), 0.0};
  EXPECT_FALSE(to_wire_setpoint(SteeringMode::twist, w, units, 0).has_value());
}

TEST(WireUnits, ConfigCarriesTheProfilesGainsInFirmwareUnits) {
  const VehicleProfile p = test::paper_prototype();
  const protocol::Config c = to_wire_config(p, 250);
  // One count per tick is 100 / 4800 rev/s on a 0.065 m wheel: 0.0085085 m/s.
  EXPECT_EQ(c.kp_q16, 139);  // 0.25 duty per m/s
  EXPECT_EQ(c.ki_q16, 836);  // 1.5
  EXPECT_EQ(c.kd_q16, 0);
  EXPECT_EQ(c.output_limit_pct, 100);
  EXPECT_EQ(c.watchdog_ms, 250);
  EXPECT_EQ(c.steer_rate_steps_s, 6000);     // 90 deg/s at 3819.7 steps/rad
  EXPECT_EQ(c.steer_accel_steps_s2, 24000);  // 360 deg/s^2
}

TEST(WireUnits, AGainTooLargeForTheFieldNamesTheProfileField) {
  VehicleProfile p = test::paper_prototype();
  p.control.pid.ki = 1000.0;
  try {
    (void)to_wire_config(p, 200);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("control.pid_ki"), std::string::npos) << e.what();
  }
}

// Speeds go out in counts per control tick: a profile that assumes another
// tick than the firmware's would drive every wheel at the wrong speed.
TEST(WireUnits, AProfileWithAnotherControlTickIsRefused) {
  VehicleProfile p = test::paper_prototype();
  ASSERT_EQ(p.control.tick_hz, protocol::kControlTickHz);
  EXPECT_NO_THROW((void)wire_units(p));
  p.control.tick_hz = 50.0;
  for (const auto& f :
       {std::function<void()>([&] { (void)wire_units(p); }), std::function<void()>([&] { (void)to_wire_config(p, 200); })}) {
    try {
      f();
      ADD_FAILURE() << "a 50 Hz profile was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::bad_input);
      EXPECT_NE(std::string(e.what()).find("control.tick_hz: 50.0 Hz"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("100 Hz"), std::string::npos) << e.what();
    }
  }
}

// The gains CONFIG carries come back to within one Q0.16 step on the firmware side.
TEST(WireUnits, TheFirmwareDecodesTheGainsTheHostEncodes) {
  const VehicleProfile p = test::paper_prototype();
  const protocol::Config c = to_wire_config(p, 200);
  const double per_count = FirmwareUnits(p).speed_per_count_per_tick_mps();
  EXPECT_NEAR(protocol::gain_of_q16(c.kp_q16), p.control.pid.kp * per_count, 0.5 / protocol::kGainQ16Scale);
  EXPECT_NEAR(protocol::gain_of_q16(c.ki_q16), p.control.pid.ki * per_count, 0.5 / protocol::kGainQ16Scale);
  EXPECT_EQ(protocol::gain_of_q16(65535), 65535.0f / 65536.0f);
}

// A top speed the firmware would read as an encoder fault is refused before anything is sent.
TEST(WireUnits, ATopSpeedThatReadsAsAnEncoderFaultIsRefused) {
  VehicleProfile p = test::paper_prototype();
  p.drive.max_speed_mps = 8.0;  // 940 counts per tick: fine
  EXPECT_NO_THROW((void)wire_units(p));
  p.drive.max_speed_mps = 9.0;  // 1058
  try {
    (void)wire_units(p);
    ADD_FAILURE() << "9 m/s was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("drive.max_speed_mps"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("encoder fault"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rowpilot::link
