// Closed-loop streaming in simulated time: the tracker's setpoints go to the
// firmware emulator (the firmware's own core with modelled motors, encoders
// and steppers), its TELEMETRY comes back as wheel odometry, and the tracker
// must drive the whole plan on it: every segment, on the path, to its end.

#include "rowpilot/pipeline/live_tracking.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"

#include "emulated_stream.hpp"
#include "rowpilot/firmware/emulator.hpp"
#include "rowpilot/inputs/auth.hpp"
#include "rowpilot/link/wire_units.hpp"
#include "rowpilot/tracker/scenarios.hpp"
#include "support/loopback_udp.hpp"
#include "support/test_data.hpp"

namespace rowpilot::pipeline {
namespace {

using namespace link::protocol;

using test_stream::drive;
using test_stream::TruthPoses;

TEST(LiveTracking, TheTrackerDrivesPlansOnTheFirmwaresOdometry) {
  const VehicleProfile p = test::paper_prototype();
  for (const tracker::Scenario& sc : tracker::default_scenarios(p)) {
    if (sc.name != "headland U-turn" && sc.name != "crab shift" && sc.name != "curved row") continue;
    firmware::FirmwareEmulator fw(p, {}, 0);
    TrackingSource source(sc.plan, p, tracker::TrackerConfig{}, 50.0);
    const LiveTrackingSummary s = drive(source, fw, p, 3.0 * sc.plan.duration_s() + 10.0);
    EXPECT_TRUE(s.finished) << sc.name;
    EXPECT_EQ(s.segments_done, s.segments_total) << sc.name;
    EXPECT_LT(s.cross_track_rms_m, 0.04) << sc.name;  // 0.005 cm on the curved row, 2.3 U-turn, 2.5 crab shift
    EXPECT_LT(s.end_error_m, 0.05) << sc.name;
    EXPECT_EQ(s.stopped, 0u) << sc.name << ": " << s.last_stop_reason;
    EXPECT_GT(s.telemetry, s.steps / 2) << sc.name;  // the loop was closed on telemetry
    EXPECT_NEAR(s.distance_m, sc.plan.length_m(), 0.05 * sc.plan.length_m()) << sc.name;
  }
}

const tracker::Scenario& scenario(const std::vector<tracker::Scenario>& all, const std::string& name) {
  for (const auto& sc : all) {
    if (sc.name == name) return sc;
  }
  throw std::runtime_error("no scenario " + name);
}

// The robot placed 15 cm left of the plan's start: on odometry alone the
// tracker cannot know and drives the whole row 15 cm off; with the external
// poses it is back on the row and ends on the plan's end.
TEST(LiveTracking, ExternalPosesCorrectWhatOdometryCannotSee) {
  const VehicleProfile p = test::paper_prototype();
  const auto scenarios = tracker::default_scenarios(p);
  const tracker::Scenario* row = &scenario(scenarios, "straight lane");
  Pose2 start = row->plan.samples.front().pose();
  start.x_m -= 0.15 * std::sin(start.yaw_rad);
  start.y_m += 0.15 * std::cos(start.yaw_rad);
  const planner::TrajectorySample& end = row->plan.samples.back();
  for (const bool with_poses : {false, true}) {
    firmware::FirmwareEmulator fw(p, {}, 0);
    TruthPoses truth(p, start);
    TrackingSource source = with_poses ? TrackingSource(row->plan, p, tracker::TrackerConfig{}, 50.0, truth)
                                       : TrackingSource(row->plan, p, tracker::TrackerConfig{}, 50.0);
    const LiveTrackingSummary s = drive(source, fw, p, 3.0 * row->plan.duration_s(), [&](std::uint32_t t) { truth.update(fw, t); });
    EXPECT_TRUE(s.finished);
    const double off = std::hypot(truth.truth.pose().x_m - end.x_m, truth.truth.pose().y_m - end.y_m);
    if (with_poses) {
      EXPECT_GT(s.fixes, 100u);
      EXPECT_LE(s.max_fix_gap_s, 0.1 + 1e-9);
      EXPECT_LT(off, 0.03);
    } else {
      EXPECT_EQ(s.fixes, 0u);
      EXPECT_NEAR(off, 0.15, 0.02);
    }
  }
}

// Every fifth pose 1 m off (an RTK fix dropping to float, or a spoofed
// datagram): each is rejected and counted, never reaches the tracker, and the
// U-turn is driven as with good poses only.
TEST(LiveTracking, PosesThatJumpAreRejectedAndCounted) {
  const VehicleProfile p = test::paper_prototype();
  const auto scenarios = tracker::default_scenarios(p);
  const tracker::Scenario& turn = scenario(scenarios, "headland U-turn");
  firmware::FirmwareEmulator fw(p, {}, 0);
  TruthPoses truth(p, turn.plan.samples.front().pose());
  truth.jump_every = 5;
  TrackingSource source(turn.plan, p, tracker::TrackerConfig{}, 50.0, truth);
  const LiveTrackingSummary s = drive(source, fw, p, 3.0 * turn.plan.duration_s() + 10.0, [&](std::uint32_t t) { truth.update(fw, t); });
  EXPECT_TRUE(s.finished);
  EXPECT_TRUE(s.abort_reason.empty()) << s.abort_reason;
  EXPECT_EQ(s.jumps_rejected, static_cast<std::size_t>(truth.served / 5));
  EXPECT_EQ(s.fixes + s.jumps_rejected, static_cast<std::size_t>(truth.served));
  EXPECT_NE(s.last_jump.find("m from the odometry's pose"), std::string::npos) << s.last_jump;
  const planner::TrajectorySample& end = turn.plan.samples.back();
  EXPECT_LT(std::hypot(truth.truth.pose().x_m - end.x_m, truth.truth.pose().y_m - end.y_m), 0.05);
  EXPECT_LT(s.cross_track_max_m, 0.10);
}

// The robot 1 m from where the plan starts: its poses are right but none
// agrees with the odometry, so after ten in a row the source ends the run,
// saying why; it never moved, since nothing moves before a pose agrees.
TEST(LiveTracking, PosesThatNeverAgreeEndTheRun) {
  const VehicleProfile p = test::paper_prototype();
  const auto scenarios = tracker::default_scenarios(p);
  const tracker::Scenario& row = scenario(scenarios, "straight lane");
  Pose2 start = row.plan.samples.front().pose();
  start.x_m -= std::sin(start.yaw_rad);
  start.y_m += std::cos(start.yaw_rad);
  firmware::FirmwareEmulator fw(p, {}, 0);
  TruthPoses truth(p, start);
  TrackingSource source(row.plan, p, tracker::TrackerConfig{}, 50.0, truth);
  const LiveTrackingSummary s = drive(source, fw, p, row.plan.duration_s(), [&](std::uint32_t t) { truth.update(fw, t); });
  EXPECT_FALSE(s.finished);
  EXPECT_EQ(s.fixes, 0u);
  EXPECT_EQ(s.jumps_rejected, 10u);
  EXPECT_NE(s.abort_reason.find("10 external poses in a row disagree with the odometry"), std::string::npos) << s.abort_reason;
  EXPECT_LT(s.distance_m, 1e-6);
  EXPECT_EQ(s.steps, 0u) << "the tracker never ran";
  EXPECT_NEAR(static_cast<double>(s.steps_waiting), 50.0, 1.0) << "held still for 1 s (10 poses at 10 Hz, 50 steps)";
}

// A pose source that falls silent after 2 s (or never sends): the robot
// drives on odometry up to the silence limit, then the run ends, saying why.
TEST(LiveTracking, ASilentPoseSourceEndsTheRun) {
  const VehicleProfile p = test::paper_prototype();
  const auto scenarios = tracker::default_scenarios(p);
  const tracker::Scenario& row = scenario(scenarios, "straight lane");
  ASSERT_GT(row.plan.duration_s(), 8.0);
  inputs::PoseGateOptions gate;
  gate.max_silence_s = 3.0;
  for (const std::uint32_t silent_from_ms : {2000u, 1u}) {
    firmware::FirmwareEmulator fw(p, {}, 0);
    TruthPoses truth(p, row.plan.samples.front().pose());
    truth.silent_from_ms = silent_from_ms;
    TrackingSource source(row.plan, p, tracker::TrackerConfig{}, 50.0, truth, gate);
    std::uint32_t ended_ms = 0;
    const LiveTrackingSummary s = drive(source, fw, p, row.plan.duration_s(), [&](std::uint32_t t) {
      truth.update(fw, t);
      ended_ms = t;
    });
    EXPECT_FALSE(s.finished) << silent_from_ms;
    if (silent_from_ms > 1) {
      EXPECT_GT(s.fixes, 10u);
      EXPECT_NE(s.abort_reason.find("no external pose accepted for 3.0 s"), std::string::npos) << s.abort_reason;
      EXPECT_NEAR(ended_ms / 1000.0, 2.0 + 3.0, 0.15);  // the last pose at 1.9 s, then 3 s
      EXPECT_GT(s.distance_m, 0.5) << "it drove on odometry meanwhile";
    } else {
      EXPECT_EQ(s.fixes, 0u);
      EXPECT_NE(s.abort_reason.find("no external pose accepted in the first 3.0 s"), std::string::npos) << s.abort_reason;
      EXPECT_LT(s.distance_m, 1e-6) << "it never moved";
    }
  }
}

// An obstacle reported while the robot streams a row on the emulated
// firmware: one from the program (report_obstacle) stops it the margin
// before the obstacle, as the firmware's wheels really move; once it is
// cleared over authenticated UDP the robot drives on to the row's end. A
// forged datagram and a report outside the plan's area change nothing.
TEST(LiveTracking, AnObstacleAheadStopsTheRobotTheMarginBeforeItUntilItIsCleared) {
  const VehicleProfile p = test::paper_prototype();
  const auto scenarios = tracker::default_scenarios(p);
  const tracker::Scenario& row = scenario(scenarios, "straight lane");
  inputs::InputKey key;
  for (int i = 0; i < 32; ++i) key.bytes.push_back(static_cast<std::uint8_t>(i));
  const int port = 41000 + static_cast<int>(::getpid() % 20000);
  inputs::UdpObstacleInput udp("127.0.0.1", port, inputs::ObstacleDecoder(key));
  const test::LoopbackUdp out(port);
  const auto send_udp = [&](const std::string& datagram) { ASSERT_TRUE(out.send(datagram)); };

  firmware::FirmwareEmulator fw(p, {}, 0);
  TrackingSource source(row.plan, p, tracker::TrackerConfig{}, 50.0);
  source.watch_obstacles(&udp);
  std::vector<tracker::ObstacleEvent> told;
  source.on_obstacle_event([&](double, const tracker::ObstacleEvent& e) { told.push_back(e); });
  TruthPoses truth(p, row.plan.samples.front().pose());
  const Vec2 at{row.plan.samples.front().x_m + 9.0, row.plan.samples.front().y_m};  // 9 m along the row
  std::optional<maps::LiveObstacle> standing;
  double least = 1e9;
  std::uint32_t still_since_ms = 0;
  Pose2 last = truth.truth.pose();
  bool cleared = false;
  const LiveTrackingSummary s = drive(source, fw, p, 3.0 * row.plan.duration_s() + 20.0, [&](std::uint32_t t_ms) {
    truth.update(fw, t_ms);
    const Pose2 now = truth.truth.pose();
    if (std::hypot(now.x_m - last.x_m, now.y_m - last.y_m) > 1e-4) still_since_ms = t_ms;
    last = now;
    if (t_ms == 2000) {
      const maps::ObstacleReport dog = maps::disc_obstacle("dog", at, 0.3);
      source.report_obstacle(dog);
      source.report_obstacle(maps::disc_obstacle("far", {1e4, 0.0}, 0.3));  // outside the plan's area
      maps::ObstacleSet mirror;
      ASSERT_FALSE(mirror.apply(dog, 0.0));
      standing = mirror.obstacles().front();
      inputs::InputKey wrong = key;
      wrong.bytes[0] ^= 1;
      send_udp(inputs::seal_datagram(inputs::kObstacleTag, wrong, inputs::unix_time_us(), "clear dog"));  // forged: ignored
    }
    if (standing) least = std::min(least, maps::obstacle_clearance(*standing, p.geometry, now));
    if (standing && !cleared && t_ms > still_since_ms + 2000 && t_ms > 4000) {
      cleared = true;
      send_udp(inputs::seal_datagram(inputs::kObstacleTag, key, inputs::unix_time_us(), "clear dog"));
      standing.reset();
    }
  });
  ASSERT_TRUE(cleared) << "the robot never stood";
  EXPECT_GE(least, p.safety.obstacle_margin_m - 0.03);
  EXPECT_LE(least, p.safety.obstacle_margin_m + 0.25);
  EXPECT_EQ(s.obstacles.reported, 2u);  // the dog and its clear
  EXPECT_EQ(s.obstacles.refused, 1u);
  EXPECT_EQ(s.obstacles.holds, 1u);
  EXPECT_EQ(s.obstacles.too_close, 0u);
  EXPECT_EQ(s.obstacles.resumed, 1u);
  EXPECT_GT(s.held_steps, 50u);
  EXPECT_EQ(udp.decoder().authenticator()->forged(), 1u);
  EXPECT_TRUE(s.finished);
  EXPECT_LT(s.end_error_m, 0.05);
  ASSERT_EQ(told.size(), s.obstacle_events.size());
  EXPECT_NE(told.front().text.find("reported: disc 'dog'"), std::string::npos) << told.front().text;
}

}  // namespace
}  // namespace rowpilot::pipeline
