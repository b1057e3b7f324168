// Planner benchmarks (targets in bench/README.md):
//  - adjacent-lane transitions at 0.5, 0.75 and 1.0 m lane spacing: rowpilot's
//    4WIS transition planner against the baseline of OMPL's stock
//    ReedsSheppStateSpace at the same vehicle's front-only Ackermann radius
//    (its analytic curve, and RRTConnect within the same time budget when that
//    collides), reporting planning time, path length, time to drive and the
//    headland depth each needs;
//  - whole fields of 20, 100 and 400 lanes, route and every transition;
//  - a sweep of generated fields: success rate, median and worst plan time;
//  - replanning round an obstacle reported while the vineyard is driven.

#include <benchmark/benchmark.h>

#include <ompl/base/ScopedState.h>
#include <ompl/base/goals/GoalState.h>
#include <ompl/base/spaces/ReedsSheppStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/maps/generator.hpp"
#include "rowpilot/maps/grid.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/pipeline/field_plan.hpp"
#include "rowpilot/pipeline/plan_report.hpp"
#include "rowpilot/planner/plan.hpp"
#include "rowpilot/planner/replan.hpp"
#include "rowpilot/planner/transition.hpp"
#include "rowpilot/tracker/obstacle_guard.hpp"
#include "rowpilot/tracker/simulator.hpp"
#include "rowpilot/tracker/tracker.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"
#include "support/field_sweep.hpp"
#include "transition_problem.hpp"

