// Whole-field plans run through the path checkers: the bundled example, a
// synthetic field per pattern, the real 92-row vineyard, and a headland too
// narrow to turn in; an OctoMap wall across a headland.

#include "rowpilot/planner/plan.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <ompl/util/Console.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <set>
#include <thread>
#include <tuple>

#include "field_checkers.hpp"
#include "path_checkers.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/maps/field_io.hpp"
#include "rowpilot/maps/generator.hpp"
#include "rowpilot/pipeline/field_plan.hpp"
#include "rowpilot/planner/trajectory_io.hpp"
#include "support/test_data.hpp"
#include "support/voxel_bands.hpp"

namespace rowpilot::planner {
namespace {

using testing::HasSubstr;

struct Planned {
  maps::Field field;
  maps::FieldLayout layout;
  Plan plan;
};

// Through the pipeline a program uses (unsmoothed: the planner's own plan).
Planned plan_of(maps::Field field, const PlanOptions& o = {}) {
  pipeline::PreparedField f = pipeline::prepare_field(std::move(field), test::paper_prototype());
  pipeline::PlanJob job;
  job.plan = o;
  job.smooth.reset();
  Planned p;
  p.plan = pipeline::plan_field(f, job).plan;
  p.field = std::move(f.field);
  p.layout = std::move(f.layout);
  return p;
}

// The message of the infeasible error `f` throws (a test failure when it
// throws none or another kind).
template <typename F>
std::string infeasible_message(F f) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::infeasible) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "planned, where no plan was expected";
  return "";
}

void check_all(const Planned& p, const PlanOptions& o = {}) {
  const VehicleProfile v = test::paper_prototype();
  const MotionModel model(v, o.limits);
  // The same clearance the planner kept, less a hair for the sampling of sweeps.
  const FootprintChecker checker(*p.layout.distance, v.geometry, p.layout.clearance_margin_m - 0.01, p.layout.low_crop);
  const Trajectory& t = p.plan.trajectory;
  EXPECT_TRUE(test::EveryLaneCoveredOnce(t, p.layout, 0.05));
  EXPECT_TRUE(test::EverySampleCollisionFree(t, checker));
  EXPECT_TRUE(test::WithinModeLimits(t, model));
  EXPECT_TRUE(test::CrabKeepsHeading(t));
  // A pivot step moves the footprint's corners by at most the spacing: 0.1 m at 0.5 m from the centre.
  EXPECT_TRUE(test::PoseContinuous(t, o.sample_spacing_m, o.sample_spacing_m / 0.5 + 1e-9));
  EXPECT_TRUE(test::DirectionChangesOnlyAtStops(t));
  EXPECT_TRUE(test::TimingConsistent(t, 0.02));
  EXPECT_TRUE(test::WithinSpeedCaps(t, o.limits, o.lane_speed_mps));
  EXPECT_NO_THROW(validate(t));
}

TEST(Plan, TheBundledExampleFieldPassesEveryChecker) {
  const Planned p = plan_of(maps::load_field(test::source_path("examples/fields/example_local.geojson")));
  check_all(p);
  EXPECT_EQ(p.plan.route.size(), p.layout.lanes.size());
  EXPECT_EQ(p.plan.transitions.size(), p.layout.lanes.size() + 1);  // from the entrance, between lanes, back
  EXPECT_EQ(p.plan.transitions.front().from, "start");
  EXPECT_FALSE(p.plan.transitions.front().from_lane);
  EXPECT_EQ(p.plan.transitions.back().to, "end");
  EXPECT_FALSE(p.plan.transitions.back().to_lane);
  for (std::size_t k = 1; k < p.plan.transitions.size(); ++k) {
    const planner::PlannedTransition& t = p.plan.transitions[k];
    ASSERT_TRUE(t.from_lane);
    EXPECT_EQ(t.from.substr(0, p.layout.lanes[*t.from_lane].id.size()), p.layout.lanes[*t.from_lane].id);
    if (t.to_lane) {
      EXPECT_EQ(t.to, p.layout.lanes[*t.to_lane].id);
    }
  }
}

