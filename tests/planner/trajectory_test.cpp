// The Trajectory type and its JSON/CSV files: lossless round trip, the twist a
// sample asks for, and malformed files refused with the sample and field named.

#include "rowpilot/planner/trajectory.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/planner/trajectory_io.hpp"

namespace rowpilot::planner {
namespace {

using testing::HasSubstr;

Trajectory example() {
  Trajectory t;
  t.vehicle = "paper_prototype";
  t.origin_lat_deg = 44.5;
  t.origin_lon_deg = 11.25;
  t.field = "example";
  t.lanes = {"lane-000", "lane-001"};
  for (int i = 0; i < 5; ++i) {
    TrajectorySample s;
    s.t_s = 0.1 * i;
    s.s_m = 0.05 * i;
    s.x_m = 0.05 * i + 1.0 / 3.0;
    s.y_m = -2.0;
    s.heading_rad = 0.3;
    s.curvature_1pm = 0.5;
    s.speed_mps = 0.5;
    s.yaw_rate_radps = 0.25;
    s.lane_id = 7;
    t.samples.push_back(s);
  }
  t.samples[3].mode = SteeringMode::crab;
  t.samples[3].crab_rad = -0.4;
  t.samples[3].curvature_1pm = 0.0;
  t.samples[3].yaw_rate_radps = 0.0;
  t.samples[4].direction = DrivingDirection::reverse;
  t.samples[4].kind = SegmentKind::transition;
  return t;
}

TEST(Trajectory, JsonRoundTripIsExact) {
  const Trajectory a = example();
  const Trajectory b = trajectory_from_json(trajectory_to_json(a), "mem");
  EXPECT_EQ(b.vehicle, a.vehicle);
  EXPECT_EQ(b.origin_lat_deg, a.origin_lat_deg);
  EXPECT_EQ(b.origin_lon_deg, a.origin_lon_deg);
  EXPECT_EQ(b.field, a.field);
  EXPECT_EQ(b.lanes, a.lanes);
  ASSERT_EQ(b.samples.size(), a.samples.size());
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    const TrajectorySample &x = a.samples[i], &y = b.samples[i];
    EXPECT_EQ(x.t_s, y.t_s);
    EXPECT_EQ(x.x_m, y.x_m);  // shortest round-trip formatting: bit-exact
    EXPECT_EQ(x.crab_rad, y.crab_rad);
    EXPECT_EQ(x.mode, y.mode);
    EXPECT_EQ(x.direction, y.direction);
    EXPECT_EQ(x.kind, y.kind);
    EXPECT_EQ(x.lane_id, y.lane_id);
  }
}

TEST(Trajectory, BodyTwistFollowsTheSampleConventions) {
  TrajectorySample s;
  s.speed_mps = 2.0;
  s.yaw_rate_radps = 0.5;
  EXPECT_NEAR(s.body_twist().vx_mps, 2.0, 1e-12);
  EXPECT_NEAR(s.body_twist().omega_radps, 0.5, 1e-12);
  s.crab_rad = kPi / 6;
  s.yaw_rate_radps = 0.0;
  EXPECT_NEAR(s.body_twist().vx_mps, 2.0 * std::cos(kPi / 6), 1e-12);
  EXPECT_NEAR(s.body_twist().vy_mps, 1.0, 1e-12);  // crabbing left
  s.direction = DrivingDirection::reverse;
  EXPECT_NEAR(s.body_twist().vy_mps, -1.0, 1e-12);  // backing away along the same line
  EXPECT_LT(s.body_twist().vx_mps, 0.0);
}

TEST(Trajectory, CsvHasAHeaderAndOneRowPerSample) {
  const std::string csv = trajectory_to_csv(example());
  EXPECT_EQ(csv.rfind("t_s,s_m,x_m,y_m,heading_rad", 0), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 6);
  EXPECT_THAT(csv, HasSubstr(",reverse,counter-phase,transition,7\n"));
}

std::string error_of(const std::string& json) {
  try {
    (void)trajectory_from_json(json, "plan.json");
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    return e.what();
  }
  return "no error";
}

TEST(Trajectory, MalformedFilesNameTheFileTheSampleAndTheField) {
  std::string good = trajectory_to_json(example());
  EXPECT_THAT(error_of("{"), HasSubstr("plan.json: not valid JSON"));
  EXPECT_THAT(error_of("[1,2]"), HasSubstr("not a rowpilot trajectory"));
  EXPECT_THAT(error_of(std::string(100000, '[')), HasSubstr("plan.json"));
  std::string v2 = good;
  v2.replace(v2.find("\"version\":1"), 11, "\"version\":2");
  EXPECT_THAT(error_of(v2), HasSubstr("version"));
  // Values a consumer cannot use, named by sample and field.
  Trajectory t = example();
  t.samples[2].speed_mps = -1.0;
  EXPECT_THAT(error_of(trajectory_to_json(t)), HasSubstr("plan.json: sample 2: speed"));
  t = example();
  t.samples[1].heading_rad = 7.0;
  EXPECT_THAT(error_of(trajectory_to_json(t)), HasSubstr("sample 1: heading"));
  t = example();
  t.samples[3].t_s = 0.0;
  EXPECT_THAT(error_of(trajectory_to_json(t)), HasSubstr("sample 3: t"));
  std::string mode = good;
  mode.replace(mode.find("\"crab\","), 7, "\"warp\",");
  EXPECT_THAT(error_of(mode), HasSubstr("sample 3: mode 'warp'"));
  std::string lanes = good;
  lanes.replace(lanes.find("\"lane-001\""), 10, "7");
  EXPECT_THAT(error_of(lanes), HasSubstr("plan.json: lanes[1] must be a string (a lane id)"));
  std::string field = good;
  field.replace(field.find("\"example\""), 9, "[]");
  EXPECT_THAT(error_of(field), HasSubstr("plan.json: \"field\" must be a string"));
}

TEST(Trajectory, NonFiniteValuesAreRefused) {
  Trajectory t = example();
  t.samples[4].x_m = std::nan("");
  EXPECT_THROW(validate(t), Error);
  EXPECT_THROW(validate(Trajectory{}), Error);
}

}  // namespace
}  // namespace rowpilot::planner
