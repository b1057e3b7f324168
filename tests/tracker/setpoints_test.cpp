// Open-loop wheel setpoints: a plan's realise each sample's body twist
// (forward kinematics of the four wheels gives it back, without scrub) at
// the sample's time; an infeasible sample is named; the paper's profiles
// through both mappings.

#include "rowpilot/tracker/setpoints.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "rowpilot/core/error.hpp"
#include "rowpilot/tracker/scenarios.hpp"
#include "support/test_data.hpp"

namespace rowpilot::tracker {
namespace {

TEST(Setpoints, APlansSetpointsRealiseEverySamplesTwist) {
  const VehicleProfile p = test::paper_prototype();
  const ForwardKinematics fk(p.geometry);
  for (const Scenario& sc : default_scenarios(p)) {
    const std::vector<TimedWheels> sp = trajectory_setpoints(sc.plan, p, sc.name);
    ASSERT_EQ(sp.size(), sc.plan.samples.size()) << sc.name;
    EXPECT_EQ(sp.front().t_s, 0.0);
    for (std::size_t i = 0; i < sp.size(); ++i) {
      const planner::TrajectorySample& s = sc.plan.samples[i];
      EXPECT_NEAR(sp[i].t_s, s.t_s - sc.plan.samples.front().t_s, 1e-12);
      EXPECT_EQ(sp[i].mode, s.mode);
      const FkResult back = fk.solve(sp[i].wheels);
      const Twist2 want = s.body_twist();
      ASSERT_NEAR(back.twist.vx_mps, want.vx_mps, 1e-9) << sc.name << " sample " << i;
      ASSERT_NEAR(back.twist.vy_mps, want.vy_mps, 1e-9) << sc.name << " sample " << i;
      ASSERT_NEAR(back.twist.omega_radps, want.omega_radps, 1e-9) << sc.name << " sample " << i;
      EXPECT_LT(back.residual_rms_mps, 1e-9);
      for (const WheelState& w : sp[i].wheels) EXPECT_LE(std::abs(w.speed_mps), p.drive.max_speed_mps);
    }
  }
}

TEST(Setpoints, AnInfeasibleSampleIsNamed) {
  const VehicleProfile p = test::paper_prototype();
  planner::Trajectory t = default_scenarios(p).front().plan;
  // A 2 cm radius at speed: beyond any wheel setting.
  t.samples[7].curvature_1pm = 50.0;
  t.samples[7].yaw_rate_radps = 50.0 * t.samples[7].speed_mps;
  ASSERT_GT(t.samples[7].speed_mps, 0.1);
  try {
    (void)trajectory_setpoints(t, p, "tight.json");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::infeasible);
    EXPECT_THAT(e.what(), testing::HasSubstr("tight.json: sample 7"));
  }
}

TEST(Setpoints, ThePapersProfilesThroughBothMappings) {
  const VehicleProfile p = test::paper_prototype();
  const auto exact = paper_profile_setpoints(PaperCase::periodic, EdsMapping::exact, kPaperBenchSpeedMps, 50.0, p);
  const auto paper = paper_profile_setpoints(PaperCase::periodic, EdsMapping::paper, kPaperBenchSpeedMps, 50.0, p);
  ASSERT_EQ(exact.size(), paper.size());
  EXPECT_EQ(exact.size(), static_cast<std::size_t>(std::floor(paper_bench_duration_s(PaperCase::periodic) * 50.0 + 1e-9)) + 1);
  // At t = 4 s (15 deg): the exact inner front wheel 2.2497 m/s, the paper's eq. (4) 2.7991 (docs/kinematics.md).
  EXPECT_NEAR(exact[200].t_s, 4.0, 1e-12);
  EXPECT_NEAR(exact[200].wheels[0].speed_mps, 2.2497, 1e-3);
  EXPECT_NEAR(paper[200].wheels[0].speed_mps, 2.7991, 1e-3);
  EXPECT_THROW((void)paper_profile_setpoints(PaperCase::periodic, EdsMapping::exact, 9.0, 50.0, p), Error);
  EXPECT_THROW((void)paper_profile_setpoints(PaperCase::periodic, EdsMapping::exact, 1.0, 0.0, p), Error);
}

}  // namespace
}  // namespace rowpilot::tracker
