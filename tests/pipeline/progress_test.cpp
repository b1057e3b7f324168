// The progress file: it round-trips, a file that is not one or belongs to
// another vehicle, field or layout is refused by name; streamed on the
// emulated firmware in simulated time, it records every lane as it is
// driven, and after a stop at any time (the file as it was then) the rest
// of the field planned from it completes every lane: none missed, none
// done twice, and only the lane the robot stopped in driven again.

#include "rowpilot/pipeline/progress.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>

#include "emulated_stream.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/pipeline/field_plan.hpp"
#include "support/test_data.hpp"

namespace rowpilot::pipeline {
namespace {

using testing::HasSubstr;

FieldProgress example() {
  FieldProgress p;
  p.vehicle = "paper_prototype";
  p.field = "example";
  p.lanes = {"lane-001", "lane-002", "lane-003"};
  p.done = {2, 0};
  p.current = 1;
  p.current_m = 12.25;
  p.pose = {30.5, 13.25, 3.1};
  p.end = {1.0, 1.0, 0.0};
  p.stream_time_s = 81.5;
  return p;
}

std::string error_of(const std::string& text) {
  try {
    (void)progress_from_json(text, "run.progress");
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    return e.what();
  }
  return "no error";
}

TEST(Progress, TheFileRoundTripsAndABadOneIsRefusedByName) {
  const FieldProgress a = example();
  const FieldProgress b = progress_from_json(progress_to_json(a), "mem");
  EXPECT_EQ(b.vehicle, a.vehicle);
  EXPECT_EQ(b.field, a.field);
  EXPECT_EQ(b.lanes, a.lanes);
  EXPECT_EQ(b.done, a.done);
  EXPECT_EQ(b.current, a.current);
  EXPECT_EQ(b.current_m, a.current_m);
  EXPECT_EQ(b.pose.x_m, a.pose.x_m);
  EXPECT_EQ(b.end.yaw_rad, a.end.yaw_rad);
  EXPECT_EQ(b.lanes_left(), std::vector<std::size_t>{1});
  const std::string good = progress_to_json(a);
  const auto edit = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    return t.replace(t.find(from), from.size(), to);
  };
  EXPECT_THAT(error_of("{"), HasSubstr("run.progress: not valid JSON"));
  EXPECT_THAT(error_of("{\"format\": \"rowpilot-trajectory\"}"), HasSubstr("run.progress: not a rowpilot progress file"));
  EXPECT_THAT(error_of(edit("\"version\": 1", "\"version\": 2")), HasSubstr("unsupported progress version"));
  EXPECT_THAT(error_of(edit("\"done\": [\n  2,", "\"done\": [\n  7,")), HasSubstr("\"done\" must hold indices into \"lanes\""));
  EXPECT_THAT(error_of(edit("\"done\": [\n  2,\n  0", "\"done\": [\n  2,\n  2")), HasSubstr("\"done\" lists lane 2 twice"));
  EXPECT_THAT(error_of(edit("30.5", "\"x\"")), HasSubstr("\"pose\" must be three finite numbers"));
  EXPECT_THAT(error_of(edit("\"field\": \"example\",", "")), HasSubstr("\"field\" is missing"));
}

TEST(Progress, AProgressFileOfAnotherVehicleFieldOrLayoutIsRefused) {
  const FieldProgress p = example();
  EXPECT_NO_THROW(check_progress_belongs(p, "paper_prototype", "example", p.lanes, "run.progress"));
  const auto why = [&](const std::string& vehicle, const std::string& field, const std::vector<std::string>& lanes) {
    try {
      check_progress_belongs(p, vehicle, field, lanes, "run.progress");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(why("big_robot", "example", p.lanes),
              HasSubstr("run.progress: the progress file is of vehicle 'paper_prototype', not 'big_robot'"));
  EXPECT_THAT(why("paper_prototype", "vineyard", p.lanes), HasSubstr("of field 'example', not 'vineyard'"));
  EXPECT_THAT(why("paper_prototype", "example", {"lane-001", "lane-009", "lane-003"}),
              HasSubstr("another layout of the field (lane 1 'lane-002', the plan's 'lane-009')"));
  EXPECT_THAT(why("paper_prototype", "example", {"lane-001"}), HasSubstr("(3 lanes, the plan's field 1)"));
}

std::set<int> lanes_driven(const planner::Trajectory& t) {
  std::set<int> lanes;
  for (const planner::TrajectorySample& s : t.samples) {
    if (s.kind == planner::SegmentKind::lane) lanes.insert(s.lane_id);
  }
  return lanes;
}

TEST(Progress, AfterAStopAtAnyTimeTheRestOfTheFieldCompletesEveryLaneOnce) {
  const VehicleProfile p = test::paper_prototype();
  const PreparedField field = prepare_field(test::source_path("examples/fields/example_local.geojson"), p);
  const planner::Trajectory plan = plan_field(field).plan.trajectory;
  ASSERT_EQ(plan.lanes.size(), field.layout.lanes.size());
  const auto path = std::filesystem::temp_directory_path() / ("rowpilot_progress_" + std::to_string(::getpid()) + ".json");
  std::set<std::size_t> done_at_stop;
  for (const double stop_s : {25.0, 60.0, 95.0, 130.0}) {
    // The first run, stopped at stop_s: the file as it was then.
    {
      firmware::FirmwareEmulator fw(p, {}, 0);
      TrackingSource first(plan, p, tracker::TrackerConfig{}, 50.0);
      first.keep_progress(path, progress_of(plan, "plan.json"));
      (void)test_stream::drive(first, fw, p, stop_s);
      EXPECT_TRUE(first.summary().progress_error.empty()) << first.summary().progress_error;
    }
    const FieldProgress stopped = load_progress(path);
    ASSERT_FALSE(stopped.finished) << stop_s;
    ASSERT_LT(stopped.done.size(), plan.lanes.size()) << stop_s;
    done_at_stop.insert(stopped.done.size());
    // The rest, from where it stopped, recorded in the same file.
    const PlanJob job = rest_of_field(field, stopped, {}, path.string());
    const planner::Trajectory rest = plan_field(field, job).plan.trajectory;
    const std::set<int> again = lanes_driven(rest);
    for (std::size_t lane : stopped.done) EXPECT_FALSE(again.contains(static_cast<int>(lane))) << "lane " << lane << " planned twice";
    EXPECT_EQ(again.size() + stopped.done.size(), plan.lanes.size()) << stop_s;
    EXPECT_NEAR(rest.samples.front().x_m, stopped.pose.x_m, 1e-9);  // it starts where the robot stopped
    firmware::FirmwareEmulator fw(p, {}, 0);
    TrackingSource second(rest, p, tracker::TrackerConfig{}, 50.0);
    second.keep_progress(path, stopped);
    (void)test_stream::drive(second, fw, p, 3.0 * rest.duration_s() + 30.0);
    EXPECT_TRUE(second.summary().finished) << stop_s;
    const FieldProgress end = load_progress(path);
    EXPECT_TRUE(end.finished) << stop_s;
    std::vector<std::size_t> all = end.done;
    std::sort(all.begin(), all.end());
    EXPECT_EQ(all, (std::vector<std::size_t>{0, 1, 2})) << stop_s;            // every lane, each once
    EXPECT_THROW((void)rest_of_field(field, end, {}, path.string()), Error);  // nothing left
  }
  EXPECT_EQ(done_at_stop, (std::set<std::size_t>{0, 1, 2}));  // stops before, between and after lanes
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace rowpilot::pipeline