// The transits from the entrance and back to it are driven at what the
// robot can do, not at the headland transitions' cap; a cap of their own
// holds where one is given.
TEST(Plan, TransitsRunAtTheRobotsSpeedUnlessCapped) {
  const maps::Field field = maps::load_field(test::source_path("examples/fields/example_local.geojson"));
  const Planned p = plan_of(field);
  const auto fastest = [](const Planned& q, SegmentKind kind) {
    double v = 0.0;
    for (const TrajectorySample& s : q.plan.trajectory.samples) {
      if (s.kind == kind) v = std::max(v, s.speed_mps);
    }
    return v;
  };
  ASSERT_TRUE(p.plan.transitions.front().transit);
  ASSERT_TRUE(p.plan.transitions.back().transit);
  for (std::size_t k = 1; k + 1 < p.plan.transitions.size(); ++k) EXPECT_FALSE(p.plan.transitions[k].transit) << k;
  const PlanOptions defaults;
  EXPECT_GT(fastest(p, SegmentKind::transit), 1.5 * defaults.limits.transition_speed_mps);
  EXPECT_LE(fastest(p, SegmentKind::transition), defaults.limits.transition_speed_mps);
  PlanOptions capped;
  capped.limits.transit_speed_mps = 1.0;
  const Planned slow = plan_of(field, capped);
  check_all(slow, capped);
  EXPECT_LE(fastest(slow, SegmentKind::transit), 1.0);
  EXPECT_GT(slow.plan.trajectory.duration_s(), p.plan.trajectory.duration_s() + 5.0);
  capped.limits.transit_speed_mps = 0.0;
  EXPECT_THROW((void)plan_of(field, capped), Error);
}

class PlanPatterns : public testing::TestWithParam<std::string> {};

TEST_P(PlanPatterns, ASyntheticFieldPassesEveryChecker) {
  maps::SyntheticFieldSpec spec;
  spec.rows = 9;
  spec.spacing_m = 1.5;
  spec.length_m = 15.0;
  spec.headland_m = 4.0;
  maps::Field f = maps::generate_field(spec);
  PlanOptions o;
  o.pattern = *parse_pattern(GetParam());
  o.start = Pose2{-2.0, -2.0, 0.0};
  const Planned p = plan_of(std::move(f), o);
  check_all(p, o);
}

INSTANTIATE_TEST_SUITE_P(Patterns, PlanPatterns, testing::Values("snake", "skip:1", "skip:2", "optimal"));

TEST(Plan, OptimalIsNoSlowerThanSnake) {
  maps::SyntheticFieldSpec spec;
  spec.rows = 8;
  spec.spacing_m = 1.5;
  spec.length_m = 12.0;
  spec.headland_m = 4.0;
  PlanOptions snake, optimal;
  snake.start = optimal.start = Pose2{-2.0, -2.0, 0.0};
  optimal.pattern = Pattern{PatternKind::optimal, 0};
  const Planned a = plan_of(maps::generate_field(spec), snake);
  const Planned b = plan_of(maps::generate_field(spec), optimal);
  // The route estimate and the planned time agree closely enough that the
  // exact order is never worse by more than the estimate's slack.
  EXPECT_LE(b.plan.trajectory.duration_s(), a.plan.trajectory.duration_s() * 1.02);
}

std::size_t transitions_of(const Planned& p, TransitionFamily family) {
  std::size_t n = 0;
  for (const PlannedTransition& t : p.plan.transitions) {
    if (t.plan.chosen && t.plan.candidates[*t.plan.chosen].family == family) ++n;
  }
  return n;
}

TEST(Plan, TheRealVineyardIsPlannedLaneByLane) {
  const maps::Field field = maps::load_field(test::source_path("examples/fields/jojos_vineyard.geojson"));
  const Planned p = plan_of(field);
  EXPECT_EQ(p.layout.lanes.size(), 94u);
  check_all(p);
  // Lanes forwards (the default): the lanes are 2.4 m apart, and U-turns in
  // counter-phase do most of the work.
  EXPECT_GT(transitions_of(p, TransitionFamily::uturn), p.plan.transitions.size() / 2);
  // Lanes either way at no cost for reversing: crab shifts, and the 4WIS
  // body turns in none of that.
  PlanOptions o;
  o.driving = DrivingPolicy{};
  o.driving->reverse = ReverseUse::anywhere;
  o.driving->reverse_cost_s_per_m = 0.0;
  const Planned either = plan_of(field, o);
  check_all(either, o);
  EXPECT_GT(transitions_of(either, TransitionFamily::crab), either.plan.transitions.size() / 2);
}

