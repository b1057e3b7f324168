// Adding a controller touches its own file and one registration, nothing
// else: a controller defined here (as a file of tracker/src/controllers/
// defines one) and registered once is taken by the tracker, the closed-loop
// simulator, the benchmark suite, the gain checks and the listings the CLI
// and Python print. A binary of its own: the registration is process-wide.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/pipeline/bench_suite.hpp"
#include "rowpilot/tracker/controller.hpp"
#include "rowpilot/tracker/run.hpp"
#include "rowpilot/tracker/scenarios.hpp"
#include "support/test_data.hpp"

namespace rowpilot::tracker {
namespace {

using testing::HasSubstr;

// ---- the controller's file: its gains, its law, its factory and its info.

constexpr GainSpec kGains[] = {
    {"k_straight_1pm", 1.0, 0.1, 10.0, "heading and lateral gain (1/m)"},
};

// Drives the path's curvature, turns back toward the path's heading and
// crabs toward its line: the least a 4WS law can do.
class StraightOn final : public Controller {
 public:
  explicit StraightOn(const ControllerSetup& s) : Controller(s), k_(s.gains["k_straight_1pm"]) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "straight-on"; }
  [[nodiscard]] ControlOutput drive(const ControlContext& c) noexcept override {
    const double v = c.speed_mps;
    const double rel = c.reference.travel_rad - std::atan(k_ * c.reference.cross_track_m) - c.measured.yaw_rad;
    const double omega = v * (c.reference.curvature_1pm - k_ * angle_diff(c.measured.yaw_rad, c.reference.heading_rad));
    return realise(c, {v * std::cos(rel), v * std::sin(rel), omega});
  }

 private:
  double k_;
};

std::unique_ptr<Controller> make(const ControllerSetup& s) { return std::make_unique<StraightOn>(s); }

const ControllerInfo& straight_on_controller() {
  static const ControllerInfo info{
      "straight-on", "straight-on (a test's own)", "curvature feedforward, heading and lateral feedback", {true}, kGains, &make};
  return info;
}

// ---- the tests.

TEST(ControllerAddition, ItsFileAndOneRegistrationAreAllItTakes) {
  EXPECT_EQ(find_controller("straight-on"), nullptr);
  const std::size_t built_in = controllers().size();
  register_controller(straight_on_controller());  // the one line
  ASSERT_EQ(controllers().size(), built_in + 1);
  EXPECT_EQ(controllers().back(), &straight_on_controller());
  EXPECT_EQ(&controller_named("straight-on", "--controller"), &straight_on_controller());
  EXPECT_THAT(controller_names(), testing::EndsWith("or straight-on"));
  EXPECT_THAT([] { register_controller(straight_on_controller()); }, testing::ThrowsMessage<Error>(HasSubstr("'straight-on' is taken")));
  static const ControllerInfo nameless{"", "", "", {true}, kGains, &make};
  EXPECT_THROW(register_controller(nameless), Error);
  EXPECT_EQ(controllers().size(), built_in + 1);

  // Its gains are checked as every controller's are.
  const ControllerInfo* const taking[] = {&straight_on_controller()};
  EXPECT_NO_THROW(check_gains({{"k_straight_1pm", 2.0}}, taking));
  EXPECT_THAT([&] { check_gains({{"k_straight_1pm", 50.0}}, taking); }, testing::ThrowsMessage<Error>(HasSubstr("k_straight_1pm")));

  // The tracker and the closed-loop simulator drive with it.
  const VehicleProfile v = test::paper_prototype();
  const std::vector<Scenario> scenarios = default_scenarios(v);
  TrackerConfig config;
  config.controller = "straight-on";
  SimOptions sim;
  sim.pose_noise_m = 0.02;
  sim.latency_s = 0.05;
  config.latency_s = 0.05;
  const RunResult straight = run_closed_loop(scenarios.front().plan, v, config, sim);
  EXPECT_TRUE(straight.metrics.finished);
  EXPECT_LT(straight.metrics.cross_track_max_m, 0.1);
  EXPECT_EQ(why_not_driveable(straight_on_controller(), scenarios.front().plan, v), std::nullopt);

  // The benchmark suite runs it on every scenario, as it runs the built-ins.
  pipeline::BenchSetup setup;
  setup.controllers = {"straight-on", "4ws"};
  setup.seeds = 2;
  const pipeline::BenchSuite suite = run_bench_suite(v, pipeline::bench_conditions("base"), setup);
  EXPECT_EQ(suite.controllers, setup.controllers);
  std::size_t cells = 0;
  for (const pipeline::BenchCell& c : suite.cells) {
    if (c.controller != "straight-on") continue;
    ++cells;
    EXPECT_TRUE(c.not_driveable.empty()) << suite.scenarios[c.condition][c.scenario].name;
    EXPECT_EQ(c.runs.size(), 2u);
  }
  EXPECT_EQ(cells, scenarios.size());
  EXPECT_EQ(suite.cells.front().controller, "straight-on");
  EXPECT_EQ(suite.cells.front().finished, 2) << "the straight lane";
}

}  // namespace
}  // namespace rowpilot::tracker
