// The smoother on one serpentine run of N points (straights and counter-phase
// U-turns at 2 m radius, planned with a stop at every joint), 0.1 m apart, in
// open space and between posts: Ceres problem, solve and re-timing. Target:
// 1,000 points under 50 ms in open space.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/maps/grid.hpp"
#include "rowpilot/planner/plan.hpp"
#include "rowpilot/planner/smoother.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"

namespace {

using namespace rowpilot;
using namespace rowpilot::planner;

const VehicleProfile& vehicle() {
  static const VehicleProfile v = load_vehicle_profile(ROWPILOT_SOURCE_DIR "/examples/vehicles/paper_prototype.yaml");
  return v;
}

Maneuver serpentine(double length_m) {
  Maneuver m;
  const double r = 2.0;
  double total = 0.0;
  for (int k = 0; total < length_m; ++k) {
    Primitive s;
    s.kind = PrimitiveKind::straight;
    s.length_m = 4.0;
    Primitive a;
    a.kind = PrimitiveKind::arc;
    a.curvature_1pm = (k % 2 == 0 ? 1.0 : -1.0) / r;
    a.length_m = kPi * r;
    m.primitives.push_back(s);
    m.primitives.push_back(a);
    total += s.length_m + a.length_m;
  }
  return m;
}

// The serpentine of about `points` samples 0.1 m apart, planned from the
// origin heading east, and a 0.1 m grid around it.
struct Serpentine {
  explicit Serpentine(double points) : maneuver(serpentine(0.1 * points)) {
    append_maneuver(trajectory, {0.0, 0.0, 0.0}, maneuver, false, model, 0.1, 0);
    grid.origin_m = {-6.0, -6.0};
    grid.resolution_m = 0.1;
    grid.width = 140;
    grid.height = static_cast<int>((0.1 * points / 10.0 * 4.0 + 20.0) / 0.1);
  }
  MotionModel model{vehicle(), {}};
  Maneuver maneuver;
  planner::Trajectory trajectory;
  maps::GridSpec grid;
};

void BM_Smooth(benchmark::State& state) {
  const Serpentine run(static_cast<double>(state.range(0)));
  const MotionModel& model = run.model;
  const planner::Trajectory& t = run.trajectory;
  const maps::DistanceField distance{maps::OccupancyGrid(run.grid, false)};
  const FootprintChecker checker(distance, vehicle().geometry, 0.02);
  SmoothResult r;
  for (auto _ : state) {
    r = smooth(t, model, checker, {});
    benchmark::DoNotOptimize(r);
  }
  state.counters["points"] = static_cast<double>(t.samples.size());
  state.counters["time_before_s"] = r.before.duration_s;
  state.counters["time_after_s"] = r.after.duration_s;
  state.counters["stops_after"] = r.after.stops;
}
BENCHMARK(BM_Smooth)->Arg(100)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

// The same serpentine between posts: a post (0.15 m radius) 0.75 m to the
// left of every metre of its straights, from 1.5 m after their start to 1.5 m
// before their end (clear of the turning body), so every
// point near one carries the clearance residuals too.
void BM_SmoothNearObstacles(benchmark::State& state) {
  const Serpentine run(static_cast<double>(state.range(0)));
  const MotionModel& model = run.model;
  const Maneuver& m = run.maneuver;
  const planner::Trajectory& t = run.trajectory;
  const maps::GridSpec& g = run.grid;
  maps::OccupancyGrid grid(g, false);
  int posts = 0;
  Pose2 at{0.0, 0.0, 0.0};
  for (const Primitive& p : m.primitives) {
    if (p.kind == PrimitiveKind::straight) {
      for (double u = 1.5; u <= p.length_m - 1.5 + 1e-9; u += 1.0) {
        const Pose2 q = advance(at, p, u);
        const double px = q.x_m - 0.75 * std::sin(q.yaw_rad), py = q.y_m + 0.75 * std::cos(q.yaw_rad);
        // The cells within the post's square.
        const auto cell = [&](double v, double origin, int size) {
          return std::clamp(static_cast<int>(std::floor((v - origin) / g.resolution_m)), 0, size - 1);
        };
        for (int iy = cell(py - 0.2, g.origin_m.y, g.height); iy <= cell(py + 0.2, g.origin_m.y, g.height); ++iy) {
          for (int ix = cell(px - 0.2, g.origin_m.x, g.width); ix <= cell(px + 0.2, g.origin_m.x, g.width); ++ix) {
            const double cx = g.origin_m.x + (ix + 0.5) * g.resolution_m, cy = g.origin_m.y + (iy + 0.5) * g.resolution_m;
            if (std::hypot(cx - px, cy - py) <= 0.15) grid.set(ix, iy, true);
          }
        }
        ++posts;
      }
    }
    at = advance(at, p, p.kind == PrimitiveKind::pivot ? 1.0 : p.length_m);
  }
  const maps::DistanceField distance{grid};
  const FootprintChecker checker(distance, vehicle().geometry, 0.02);
  SmoothResult r;
  for (auto _ : state) {
    r = smooth(t, model, checker, {});
    benchmark::DoNotOptimize(r);
  }
  state.counters["points"] = static_cast<double>(t.samples.size());
  state.counters["posts"] = posts;
  state.counters["min_clearance_before_m"] = r.before.min_clearance_m;
  state.counters["min_clearance_after_m"] = r.after.min_clearance_m;
  state.counters["time_before_s"] = r.before.duration_s;
  state.counters["time_after_s"] = r.after.duration_s;
  state.counters["runs_refused"] = r.runs_refused;
}
BENCHMARK(BM_SmoothNearObstacles)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);

}  // namespace