DrivingPolicy policy(ReverseUse use, double max_m = 3.0) {
  DrivingPolicy d;
  d.reverse = use;
  d.max_reverse_m = max_m;
  return d;
}

// The example field under each policy: every lane once, collision-free, and
// the policy kept by the poses themselves; the forward-only plans reverse
// nothing in lanes, and "never" nowhere.
TEST(ReversePolicy, TheExampleFieldUnderEveryPolicy) {
  const maps::Field field = maps::load_field(test::source_path("examples/fields/example_local.geojson"));
  for (const DrivingPolicy& d : {policy(ReverseUse::anywhere), policy(ReverseUse::transitions, 3.0), policy(ReverseUse::transitions, 0.5),
                                 policy(ReverseUse::never)}) {
    SCOPED_TRACE(describe(d));
    PlanOptions o;
    o.driving = d;
    const Planned p = plan_of(field, o);
    check_all(p, o);
    EXPECT_TRUE(test::KeepsTheReversePolicy(p.plan.trajectory, d));
    const ReverseStats back = reverse_stats(p.plan.trajectory);
    if (d.lanes_forwards()) {
      EXPECT_EQ(back.lanes_m, 0.0);
      EXPECT_LE(back.longest_m, *d.reverse_limit_m() + 1e-6);
    }
    if (d.reverse == ReverseUse::never) {
      for (const TrajectorySample& s : p.plan.trajectory.samples) ASSERT_EQ(s.direction, DrivingDirection::forward) << s.t_s;
    }
    EXPECT_EQ(p.plan.driving.reverse, d.reverse);
  }
}

// The vineyard, with the default policy (lanes forwards, at most 3 m of
// reversing at a time): every lane still driven, and the policy kept. Under
// `anywhere` without a cost for reversing, half the lanes are driven
// backwards for no gain; with the default cost, no more than 1 % of the
// lanes' length.
TEST(ReversePolicy, TheVineyardLanesForwardsAtMostThreeMetres) {
  const maps::Field field = maps::load_field(test::source_path("examples/fields/jojos_vineyard.geojson"));
  const Planned p = plan_of(field);
  EXPECT_EQ(p.plan.driving.reverse, ReverseUse::transitions);
  EXPECT_EQ(p.plan.route.size(), p.layout.lanes.size());
  check_all(p);
  EXPECT_TRUE(test::KeepsTheReversePolicy(p.plan.trajectory, p.plan.driving));
  EXPECT_EQ(reverse_stats(p.plan.trajectory).lanes_m, 0.0);
  EXPECT_LE(reverse_stats(p.plan.trajectory).longest_m, 3.0 + 1e-6);
  double lanes_m = 0.0;
  for (const maps::Lane& l : p.layout.lanes) lanes_m += maps::length_m(l.centre);
  PlanOptions costed, free;
  costed.driving = policy(ReverseUse::anywhere);
  free.driving = policy(ReverseUse::anywhere);
  free.driving->reverse_cost_s_per_m = 0.0;
  const Planned any = plan_of(field, costed);
  EXPECT_LE(reverse_stats(any.plan.trajectory).lanes_m, 0.01 * lanes_m);
  const Planned careless = plan_of(field, free);
  EXPECT_GT(reverse_stats(careless.plan.trajectory).lanes_m, 1000.0) << "the cost changed nothing";
}

