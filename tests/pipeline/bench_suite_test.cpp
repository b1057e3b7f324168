// The benchmark pipeline: the documented conditions, seeded runs that repeat
// per seed and differ between seeds whatever the thread count, the seed
// statistics' order-statistic interval, and cells the controller cannot
// drive reported as such.

#include "rowpilot/pipeline/bench_suite.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "support/test_data.hpp"

namespace rowpilot::pipeline {
namespace {

TEST(BenchSuite, TheConditionsAreTheDocumentedOnes) {
  const BenchCondition base = base_condition();
  EXPECT_EQ(base.speed_mps, 1.0);
  EXPECT_EQ(base.sim.pose_noise_m, 0.02);
  EXPECT_EQ(base.sim.latency_s, 0.05);
  EXPECT_EQ(base.sim.mu, 0.8);
  EXPECT_EQ(base.sim.body, tracker::BodyModel::tyres);
  EXPECT_EQ(bench_conditions("base").size(), 1u);
  const std::vector<BenchCondition> sweep = bench_conditions("sweep");
  std::vector<std::string> names;
  for (const BenchCondition& c : sweep) names.push_back(c.name);
  EXPECT_THAT(names,
              testing::ElementsAre("base", "0.5 m/s", "2.0 m/s", "2.778 m/s", "5 deg side slope", "10 deg side slope", "wet (mu 0.4)",
                                   "rtk error", "rtk, fix lost 60/h", "latency 0 ms", "latency 100 ms", "hard field"));
  EXPECT_EQ(sweep[5].sim.side_slope_rad, deg_to_rad(10.0));
  EXPECT_EQ(sweep[7].sim.pose_error, tracker::PoseErrorKind::rtk);
  EXPECT_THROW((void)bench_conditions("nightly"), Error);
}

TEST(BenchSuite, SeededRunsRepeatPerSeedDifferBetweenSeedsAndDoNotDependOnThreads) {
  const VehicleProfile v = test::paper_prototype();
  BenchSetup setup;
  setup.controllers = {"4ws", "pure-pursuit"};
  setup.seeds = 3;
  const std::vector<BenchCondition> base = bench_conditions("base");
  const BenchSuite a = run_bench_suite(v, base, setup);
  setup.jobs = 2;
  std::vector<std::size_t> progress;
  const BenchSuite b = run_bench_suite(v, base, setup, [&](std::size_t done, std::size_t) { progress.push_back(done); });
  ASSERT_EQ(a.cells.size(), b.cells.size());
  ASSERT_EQ(a.cells.size(), 5u * 2u);
  for (std::size_t k = 0; k < a.cells.size(); ++k) {
    EXPECT_EQ(a.cells[k].not_driveable, b.cells[k].not_driveable);
    ASSERT_EQ(a.cells[k].runs.size(), b.cells[k].runs.size());
    for (std::size_t s = 0; s < a.cells[k].runs.size(); ++s)
      EXPECT_EQ(a.cells[k].runs[s].cross_track_rms_m, b.cells[k].runs[s].cross_track_rms_m);
    if (a.cells[k].runs.size() >= 2) {
      EXPECT_NE(a.cells[k].runs[0].cross_track_rms_m, a.cells[k].runs[1].cross_track_rms_m);
    }
  }
  // The front-steered baseline is not run where it cannot drive, and says why.
  int refused = 0;
  for (const BenchCell& c : a.cells) {
    if (c.controller == "pure-pursuit" && !c.not_driveable.empty()) {
      ++refused;
      EXPECT_TRUE(c.runs.empty());
    }
  }
  EXPECT_EQ(refused, 2);  // the U-turn (too tight) and the crab shift
  ASSERT_FALSE(progress.empty());
  EXPECT_EQ(progress.back(), 3u * (5u + 3u));
  // Seed 1's run is the one a run with seed 1 alone gives.
  tracker::SimOptions one = base.front().sim;
  one.seed = 1;
  const tracker::TrackerConfig c{"4ws", {}, one.latency_s, 1};
  EXPECT_EQ(tracker::run_closed_loop(a.scenarios[0][0].plan, v, c, one).metrics.cross_track_rms_m, a.cells[0].runs[0].cross_track_rms_m);
}

TEST(BenchSuite, SeedStatisticsUseOrderStatisticsOfTheBinomial) {
  std::vector<double> v;
  for (int k = 20; k >= 1; --k) v.push_back(k);
  const SeedStats s = seed_stats(v);
  EXPECT_EQ(s.median, 10.5);
  EXPECT_EQ(s.ci_lo, 6.0);  // for 20 values the 6th and 15th cover the median with 95.9 %
  EXPECT_EQ(s.ci_hi, 15.0);
  EXPECT_EQ(s.p95, 19.0);
  EXPECT_EQ(s.max, 20.0);
  const SeedStats few = seed_stats({3.0, 1.0, 2.0});
  EXPECT_EQ(few.median, 2.0);
  EXPECT_EQ(few.ci_lo, 1.0);  // too few for a 95 % interval inside: the whole range
  EXPECT_EQ(few.ci_hi, 3.0);
}

TEST(BenchSuite, UnknownControllersAndGainsAreRefused) {
  const VehicleProfile v = test::paper_prototype();
  BenchSetup setup;
  setup.controllers = {"fly"};
  EXPECT_THAT([&] { (void)run_bench_suite(v, bench_conditions("base"), setup); },
              testing::ThrowsMessage<Error>(testing::HasSubstr("'fly'")));
  setup.controllers = {"4ws"};
  setup.gains = {{"k_stanley", 1.0}};
  EXPECT_THAT([&] { (void)run_bench_suite(v, bench_conditions("base"), setup); },
              testing::ThrowsMessage<Error>(testing::HasSubstr("k_stanley")));
}

}  // namespace
}  // namespace rowpilot::pipeline
