// The benchmark pipeline: the suite's documented conditions, and seeded runs
// that are reproducible per seed and differ between seeds.

#include "rowpilot/pipeline/bench_suite.hpp"

#include <gtest/gtest.h>

#include "support/test_data.hpp"

namespace rowpilot::pipeline {
namespace {

TEST(BenchSuite, TheDefaultConditionsAreTheDocumentedOnes) {
  const tracker::SimOptions so = default_bench_conditions(7);
  EXPECT_EQ(so.pose_noise_m, 0.02);
  EXPECT_EQ(so.latency_s, 0.05);
  EXPECT_EQ(so.slip_longitudinal, 0.05);
  EXPECT_EQ(so.seed, 7u);
}

TEST(BenchSuite, SeededRunsRepeatPerSeedAndDifferBetweenSeeds) {
  const VehicleProfile v = test::paper_prototype();
  const std::vector<tracker::Scenario> scenarios = tracker::default_scenarios(v);
  ASSERT_FALSE(scenarios.empty());
  const tracker::Scenario& straight = scenarios.front();
  const std::vector<SeededRuns> a = run_seeds(straight, v, default_bench_conditions(1), 2);
  const std::vector<SeededRuns> b = run_seeds(straight, v, default_bench_conditions(1), 2);
  ASSERT_EQ(a.size(), std::size(kBenchControllers));
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].controller, kBenchControllers[k]);
    ASSERT_EQ(a[k].metrics.size(), 2u);
    for (std::size_t s = 0; s < 2; ++s) EXPECT_EQ(a[k].metrics[s].cross_track_rms_m, b[k].metrics[s].cross_track_rms_m);
    // Another seed, other noise.
    EXPECT_NE(a[k].metrics[0].cross_track_rms_m, a[k].metrics[1].cross_track_rms_m);
  }
  // Seed 1's run is the one a run with seed 1 alone gives.
  tracker::SimOptions one = default_bench_conditions(1);
  EXPECT_EQ(tracker::run_closed_loop(straight.plan, v, kBenchControllers[0], one).metrics.cross_track_rms_m,
            a[0].metrics[0].cross_track_rms_m);
  EXPECT_TRUE(a[0].metrics[0].finished);
}

}  // namespace
}  // namespace rowpilot::pipeline