// Lanes cut by obstacles end blocked at one end: under a forwards policy
// they are driven in forwards and left forwards after a pivot near the
// blocked end where the footprint can turn there, and otherwise named with
// that reason; every lane keeps the policy.
TEST(ReversePolicy, ALaneBlockedAtOneEndIsNotDrivenBackwards) {
  maps::SyntheticFieldSpec spec;
  spec.rows = 6;
  spec.length_m = 30.0;
  spec.obstacles = 12;
  spec.seed = 5;
  const maps::Field field = maps::generate_field(spec);
  PlanOptions o;
  o.driving = policy(ReverseUse::transitions, 3.0);
  o.allow_partial = true;
  const Planned p = plan_of(field, o);
  std::set<std::size_t> one_end_blocked;
  for (std::size_t l = 0; l < p.layout.lanes.size(); ++l) {
    const maps::Lane& lane = p.layout.lanes[l];
    if ((lane.start == maps::LaneEnd::blocked) != (lane.end == maps::LaneEnd::blocked)) one_end_blocked.insert(l);
  }
  ASSERT_FALSE(one_end_blocked.empty()) << "the field has no lane blocked at one end: change the seed";
  int pivoted = 0;
  for (std::size_t l : one_end_blocked) {
    const std::string& id = p.layout.lanes[l].id;
    const auto skipped =
        std::find_if(p.plan.skipped.begin(), p.plan.skipped.end(), [&](const SkippedLaneReport& k) { return k.lane == l; });
    if (skipped != p.plan.skipped.end()) {
      EXPECT_THAT(skipped->reason, HasSubstr("cannot turn on the spot there")) << skipped->reason;
      continue;
    }
    const bool noted = std::any_of(p.plan.notes.begin(), p.plan.notes.end(), [&](const std::string& n) {
      return n.starts_with(id + " is blocked at one end: left forwards after a pivot");
    });
    EXPECT_TRUE(noted) << id << " was driven without the pivot";
    pivoted += noted ? 1 : 0;
  }
  EXPECT_GT(pivoted, 0) << "no lane blocked at one end was driven: change the seed";
  EXPECT_EQ(reverse_stats(p.plan.trajectory).lanes_m, 0.0);
  check_all(p, o);
  EXPECT_TRUE(test::KeepsTheReversePolicy(p.plan.trajectory, *o.driving));
}

// Generated fields across the generator's options under "never": each is
// planned forwards only (or lanes are named), and no sample reverses.
TEST(ReversePolicy, GeneratedFieldsNeverReverse) {
  int planned = 0;
  for (const auto& [rows, curvature, headland, stagger, seed] : std::vector<std::tuple<int, double, double, double, std::uint64_t>>{
           {4, 0.0, 8.0, 0.0, 1}, {8, 0.01, 6.0, 0.0, 2}, {5, 0.0, 5.0, 6.0, 3}, {6, -0.015, 7.0, 3.0, 4}}) {
    maps::SyntheticFieldSpec spec;
    spec.rows = rows;
    spec.length_m = 40.0;
    spec.curvature_per_m = curvature;
    spec.headland_m = headland;
    spec.stagger_m = stagger;
    spec.seed = seed;
    PlanOptions o;
    o.driving = policy(ReverseUse::never);
    o.allow_partial = true;
    const Planned p = plan_of(maps::generate_field(spec), o);
    SCOPED_TRACE("rows " + std::to_string(rows) + ", seed " + std::to_string(seed));
    check_all(p, o);
    EXPECT_TRUE(test::KeepsTheReversePolicy(p.plan.trajectory, *o.driving));
    for (const TrajectorySample& s : p.plan.trajectory.samples) ASSERT_EQ(s.direction, DrivingDirection::forward) << s.t_s;
    if (p.plan.skipped.empty()) ++planned;
  }
  EXPECT_GE(planned, 3);
}

TEST(Plan, AHeadlandTooNarrowIsInfeasibleNamingTheLanesAndTheShortfall) {
  maps::SyntheticFieldSpec spec;
  spec.rows = 4;
  spec.spacing_m = 1.5;
  spec.length_m = 10.0;
  spec.headland_m = 0.45;
  PlanOptions o;
  o.transition.ompl_collision_checks = 5000;
  const maps::Field f = maps::generate_field(spec);
  EXPECT_THAT(infeasible_message([&] { (void)plan_of(f, o); }),
              testing::AllOf(HasSubstr("lane-00"), HasSubstr("no transition fits"), HasSubstr("uturn"), HasSubstr("too narrow")));
  // With the lanes allowed either way, the crab shift is tried too.
  o.driving = DrivingPolicy{};
  o.driving->reverse = ReverseUse::anywhere;
  EXPECT_THAT(infeasible_message([&] { (void)plan_of(f, o); }),
              testing::AllOf(HasSubstr("lane-00"), HasSubstr("no transition fits"), HasSubstr("crab"), HasSubstr("too narrow")));
}

