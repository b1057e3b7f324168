#include "rowpilot/tracker/scenarios.hpp"

#include <cmath>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/planner/plan.hpp"
#include "rowpilot/planner/smoother.hpp"
#include "rowpilot/planner/transition.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"

namespace rowpilot::tracker {

using namespace planner;

namespace {

Primitive straight(double length, planner::DrivingDirection d = planner::DrivingDirection::forward) {
  Primitive p;
  p.kind = PrimitiveKind::straight;
  p.length_m = length;
  p.direction = d;
  return p;
}

// Samples of a maneuver, re-timed; `lane` marks lane samples.
planner::Trajectory build(const Maneuver& m, const MotionModel& model, planner::SegmentKind kind, int lane, double speed) {
  planner::Trajectory t;
  t.vehicle = model.profile().name;
  append_maneuver(t, {0.0, 0.0, 0.0}, m, false, model, 0.1, lane);
  for (planner::TrajectorySample& s : t.samples) s.kind = kind;
  return time_parametrize(t, model, speed);
}

// A sampled curve: curvature as a function of s, driven forwards.
planner::Trajectory curve(double length, double (*kappa)(double), const MotionModel& model, double speed) {
  planner::Trajectory t;
  t.vehicle = model.profile().name;
  double x = 0, y = 0, h = 0;
  const int n = static_cast<int>(length / 0.1);
  for (int i = 0; i <= n; ++i) {
    const double s = 0.1 * i;
    planner::TrajectorySample q;
    q.s_m = s, q.x_m = x, q.y_m = y, q.heading_rad = wrap_to_pi(h), q.curvature_1pm = kappa(s);
    q.t_s = s;  // re-timed below
    q.speed_mps = (i == 0 || i == n) ? 0.0 : 1.0;
    q.kind = planner::SegmentKind::lane;
    q.lane_id = 0;
    t.samples.push_back(q);
    // Midpoint integration of the heading over the step.
    const double hm = h + 0.5 * 0.1 * kappa(s);
    x += 0.1 * std::cos(hm), y += 0.1 * std::sin(hm);
    h += 0.1 * 0.5 * (kappa(s) + kappa(s + 0.1));
  }
  return time_parametrize(t, model, speed);
}

double row_curvature(double) { return 0.1; }
// Growing weave: amplitude 0 -> 1.2 1/m over 40 m, period 8 m.
double weave_curvature(double s) { return 1.2 * std::min(1.0, s / 40.0) * std::sin(2.0 * kPi * s / 8.0); }

planner::Trajectory transition_scenario(const MotionModel& model, HeadlandMode mode, double speed) {
  // Lane out (5 m east), the transition to the lane 2.4 m north, lane back (5 m).
  TransitionRequest r{{5.0, 0.0, 0.0}, {5.0, 2.4}, kPi, true, "scenario"};
  r.exit_clear_m = r.entry_clear_m = 0.0;
  TransitionOptions o;
  o.mode = mode;
  // As a plan that will be smoothed plans its curves: 25 % wider than the
  // tightest turn, so that the steering has room to correct in the turn.
  o.curve_headroom = 0.25;
  const TransitionPlan tp = plan_transition(r, model, nullptr, o);
  if (!tp.chosen) throw_infeasible("scenario transition: " + tp.reason);
  const Candidate& c = tp.candidates[*tp.chosen];
  Maneuver m;
  m.primitives.push_back(straight(5.0));
  m.primitives.insert(m.primitives.end(), c.maneuver.primitives.begin(), c.maneuver.primitives.end());
  m.primitives.push_back(straight(5.0, c.enters_reversed ? planner::DrivingDirection::reverse : planner::DrivingDirection::forward));
  return build(m, model, planner::SegmentKind::transition, 1, speed);
}

}  // namespace

std::vector<Scenario> default_scenarios(const VehicleProfile& profile, double speed_mps) {
  if (!(speed_mps > 0.0 && speed_mps <= profile.drive.max_speed_mps)) {
    throw_bad_input("the scenarios' speed must be in (0, " + fixed(profile.drive.max_speed_mps, 3) + "] m/s (the drive's limit), not " +
                    fixed(speed_mps, 3));
  }
  MotionLimits limits;
  limits.transition_speed_mps = speed_mps;
  const MotionModel model(profile, limits);
  std::vector<Scenario> out;
  out.push_back({"straight lane", build(Maneuver{{straight(20.0)}}, model, planner::SegmentKind::lane, 0, speed_mps), false});
  out.push_back({"curved row", curve(20.0, row_curvature, model, speed_mps), true});
  out.push_back({"headland U-turn", transition_scenario(model, HeadlandMode::uturn, speed_mps), true});
  out.push_back({"crab shift", transition_scenario(model, HeadlandMode::crab, speed_mps), true});
  out.push_back({"S-curve weave", curve(48.0, weave_curvature, model, speed_mps), true});
  return out;
}

PaperBench paper_bench(const VehicleProfile& profile, std::uint64_t seed) {
  PaperBench out;
  std::vector<PaperBenchRow>& rows = out.rows;
  const InverseKinematics ik(profile);
  for (PaperCase c : {PaperCase::straight, PaperCase::periodic, PaperCase::dynamic}) {
    for (EdsMapping mapping : {EdsMapping::exact, EdsMapping::paper}) {
      SimOptions so;
      so.wheels_off_ground = true;
      so.seed = seed;
      Simulator sim(profile, so, {});
      const auto setpoint_at = [&](double t, const WheelAngles& previous) {
        return paper_bench_wheels(c, mapping, kPaperBenchSpeedMps, t, ik, profile, previous);
      };
      WheelAngles current{};
      const auto table = paper_table2(c);
      std::size_t next_row = 0;
      std::array<double, 4> sum{};
      int n = 0;
      PaperBenchTrace trace{c, mapping, {}, {}, {}};
      const double dt = 0.02;
      for (double t = 0.0; t <= paper_bench_duration_s(c) + 1e-9; t += dt) {
        const WheelStates w = setpoint_at(t, current);
        current = angles_of(w);
        sim.command(w);
        sim.advance(t + dt);
        trace.t_s.push_back(t + dt);
        trace.reference_mps.push_back({w[0].speed_mps, w[1].speed_mps, w[2].speed_mps, w[3].speed_mps});
        const auto& m = sim.measured_speeds_mps();
        trace.measured_mps.push_back({m[0], m[1], m[2], m[3]});
        if (next_row >= table.size()) continue;
        // The loops' speed averaged over the 0.1 s before the Table 2 time (the paper filters its encoder).
        const double t_row = table[next_row].t_s;
        if (t + dt > t_row - 0.1 && t + dt <= t_row + 1e-9) {
          for (std::size_t i = 0; i < 4; ++i) sum[i] += sim.measured_speeds_mps()[i];
          ++n;
        }
        if (t + dt >= t_row - 1e-9) {
          PaperBenchRow row{c, t_row, table[next_row].delta_deg, mapping, {}, {}, 0.0};
          const WheelStates ref = setpoint_at(t_row, current);
          for (std::size_t i = 0; i < 4; ++i) {
            row.reference_mps[i] = ref[i].speed_mps;
            row.simulated_mps[i] = n > 0 ? sum[i] / n : 0.0;
            row.max_error_pct =
                std::max(row.max_error_pct, 100.0 * std::abs(row.simulated_mps[i] - ref[i].speed_mps) / std::abs(ref[i].speed_mps));
          }
          rows.push_back(row);
          sum = {};
          n = 0;
          ++next_row;
        }
      }
      out.traces.push_back(std::move(trace));
    }
  }
  return out;
}

}  // namespace rowpilot::tracker