namespace {

using namespace rowpilot;
using namespace rowpilot::planner;
namespace ob = ompl::base;
namespace og = ompl::geometric;

const VehicleProfile& vehicle() {
  static const VehicleProfile v = load_vehicle_profile(ROWPILOT_SOURCE_DIR "/examples/vehicles/paper_prototype.yaml");
  return v;
}

struct Headland {
  explicit Headland(double spacing)
      : spacing_m(spacing), distance(bench::headland_grid(spacing)), checker(distance, vehicle().geometry, 0.02) {}
  TransitionRequest request() const {
    TransitionRequest r{{0.0, 0.0, 0.0}, {0.0, spacing_m}, kPi, true, "a -> b"};
    const RunOuts e = runout_depths(checker, r);
    r.exit_clear_m = e.exit_m;
    r.entry_clear_m = e.entry_m;
    return r;
  }
  double spacing_m;
  maps::DistanceField distance;
  FootprintChecker checker;
};

void report(benchmark::State& state, const Maneuver& m, double drive_s) {
  state.counters["length_m"] = m.length_m();
  state.counters["drive_s"] = drive_s;
  state.counters["depth_m"] = headland_depth_m({0, 0, 0}, m, vehicle().geometry);
}

void BM_Transition4wis(benchmark::State& state) {
  const Headland h(static_cast<double>(state.range(0)) / 100.0);
  const MotionModel model(vehicle(), {});
  const TransitionRequest r = h.request();
  TransitionPlan plan;
  for (auto _ : state) {
    plan = plan_transition(r, model, &h.checker, {});
    benchmark::DoNotOptimize(plan);
  }
  if (!plan.chosen) {
    state.SkipWithError(plan.reason.c_str());
    return;
  }
  const Candidate& c = plan.candidates[*plan.chosen];
  report(state, c.maneuver, c.time_s);
  state.SetLabel(std::string(to_string(c.family)));
}
BENCHMARK(BM_Transition4wis)->Arg(50)->Arg(75)->Arg(100)->Unit(benchmark::kMillisecond);

// Baseline: the stock Reeds-Shepp space at the front-only Ackermann radius.
// Its analytic curve first (as a car planner would); stock RRTConnect with a
// 0.5 s budget (stock OMPL counts time) when that curve collides.
void BM_TransitionReedsSheppFrontOnly(benchmark::State& state) {
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  const Headland h(static_cast<double>(state.range(0)) / 100.0);
  const MotionModel model(vehicle(), {});
  const double radius = model.capabilities().min_radius_ackermann_m + 1e-3;
  const auto setup = bench::reeds_shepp_setup(radius, h.checker, h.spacing_m);
  og::SimpleSetup& ss = *setup;
  const auto space = std::static_pointer_cast<ob::ReedsSheppStateSpace>(ss.getStateSpace());
  const ob::State* start = ss.getProblemDefinition()->getStartState(0);
  const ob::State* goal = ss.getProblemDefinition()->getGoal()->as<ob::GoalState>()->getState();
  ss.setPlanner(std::make_shared<og::RRTConnect>(ss.getSpaceInformation()));
  double length = 0.0;
  bool solved = false;
  for (auto _ : state) {
    if (ss.getSpaceInformation()->checkMotion(start, goal)) {
      length = space->distance(start, goal);
      solved = true;
      continue;
    }
    ss.clear();
    solved = ss.solve(0.5) == ob::PlannerStatus::EXACT_SOLUTION;
    if (solved) {
      ss.simplifySolution(0.25);
      length = ss.getSolutionPath().length();
    }
  }
  if (!solved) {
    state.SkipWithError("no solution within 0.5 s");
    return;
  }
  // Drive time on the same cost model: arcs at this radius and straights,
  // stopping to re-steer at every joint (the last path found).
  Maneuver m;
  const og::PathGeometric path =
      ss.haveExactSolutionPath() ? ss.getSolutionPath() : og::PathGeometric(ss.getSpaceInformation(), start, goal);
  for (unsigned i = 0; i + 1 < static_cast<unsigned>(path.getStateCount()); ++i) {
    const auto rs = space->reedsShepp(path.getState(i), path.getState(i + 1));
    for (int k = 0; k < 5; ++k) {
      if (rs.type_[k] == ob::ReedsSheppStateSpace::RS_NOP || std::abs(rs.length_[k]) < 1e-12) continue;
      Primitive p;
      p.direction = rs.length_[k] > 0 ? planner::DrivingDirection::forward : planner::DrivingDirection::reverse;
      p.length_m = std::abs(rs.length_[k]) * radius;
      const double sign = rs.length_[k] > 0 ? 1.0 : -1.0;
      if (rs.type_[k] == ob::ReedsSheppStateSpace::RS_STRAIGHT) {
        p.kind = PrimitiveKind::straight;
      } else {
        p.kind = PrimitiveKind::arc;
        p.curvature_1pm = (rs.type_[k] == ob::ReedsSheppStateSpace::RS_LEFT ? sign : -sign) / radius;
      }
      m.primitives.push_back(p);
    }
  }
  const auto cost = model.cost(m);
  report(state, m, cost ? cost->time_s : 0.0);
  state.counters["length_m"] = length;
}
BENCHMARK(BM_TransitionReedsSheppFrontOnly)->Arg(50)->Arg(75)->Arg(100)->Unit(benchmark::kMillisecond);

// Whole fields: N straight rows 1.2 m apart (0.2 m canopies), 40 m long, 6 m headland.
void BM_PlanField(benchmark::State& state) {
  maps::SyntheticFieldSpec spec;
  spec.rows = static_cast<int>(state.range(0)) + 1;
  spec.spacing_m = 1.2;
  spec.row_width_m = 0.2;
  spec.length_m = 40.0;
  spec.headland_m = 6.0;
  const maps::Field field = maps::generate_field(spec);
  maps::LaneOptions lo;
  lo.edge_lanes = false;
  const maps::FieldLayout layout = maps::derive_layout(field, vehicle(), lo);
  PlanOptions o;
  o.start = Pose2{-3.0, -3.0, 0.0};
  for (auto _ : state) benchmark::DoNotOptimize(plan_field(field, layout, vehicle(), o));
  state.counters["lanes"] = static_cast<double>(layout.lanes.size());
}
BENCHMARK(BM_PlanField)->Arg(20)->Arg(100)->Arg(400)->Unit(benchmark::kMillisecond);

// The lane-to-lane transitions against their kinematic lower bounds
// (pipeline::lane_transition_timings): their total time over the bounds'
// total, and the worst single ratio.
void report_bounds(benchmark::State& state, const Plan& plan, const MotionLimits& limits) {
  const pipeline::TimingTotals lt = pipeline::totals(pipeline::lane_transition_timings(plan, MotionModel(vehicle(), limits)));
  state.counters["lane_transitions"] = static_cast<double>(lt.count);
  state.counters["lane_transitions_s"] = lt.time_s;
  state.counters["bound_s"] = lt.bound_s;
  state.counters["over_bound"] = lt.ratio();
  state.counters["worst_over_bound"] = lt.worst_ratio;
}

// A bundled field from file to trajectory as `rowpilot plan` makes it with
// the defaults: 0 without smoothing (--no-smooth), 1 smoothed (the wheels
// turning as the robot rolls). Counters: the drive time, the time in
// transitions, the stops, the metres driven backwards, and the lane-to-lane
// transitions against their kinematic lower bounds.
void plan_bundled(benchmark::State& state, const char* file) {
  const bool smoothed = state.range(0) != 0;
  pipeline::PlanJob job;
  if (!smoothed) job.smooth.reset();
  Plan plan;
  for (auto _ : state) {
    const pipeline::PreparedField field = pipeline::prepare_field(std::string(ROWPILOT_SOURCE_DIR "/examples/fields/") + file, vehicle());
    plan = pipeline::plan_field(field, job).plan;
  }
  const Trajectory& t = plan.trajectory;
  double transitions = 0.0, transits = 0.0;
  int stops = 0;
  for (std::size_t i = 1; i < t.samples.size(); ++i) {
    const TrajectorySample &a = t.samples[i - 1], &b = t.samples[i];
    if (b.kind == SegmentKind::transition) transitions += b.t_s - a.t_s;
    if (b.kind == SegmentKind::transit) transits += b.t_s - a.t_s;
    if (i + 1 < t.samples.size() && b.speed_mps == 0.0 && b.yaw_rate_radps == 0.0 && (a.speed_mps > 0.0 || a.yaw_rate_radps != 0.0))
      ++stops;
  }
  const ReverseStats back = reverse_stats(t);
  state.counters["drive_s"] = t.duration_s();
  state.counters["transitions_s"] = transitions;
  state.counters["transits_s"] = transits;
  state.counters["stops"] = stops;
  state.counters["reversed_m"] = back.lanes_m + back.transitions_m;
  report_bounds(state, plan, job.plan.limits);
}
void BM_PlanVineyard(benchmark::State& state) { plan_bundled(state, "jojos_vineyard.geojson"); }
BENCHMARK(BM_PlanVineyard)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(1);
void BM_PlanExampleField(benchmark::State& state) { plan_bundled(state, "example_local.geojson"); }
BENCHMARK(BM_PlanExampleField)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

namespace {

// The planner over a sweep of generated fields (tests/support/field_sweep.hpp,
// up to 120 rows of up to 300 m): the share planned whole, with unreachable
// lanes, without a lane or with none reachable, and the median and worst
// time from field to plan (lanes, grid, route, every transition; smoothing
// is bench_smoother's), and the median and worst field's lane-to-lane
// transitions over their kinematic lower bounds. ROWPILOT_SWEEP_FIELDS sets
// the number of fields (60).
void BM_PlanSweep(benchmark::State& state) {
  const char* env = std::getenv("ROWPILOT_SWEEP_FIELDS");
  const int fields = env != nullptr ? std::max(1, std::atoi(env)) : 60;
  std::vector<double> seconds, over_bound;
  int whole = 0, partial = 0, no_lane = 0, unreachable = 0;
  for (auto _ : state) {
    test::FieldSweep sweep(vehicle().geometry, 20261216, {120, 300.0});
    seconds.clear();
    over_bound.clear();
    whole = partial = no_lane = unreachable = 0;
    for (int i = 0; i < fields; ++i) {
      const maps::Field field = maps::generate_field(sweep.next(i));
      const auto t0 = std::chrono::steady_clock::now();
      try {
        const maps::FieldLayout layout = maps::derive_layout(field, vehicle());
        PlanOptions o;
        o.allow_partial = true;
        const Plan plan = plan_field(field, layout, vehicle(), o);
        (plan.skipped.empty() ? whole : partial) += 1;
        const pipeline::TimingTotals lt = pipeline::totals(pipeline::lane_transition_timings(plan, MotionModel(vehicle(), o.limits)));
        if (lt.count > 0) over_bound.push_back(lt.ratio());
      } catch (const Error& e) {
        (std::string(e.what()).find("no lane is wide enough") != std::string::npos ? no_lane : unreachable) += 1;
      }
      seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  }
  std::sort(seconds.begin(), seconds.end());
  state.counters["fields"] = fields;
  state.counters["whole_pct"] = 100.0 * whole / fields;
  state.counters["partial_pct"] = 100.0 * partial / fields;
  state.counters["no_lane_pct"] = 100.0 * no_lane / fields;
  state.counters["unreachable_pct"] = 100.0 * unreachable / fields;
  state.counters["median_s"] = seconds[seconds.size() / 2];
  state.counters["worst_s"] = seconds.back();
  // Per field, its lane-to-lane transitions' time over their lower bounds (as planned, unsmoothed).
  std::sort(over_bound.begin(), over_bound.end());
  if (!over_bound.empty()) {
    state.counters["over_bound_median"] = over_bound[over_bound.size() / 2];
    state.counters["over_bound_worst"] = over_bound.back();
  }
}
BENCHMARK(BM_PlanSweep)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace

namespace {

// Replanning while the robot drives the vineyard's plan (100k samples): from
// an obstacle report to the first SETPOINT the tracker sends after it. The
// robot is driven on the simulator (mpc, the default tracker) to a point
// of the plan; then each iteration reports a disc on the path ahead, lets
// the ObstacleGuard take it (the sweep of the whole path ahead, the dodge
// with its splice and the new path's reference, or the hold where no dodge
// fits) and takes one control step; the path and the guard are put back
// outside the timing. Cases: 0, in a lane, 0.5 m off the line near a row
// (dodged); 1, in a headland turn, on the path (held: it is not a lane);
// 2, on the transit from the start (held). Counters: the median and 95th
// percentile latency, and whether it dodged.
struct ReplanScene {
  pipeline::PreparedField field;
  std::shared_ptr<const tracker::PathReference> path;
  std::shared_ptr<const Replanner> replanner;
};

const ReplanScene& replan_scene() {
  static const ReplanScene scene = [] {
    ReplanScene s{pipeline::prepare_field(std::string(ROWPILOT_SOURCE_DIR "/examples/fields/jojos_vineyard.geojson"), vehicle()), {}, {}};
    s.path = std::make_shared<const tracker::PathReference>(pipeline::plan_field(s.field).plan.trajectory);
    s.replanner = std::make_shared<const Replanner>(s.field.layout, vehicle());
    return s;
  }();
  return scene;
}

// Where the robot stands and where the obstacle is, by case: sample indices of the plan.
std::pair<std::size_t, std::size_t> replan_case(const Trajectory& t, int which) {
  const auto& S = t.samples;
  std::size_t lane_starts = 0, i = 1;
  for (; i < S.size(); ++i) {  // the fourth lane of the route
    if (S[i].kind == SegmentKind::lane && S[i - 1].kind != SegmentKind::lane && ++lane_starts == 4) break;
  }
  if (which == 0) return {i + 80, i + 200};  // 8 m into the lane, the obstacle 12 m on
  if (which == 1) {
    while (i < S.size() && S[i].kind == SegmentKind::lane) ++i;
    return {i - 60, i + 25};  // 6 m before the lane's end, the obstacle 2.5 m into the turn
  }
  return {30, 110};  // on the transit from the start
}

void BM_Replan(benchmark::State& state) {
  const ReplanScene& scene = replan_scene();
  const Trajectory& plan = scene.path->trajectory();
  const auto [at, where] = replan_case(plan, static_cast<int>(state.range(0)));
  const double dt = 0.02;
  tracker::PathTracker tracker = tracker::make_tracker(scene.path, vehicle(), tracker::TrackerConfig{}, dt);
  tracker::Simulator sim(vehicle(), tracker::SimOptions{}, plan.samples.front().pose());
  while (!tracker.finished() && tracker.sample() < at) {
    const tracker::StepResult r = tracker.step(sim.measured_pose(), sim.wheels());
    sim.command(r.setpoints);
    sim.advance(sim.time_s() + dt);
  }
  const TrajectorySample& o = plan.samples[where];
  const double lateral = state.range(0) == 0 ? 0.5 : 0.0, radius = state.range(0) == 0 ? 0.08 : 0.3;
  const Vec2 centre{o.x_m - lateral * std::sin(o.heading_rad), o.y_m + lateral * std::cos(o.heading_rad)};
  tracker::ObstacleGuard guard(vehicle());
  guard.set_replanner(scene.replanner);
  const Pose2 seen = sim.measured_pose();
  std::vector<double> ms;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    guard.report(maps::disc_obstacle("o", centre, radius), sim.time_s());
    guard.update(tracker, sim.time_s(), sim.wheels());
    const tracker::StepResult r = tracker.step(seen, sim.wheels());
    benchmark::DoNotOptimize(r);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    state.PauseTiming();
    (void)tracker.replace_path(scene.path, tracker.sample() + 2);
    guard.report(maps::clear_obstacle("o"), sim.time_s());
    guard.update(tracker, sim.time_s(), sim.wheels());
    state.ResumeTiming();
  }
  std::sort(ms.begin(), ms.end());
  state.counters["median_ms"] = ms[ms.size() / 2];
  state.counters["p95_ms"] = ms[std::min(ms.size() - 1, ms.size() * 95 / 100)];
  state.counters["dodges"] = static_cast<double>(guard.counts().dodges) / static_cast<double>(ms.size());
  state.counters["holds"] = static_cast<double>(guard.counts().holds) / static_cast<double>(ms.size());
  state.counters["reconnects"] = static_cast<double>(guard.counts().reconnects) / static_cast<double>(ms.size());
  for (const tracker::ObstacleEvent& e : guard.events()) {
    if (e.text.rfind("reported", 0) != 0) {
      state.SetLabel(e.text.substr(0, 160));
      break;
    }
  }
  state.counters["samples"] = static_cast<double>(plan.samples.size());
}
BENCHMARK(BM_Replan)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(40);

}  // namespace