TEST(Route, PatternsVisitEveryLaneOnceAndSkipSpansKPlusOne) {
  EXPECT_FALSE(parse_pattern("skip:0").has_value());
  EXPECT_FALSE(parse_pattern("zigzag").has_value());
  EXPECT_EQ(to_string(*parse_pattern("skip:3")), "skip:3");
  maps::SyntheticFieldSpec spec;
  spec.rows = 11;
  spec.spacing_m = 1.5;
  const maps::Field f = maps::generate_field(spec);
  const maps::FieldLayout layout = maps::derive_layout(f, test::paper_prototype());
  const auto blocks = lane_regions(f, layout);
  const TransitionCost cost = [](const Pose2& a, const Pose2& b) { return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m); };
  for (const char* name : {"snake", "skip:2", "optimal"}) {
    const std::vector<LaneVisit> route = order_lanes(layout, blocks, {-5, -5, 0}, *parse_pattern(name), cost);
    std::set<std::size_t> seen;
    for (const LaneVisit& v : route) seen.insert(v.lane);
    EXPECT_EQ(seen.size(), layout.lanes.size()) << name;
    EXPECT_EQ(route.size(), layout.lanes.size()) << name;
  }
  // skip:2: consecutive lanes three apart across the block, except where a sweep turns back.
  const std::vector<LaneVisit> route = order_lanes(layout, blocks, {-5, -5, 0}, *parse_pattern("skip:2"), cost);
  const auto y_of = [&](std::size_t lane) { return maps::to_vec(layout.lanes[lane].centre.front()).y; };
  int spans = 0;
  for (std::size_t i = 1; i < route.size(); ++i) {
    if (std::abs(std::abs(y_of(route[i].lane) - y_of(route[i - 1].lane)) - 3 * 1.5) < 0.2) ++spans;
  }
  EXPECT_GE(spans, static_cast<int>(route.size()) - 3);
}

// Obstacles in a narrow headland: some transitions need OMPL's search.
maps::Field searched_field() {
  maps::SyntheticFieldSpec spec;
  spec.rows = 6;
  spec.spacing_m = 2.5;
  spec.length_m = 30.0;
  spec.headland_m = 2.6;
  spec.obstacles = 6;
  spec.seed = 3;
  return maps::generate_field(spec);
}

// Keeps every core busy while it lives.
class BusyCores {
 public:
  BusyCores() {
    for (unsigned k = 0; k < std::max(2u, std::thread::hardware_concurrency()); ++k) {
      threads_.emplace_back([this] {
        volatile double x = 1.0;
        while (!stop_.load(std::memory_order_relaxed)) x = x * 1.0000001 + 1e-9;
      });
    }
  }
  ~BusyCores() {
    stop_ = true;
    for (std::thread& t : threads_) t.join();
  }

 private:
  std::atomic<bool> stop_{false};
  std::vector<std::thread> threads_;
};

TEST(PlanDeterminism, TheSameSeedGivesTheSameFileAfterOtherPlansAndWithEveryCoreBusy) {
  const maps::Field field = searched_field();
  const VehicleProfile v = test::paper_prototype();
  const maps::FieldLayout layout = maps::derive_layout(field, v);
  PlanOptions one, two;
  one.seed = 1;
  two.seed = 2;
  const Plan first = plan_field(field, layout, v, one);
  ASSERT_GT(first.ompl_collision_checks, 0u);  // the search ran, so its seed matters
  const std::string a = trajectory_to_json(first.trajectory);
  const std::string b = trajectory_to_json(plan_field(field, layout, v, two).trajectory);
  const std::string c = trajectory_to_json(plan_field(field, layout, v, one).trajectory);
  EXPECT_NE(a, b) << "the seed changes nothing";
  EXPECT_EQ(a, c) << "a second plan in the same process with the same seed differs";
  std::string d;
  {
    const BusyCores load;
    d = trajectory_to_json(plan_field(field, layout, v, one).trajectory);
  }
  EXPECT_EQ(a, d) << "the plan differs with every core busy";
}

TEST(PlanDeterminism, OmplsLogLevelIsPutBackAsTheProgramHadIt) {
  // A host program's OMPL logging is its own: silenced only while a search runs.
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  const Planned p = plan_of(searched_field());
  std::size_t searched = 0;
  for (const PlannedTransition& t : p.plan.transitions) searched += t.plan.used_ompl;
  ASSERT_GT(searched, 0u);
  EXPECT_EQ(ompl::msg::getLogLevel(), ompl::msg::LOG_WARN);
  ompl::msg::setLogLevel(ompl::msg::LOG_INFO);
}

TEST(PlanDeterminism, TheTimeLimitFailsLoudlyInsteadOfChangingThePlan) {
  const maps::Field field = searched_field();
  const VehicleProfile v = test::paper_prototype();
  const maps::FieldLayout layout = maps::derive_layout(field, v);
  PlanOptions o;
  o.time_limit_s = 1e-9;
  EXPECT_THAT(infeasible_message([&] { (void)plan_field(field, layout, v, o); }), HasSubstr("time limit"));
  // The error names the option by its key, for a front end to name as its user sets it.
  try {
    (void)plan_field(field, layout, v, o);
    ADD_FAILURE() << "planned within 1 ns";
  } catch (const Error& e) {
    EXPECT_EQ(e.options(), std::vector<std::string>{"PlanOptions::time_limit_s"});
    EXPECT_THAT(e.respelled([](std::string_view) { return std::string("--time-limit"); }).what(), HasSubstr("s (--time-limit), at"));
  }
}

// Every range PlanOptions::validate checks: the first value out of range is
// refused as bad input with its key in the error; a value at the edge of its
// range is accepted.
TEST(PlanOptionsValidate, RefusesEachValueOutOfItsRangeByItsKey) {
  const auto key_of = [](const PlanOptions& o) -> std::string {
    try {
      o.validate();
      return "";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::bad_input);
      EXPECT_EQ(e.options().size(), 1u);
      return e.options().empty() ? "?" : e.options().front();
    }
  };
  EXPECT_EQ(key_of(PlanOptions{}), "");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::pair<std::function<void(PlanOptions&)>, std::string>> cases = {
      {[](PlanOptions& o) { o.lane_speed_mps = 0.0; }, "PlanOptions::lane_speed_mps"},
      {[&](PlanOptions& o) { o.lane_speed_mps = nan; }, "PlanOptions::lane_speed_mps"},
      {[](PlanOptions& o) { o.limits.transition_speed_mps = 20.5; }, "PlanOptions::limits.transition_speed_mps"},
      {[](PlanOptions& o) { o.limits.transit_speed_mps = -1.0; }, "PlanOptions::limits.transit_speed_mps"},
      {[](PlanOptions& o) { o.limits.max_lateral_accel_mps2 = 0.0; }, "PlanOptions::limits.max_lateral_accel_mps2"},
      {[](PlanOptions& o) { o.sample_spacing_m = 5.01; }, "PlanOptions::sample_spacing_m"},
      {[](PlanOptions& o) { o.transition.ompl_collision_checks = 0; }, "PlanOptions::transition.ompl_collision_checks"},
      {[](PlanOptions& o) { o.ompl_retry_collision_checks = 100000001; }, "PlanOptions::ompl_retry_collision_checks"},
      {[](PlanOptions& o) { o.transit_collision_checks = 100000001; }, "PlanOptions::transit_collision_checks"},
      {[](PlanOptions& o) { o.time_limit_s = -1.0; }, "PlanOptions::time_limit_s"},
      {[&](PlanOptions& o) {
         o.start = Pose2{nan, 0.0, 0.0};
       },
       "PlanOptions::start"},
      {[&](PlanOptions& o) {
         o.end = Pose2{0.0, 0.0, nan};
       },
       "PlanOptions::end"},
  };
  for (const auto& [change, key] : cases) {
    PlanOptions o;
    change(o);
    EXPECT_EQ(key_of(o), key);
  }
  PlanOptions edges;
  edges.lane_speed_mps = 20.0;
  edges.sample_spacing_m = 5.0;
  edges.transit_collision_checks = 0;
  edges.time_limit_s = 0.0;
  edges.transition.ompl_collision_checks = 1;
  EXPECT_EQ(key_of(edges), "");
  PlanOptions named;
  named.sample_spacing_m = 0.0;
  EXPECT_THAT([&] { named.validate(); },
              testing::ThrowsMessage<Error>(testing::StrEq("PlanOptions::sample_spacing_m must be in (0, 5] m")));
}

}  // namespace
}  // namespace rowpilot::planner

namespace rowpilot::planner {
namespace {

// Bands of voxels `top_m` tall and 0.3 m wide across the field at each of `xs_m`.
std::filesystem::path voxel_bands(const maps::Field& f, const std::vector<double>& xs_m, double top_m, const std::string& name) {
  return test::write_voxel_bands(f, xs_m, top_m, std::filesystem::temp_directory_path() / "rowpilot_plan_tests" / name);
}

// Six 20 m rows with an 8 m headland, whose turns reach into the east headland.
maps::SyntheticFieldSpec headland_spec() {
  maps::SyntheticFieldSpec spec;
  spec.rows = 6;
  spec.spacing_m = 2.5;
  spec.length_m = 20.0;
  spec.headland_m = 8.0;
  return spec;
}

TEST(PlanOctomap, AVoxelWallAcrossTheHeadlandIsPlannedAroundOrNamed) {
  const maps::SyntheticFieldSpec spec = headland_spec();
  const maps::Field open = maps::generate_field(spec);
  const VehicleProfile v = test::paper_prototype();
  const Planned free_plan = plan_of(open);
  const double reach = test::furthest_east(free_plan.plan.trajectory, v.geometry);
  ASSERT_GT(reach, spec.length_m + 1.0);  // the turns use the east headland

  // A wall just inside where the turns reached: they must keep short of it.
  maps::Field walled = open;
  const double wall = reach - 0.6;
  walled.octomap_path = voxel_bands(open, {wall}, 1.5, "wall.bt").string();
  const Planned p = plan_of(walled);
  EXPECT_LT(test::furthest_east(p.plan.trajectory, v.geometry), wall);
  check_all(p);

  // Walls just beyond both ends of the rows leave no way from one lane to
  // the next, nor from the entrance into any: refused, naming the voxels.
  maps::Field shut = open;
  shut.octomap_path = voxel_bands(open, {-0.9, spec.length_m + 0.6}, 1.5, "shut.bt").string();
  EXPECT_THAT(infeasible_message([&] { (void)plan_of(shut); }), HasSubstr("the OctoMap's voxels"));
}

}  // namespace
}  // namespace rowpilot::planner

namespace rowpilot::planner {
namespace {

TEST(PlanLowCrop, StraddledRowsAreDrivenOverButNeverUnderAWheel) {
  maps::SyntheticFieldSpec spec;
  spec.rows = 6;
  spec.spacing_m = 1.0;
  spec.length_m = 15.0;
  spec.headland_m = 4.0;
  spec.row_width_m = 0.2;
  spec.row_height_m = 0.15;  // below the prototype's 0.25 m clearance
  const Planned p = plan_of(maps::generate_field(spec));
  ASSERT_TRUE(p.layout.low_crop);
  for (const maps::Lane& l : p.layout.lanes) ASSERT_EQ(l.kind, maps::LaneKind::straddle);
  check_all(p);
  const Geometry& g = test::paper_prototype().geometry;
  EXPECT_TRUE(test::WheelsOffEveryCanopy(p.plan.trajectory, p.field, g));
  // The body does pass over the canopies: the lanes run along the plant lines.
  std::size_t over = 0;
  for (const TrajectorySample& s : p.plan.trajectory.samples) {
    for (const maps::Row& r : p.field.rows) over += maps::canopy_distance_m(r, {s.x_m, s.y_m}) < 0.0;
  }
  EXPECT_GT(over, p.plan.trajectory.samples.size() / 2);
}

TEST(PlanLowCrop, LowVoxelsStopTheWheelsNotTheBody) {
  const maps::Field open = maps::generate_field(headland_spec());
  const Geometry& g = test::paper_prototype().geometry;
  const double reach = test::furthest_east(plan_of(open).plan.trajectory, g);
  // Low crop (0.2 m, under the 0.25 m clearance) across the east headland
  // where the turns reached: no wheel crosses onto it.
  const double band = reach - 0.3;
  maps::Field low = open;
  low.octomap_path = voxel_bands(open, {band}, 0.2, "low_band.bt").string();
  const Planned p = plan_of(low);
  ASSERT_TRUE(p.layout.low_crop);
  check_all(p);
  double wheels_east = -INFINITY;
  for (const TrajectorySample& s : p.plan.trajectory.samples) {
    for (const Wheel w : kWheels) wheels_east = std::max(wheels_east, test::wheel_at(s, g, w).x);
  }
  EXPECT_LT(wheels_east + std::hypot(g.wheel_radius_m, 0.5 * g.wheel_width_m), band);
  // The same band 1 m tall keeps the whole body short of it.
  maps::Field tall = open;
  tall.octomap_path = voxel_bands(open, {band}, 1.0, "tall_band.bt").string();
  const Planned q = plan_of(tall);
  EXPECT_FALSE(q.layout.low_crop);
  EXPECT_LT(test::furthest_east(q.plan.trajectory, g), band);
}

}  // namespace
}  // namespace rowpilot::planner
