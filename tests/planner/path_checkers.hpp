#pragma once
// Reusable checkers for planned trajectories: each returns a
// testing::AssertionResult naming the first sample that breaks the property.

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <vector>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/planner/motion_model.hpp"
#include "rowpilot/planner/sweep.hpp"
#include "rowpilot/planner/trajectory.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"

namespace rowpilot::test {

inline std::string at(const planner::Trajectory& t, std::size_t i) {
  const planner::TrajectorySample& s = t.samples[i];
  std::ostringstream o;
  o << "sample " << i << " (t " << s.t_s << " s, at " << s.x_m << ", " << s.y_m << ", " << to_string(s.mode) << ", " << to_string(s.kind)
    << " lane " << s.lane_id << ")";
  return o.str();
}

// The reverse policy holds, judged from the poses alone (not the samples'
// direction field): a step is backwards when it moves against the heading
// (crab angles stay within 90 degrees of it). No lane step is backwards when
// lanes are driven forwards, and no run of backward steps is longer than the
// limit; a pivot (turning without moving) ends a run.
inline testing::AssertionResult KeepsTheReversePolicy(const planner::Trajectory& t, const DrivingPolicy& policy) {
  const std::optional<double> limit = policy.reverse_limit_m();
  if (!limit) return testing::AssertionSuccess();
  double run = 0.0;
  for (std::size_t i = 1; i < t.samples.size(); ++i) {
    const planner::TrajectorySample &a = t.samples[i - 1], &b = t.samples[i];
    const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m, step = std::hypot(dx, dy);
    if (step < 1e-6) {
      if (std::abs(wrap_to_pi(b.heading_rad - a.heading_rad)) > 1e-4) run = 0.0;
      continue;
    }
    const double h = a.heading_rad + 0.5 * angle_diff(b.heading_rad, a.heading_rad);  // the step's mean heading
    if (dx * std::cos(h) + dy * std::sin(h) >= 0.0) {
      run = 0.0;
      continue;
    }
    if (b.kind == planner::SegmentKind::lane) return testing::AssertionFailure() << at(t, i) << " drives a lane backwards";
    run += step;
    if (run > *limit + 0.02) {
      return testing::AssertionFailure() << at(t, i) << " has reversed " << run << " m in one go; the policy allows " << *limit << " m";
    }
  }
  return testing::AssertionSuccess();
}

// Every lane of the layout is driven exactly once, as one run of lane samples
// covering its whole centre line (lanes the trajectory lists as skipped: never).
inline testing::AssertionResult EveryLaneCoveredOnce(const planner::Trajectory& t, const maps::FieldLayout& layout, double tolerance_m) {
  std::set<std::string> skipped;
  for (const planner::SkippedLane& k : t.skipped_lanes) skipped.insert(k.lane);
  std::map<int, int> runs;
  std::map<int, double> length;
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    const planner::TrajectorySample& s = t.samples[i];
    if (s.kind != planner::SegmentKind::lane) continue;
    const bool starts = i == 0 || t.samples[i - 1].kind != planner::SegmentKind::lane || t.samples[i - 1].lane_id != s.lane_id;
    if (starts) ++runs[s.lane_id];
    if (i > 0) length[s.lane_id] += s.s_m - t.samples[i - 1].s_m;
  }
  std::size_t driven = 0;
  for (std::size_t l = 0; l < layout.lanes.size(); ++l) {
    const int id = static_cast<int>(l);
    if (skipped.contains(layout.lanes[l].id)) {
      if (runs.contains(id)) return testing::AssertionFailure() << layout.lanes[l].id << " is listed as skipped but driven";
      continue;
    }
    ++driven;
    if (runs[id] != 1) return testing::AssertionFailure() << layout.lanes[l].id << " is driven " << runs[id] << " times";
    const double want = maps::length_m(layout.lanes[l].centre);
    // A smoothed curved lane may be a little shorter than its polyline, and
    // longer where it eases a swerve round a post (but not by more than 1 %).
    if (length[id] < want - tolerance_m - 1e-3 * want || length[id] > want + tolerance_m + 1e-2 * want) {
      return testing::AssertionFailure() << layout.lanes[l].id << ": " << length[id] << " m driven of " << want << " m";
    }
  }
  if (runs.size() != driven) return testing::AssertionFailure() << "samples name lanes the layout does not have";
  return testing::AssertionSuccess();
}

inline testing::AssertionResult EverySampleCollisionFree(const planner::Trajectory& t, const planner::FootprintChecker& checker) {
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    const double c = checker.clearance(t.samples[i].pose());
    if (c < 0.0) return testing::AssertionFailure() << at(t, i) << " overlaps by " << -c << " m";
  }
  return testing::AssertionSuccess();
}

// Each sample's twist is one the wheels can realise (the exact IK finds a
// setting in range), within the limits of its mode.
inline testing::AssertionResult WithinModeLimits(const planner::Trajectory& t, const planner::MotionModel& model) {
  const InverseKinematics ik(model.profile());
  const double k_max = 1.0 / model.capabilities().min_radius_counter_phase_m;
  WheelAngles current{};
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    const planner::TrajectorySample& s = t.samples[i];
    switch (s.mode) {
      case SteeringMode::counter_phase:
        if (std::abs(s.curvature_1pm) > k_max * (1 + 1e-6))
          return testing::AssertionFailure() << at(t, i) << ": curvature " << s.curvature_1pm << " beyond " << k_max;
        if (s.crab_rad != 0.0) return testing::AssertionFailure() << at(t, i) << ": counter-phase with a crab angle";
        if (s.speed_mps > model.profile().mode_limits.counter_phase_mps + 1e-9)
          return testing::AssertionFailure() << at(t, i) << ": too fast";
        break;
      case SteeringMode::crab:
        if (std::abs(s.crab_rad) > model.max_crab_rad() + 1e-9) return testing::AssertionFailure() << at(t, i) << ": crab " << s.crab_rad;
        if (s.yaw_rate_radps != 0.0) return testing::AssertionFailure() << at(t, i) << ": crab with a yaw rate";
        if (s.speed_mps > model.profile().mode_limits.crab_mps + 1e-9) return testing::AssertionFailure() << at(t, i) << ": too fast";
        break;
      case SteeringMode::pivot:
        if (s.speed_mps != 0.0) return testing::AssertionFailure() << at(t, i) << ": a pivot that moves";
        if (!model.can_pivot()) return testing::AssertionFailure() << at(t, i) << ": pivot on a vehicle that cannot";
        break;
      default:
        return testing::AssertionFailure() << at(t, i) << ": unexpected mode";
    }
    const IkResult r = ik.solve(s.body_twist(), current);
    if (!r.ok()) return testing::AssertionFailure() << at(t, i) << ": " << describe_failure(r, model.profile().steering);
    if (r.speed_scale < 1.0) return testing::AssertionFailure() << at(t, i) << ": a wheel beyond its speed limit";
    for (std::size_t w = 0; w < 4; ++w) current[w] = r.wheels[w].angle_rad;
  }
  return testing::AssertionSuccess();
}

// No sample faster than its kind allows: a lane's the lane speed, a
// transition's the transition speed, a transit's its own cap if any; and on
// a counter-phase curve no faster than the lateral acceleration allows
// (v^2 |k| <= a_lat, within `slack`).
inline testing::AssertionResult WithinSpeedCaps(const planner::Trajectory& t, const planner::MotionLimits& limits, double lane_speed_mps,
                                                double slack = 1.01) {
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    const planner::TrajectorySample& s = t.samples[i];
    const double cap = s.kind == planner::SegmentKind::lane ? lane_speed_mps : limits.speed_cap_mps(s.kind);
    if (s.speed_mps > cap * (1.0 + 1e-9)) {
      return testing::AssertionFailure() << at(t, i) << ": " << s.speed_mps << " m/s in a " << planner::to_string(s.kind) << ", capped at "
                                         << cap;
    }
    if (s.mode == SteeringMode::counter_phase &&
        s.speed_mps * s.speed_mps * std::abs(s.curvature_1pm) > limits.max_lateral_accel_mps2 * slack) {
      return testing::AssertionFailure() << at(t, i) << ": " << s.speed_mps << " m/s at curvature " << s.curvature_1pm << " 1/m is beyond "
                                         << limits.max_lateral_accel_mps2 << " m/s^2 lateral";
    }
  }
  return testing::AssertionSuccess();
}

// Consecutive crab samples of one run keep the heading.
inline testing::AssertionResult CrabKeepsHeading(const planner::Trajectory& t) {
  for (std::size_t i = 1; i < t.samples.size(); ++i) {
    const planner::TrajectorySample &a = t.samples[i - 1], &b = t.samples[i];
    if (a.mode == SteeringMode::crab && b.mode == SteeringMode::crab && std::abs(angle_diff(a.heading_rad, b.heading_rad)) > 1e-9) {
      return testing::AssertionFailure() << at(t, i) << ": heading changed while crabbing";
    }
  }
  return testing::AssertionSuccess();
}

// No jumps: consecutive samples are at most `spacing` apart (with the slack of
// a chord), the heading turns by what the curvature (or the pivot) explains,
// and the path length grows by the distance moved.
inline testing::AssertionResult PoseContinuous(const planner::Trajectory& t, double spacing_m, double max_pivot_step_rad) {
  for (std::size_t i = 1; i < t.samples.size(); ++i) {
    const planner::TrajectorySample &a = t.samples[i - 1], &b = t.samples[i];
    const double d = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
    if (d > 1.5 * spacing_m + 1e-6) return testing::AssertionFailure() << at(t, i) << ": jumps " << d << " m";
    if (d > (b.s_m - a.s_m) + 1e-6)
      return testing::AssertionFailure() << at(t, i) << ": moved " << d << " m but s grew by " << b.s_m - a.s_m;
    const double turn = std::abs(angle_diff(b.heading_rad, a.heading_rad));
    // Curvature may change along the interval: the larger of its ends bounds the turn.
    const double k = std::max(std::abs(a.curvature_1pm), std::abs(b.curvature_1pm));
    const double allowed = b.mode == SteeringMode::pivot ? max_pivot_step_rad : k * (b.s_m - a.s_m) + 0.05;
    if (turn > allowed + 1e-6)
      return testing::AssertionFailure() << at(t, i) << ": heading turns " << turn << " rad, " << allowed << " allowed";
  }
  return testing::AssertionSuccess();
}

// Every counter-phase interval turns the heading by what its end samples'
// curvature says: the turn between consecutive samples, against the
// trapezoid of their curvatures over the path length between them, agrees
// within `tolerance_rad` plus `relative` of the turn the curvature gives
// (the sampling's accuracy: a smoothed run's points are spaced a few per
// cent unevenly, and its length is the sum of its chords; where a lane's
// polyline has a corner, the samples either side each carry half of it). A
// tracker that feeds the curvature forward is then fed the turn the poses
// make, from the first sample on.
inline testing::AssertionResult HeadingsAgreeWithCurvature(const planner::Trajectory& t, double tolerance_rad, double relative) {
  for (std::size_t i = 1; i < t.samples.size(); ++i) {
    const planner::TrajectorySample &a = t.samples[i - 1], &b = t.samples[i];
    if (a.mode != SteeringMode::counter_phase || b.mode != SteeringMode::counter_phase || a.direction != b.direction) continue;
    const double ds = b.s_m - a.s_m;
    if (ds < 1e-9) continue;  // a stop: the wheels re-steer in place
    const double turn = angle_diff(b.heading_rad, a.heading_rad);
    const double expected = 0.5 * (a.curvature_1pm + b.curvature_1pm) * ds;
    if (std::abs(turn - expected) > tolerance_rad + relative * std::abs(expected)) {
      return testing::AssertionFailure() << at(t, i) << ": the heading turns " << turn << " rad over " << ds << " m where the curvature ("
                                         << a.curvature_1pm << ", " << b.curvature_1pm << " 1/m) says " << expected;
    }
  }
  return testing::AssertionSuccess();
}

// The driving direction changes only where the robot is at rest.
inline testing::AssertionResult DirectionChangesOnlyAtStops(const planner::Trajectory& t) {
  for (std::size_t i = 1; i < t.samples.size(); ++i) {
    const planner::TrajectorySample &a = t.samples[i - 1], &b = t.samples[i];
    if (a.direction != b.direction && a.speed_mps != 0.0) {
      return testing::AssertionFailure() << at(t, i) << ": direction changes at " << a.speed_mps << " m/s";
    }
  }
  return testing::AssertionSuccess();
}

// The steering mode changes only where the robot is at rest (worm gears
// re-steer standing still), or where it rolls from one mode into the other
// on straight wheels: the last sample of the old mode is counter-phase at a
// curvature within planner::kSameSettingCurvature_1pm of 0, or a crab at 0,
// and the new mode is counter-phase or crab.
inline testing::AssertionResult ModeChangesOnlyAtRestOrOnStraightWheels(const planner::Trajectory& t) {
  const auto rolls = [](SteeringMode m) { return m == SteeringMode::counter_phase || m == SteeringMode::crab; };
  for (std::size_t i = 1; i < t.samples.size(); ++i) {
    const planner::TrajectorySample &a = t.samples[i - 1], &b = t.samples[i];
    if (a.mode == b.mode || (a.speed_mps == 0.0 && a.yaw_rate_radps == 0.0)) continue;
    const bool straight =
        (a.mode == SteeringMode::counter_phase && std::abs(a.curvature_1pm) < planner::kSameSettingCurvature_1pm && a.crab_rad == 0.0) ||
        (a.mode == SteeringMode::crab && std::abs(a.crab_rad) < 1e-9);
    if (!straight || !rolls(a.mode) || !rolls(b.mode)) {
      return testing::AssertionFailure() << at(t, i) << ": mode changes from " << to_string(a.mode) << " in motion (curvature "
                                         << a.curvature_1pm << " 1/m, crab " << a.crab_rad << " rad)";
    }
  }
  return testing::AssertionSuccess();
}

// Between consecutive crab samples in motion the robot moves along its crab
// angle: the chord between them points along the heading plus the mean of
// their crab angles (plus pi reversing), within `tolerance_rad` (the
// sampling's accuracy where the angle ramps: the chord follows the mean of
// the travel direction over the interval, the samples its ends).
inline testing::AssertionResult CrabMovesAlongItsAngle(const planner::Trajectory& t, double tolerance_rad) {
  for (std::size_t i = 1; i < t.samples.size(); ++i) {
    const planner::TrajectorySample &a = t.samples[i - 1], &b = t.samples[i];
    if (a.mode != SteeringMode::crab || b.mode != SteeringMode::crab || a.direction != b.direction) continue;
    const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m;
    if (std::hypot(dx, dy) < 1e-6) continue;
    const double flip = b.direction == planner::DrivingDirection::reverse ? kPi : 0.0;
    const double want = a.heading_rad + 0.5 * (a.crab_rad + b.crab_rad) + flip;
    const double off = angle_diff(std::atan2(dy, dx), want);
    if (std::abs(off) > tolerance_rad) {
      return testing::AssertionFailure() << at(t, i) << ": moves " << off << " rad off its crab angles (" << a.crab_rad << ", "
                                         << b.crab_rad << ")";
    }
  }
  return testing::AssertionSuccess();
}

// Time runs forward and agrees with speed: the distance between samples is
// the mean speed times the time between them.
inline testing::AssertionResult TimingConsistent(const planner::Trajectory& t, double tolerance_m) {
  for (std::size_t i = 1; i < t.samples.size(); ++i) {
    const planner::TrajectorySample &a = t.samples[i - 1], &b = t.samples[i];
    if (b.t_s < a.t_s) return testing::AssertionFailure() << at(t, i) << ": time runs back";
    const double ds = b.s_m - a.s_m, dt = b.t_s - a.t_s;
    // Trapezoid ramps make the mean-speed rule exact at constant acceleration.
    if (std::abs(ds - 0.5 * (a.speed_mps + b.speed_mps) * dt) > tolerance_m) {
      return testing::AssertionFailure() << at(t, i) << ": " << ds << " m in " << dt << " s at " << a.speed_mps << " -> " << b.speed_mps
                                         << " m/s";
    }
  }
  return testing::AssertionSuccess();
}

}  // namespace rowpilot::test

namespace rowpilot::test {

// Every sample's wheel angles for its geometry (mode, curvature, crab angle,
// direction) through the exact IK, each flipped nearest the previous; the
// index of the first sample without a setting, if any.
struct IkAngles {
  std::vector<WheelAngles> angles;
  std::optional<std::size_t> infeasible_at;
};
inline IkAngles wheel_angles_by_ik(const planner::Trajectory& t, const VehicleProfile& p) {
  const InverseKinematics ik(p);
  IkAngles out;
  WheelAngles current{};
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    const planner::TrajectorySample& s = t.samples[i];
    const double d = s.direction == planner::DrivingDirection::forward ? 1.0 : -1.0;
    Twist2 unit;
    switch (s.mode) {
      case SteeringMode::pivot:
        unit = {0.0, 0.0, 1.0};
        break;
      case SteeringMode::crab:
        unit = {d * std::cos(s.crab_rad), d * std::sin(s.crab_rad), 0.0};
        break;
      default:
        unit = {d, 0.0, s.curvature_1pm};
        break;
    }
    const IkResult r = ik.solve(unit.scaled(0.1), current);
    if (!r.ok()) {
      out.infeasible_at = i;
      return out;
    }
    for (std::size_t w = 0; w < 4; ++w) current[w] = r.wheels[w].angle_rad;
    out.angles.push_back(current);
  }
  return out;
}

// No wheel turns faster than the steering allows: between consecutive
// samples, the change of every wheel's angle (wheel_angles_by_ik) over the
// time between them stays within the rate limit. `slack` covers the
// rounding of sample times.
inline testing::AssertionResult SteeringRateWithinLimit(const planner::Trajectory& t, const VehicleProfile& p, double slack = 1.02) {
  const IkAngles ik = wheel_angles_by_ik(t, p);
  if (ik.infeasible_at) return testing::AssertionFailure() << at(t, *ik.infeasible_at) << ": no wheel setting for its geometry";
  for (std::size_t i = 1; i < t.samples.size(); ++i) {
    const double dt = t.samples[i].t_s - t.samples[i - 1].t_s;
    for (std::size_t w = 0; w < 4; ++w) {
      const double turn = std::abs(ik.angles[i][w] - ik.angles[i - 1][w]);
      if (turn > 1e-6 && turn > p.steering.rate_max_radps * slack * dt) {
        return testing::AssertionFailure() << at(t, i) << ": wheel " << w << " turns " << turn << " rad in " << dt << " s";
      }
    }
  }
  return testing::AssertionSuccess();
}

// The wheels' steering acceleration, through the exact IK at every sample
// (independently of the planner's timing): in motion, a wheel's rate over one
// interval differs from its rate over the next by at most the acceleration
// limit times the mean of their durations; where the robot is at rest the
// wheels' rate is 0, so an interval next to it turns a wheel by at most half
// the limit times its duration squared; and a re-steer at rest (the pose
// held) lasts at least as long as accelerating to the rate limit, turning
// and braking takes.
inline testing::AssertionResult SteeringAccelWithinLimit(const planner::Trajectory& t, const VehicleProfile& p, double slack = 1.05) {
  const double rate = p.steering.rate_max_radps, accel = p.steering.accel_max_radps2;
  const IkAngles ik = wheel_angles_by_ik(t, p);
  if (ik.infeasible_at) return testing::AssertionFailure() << at(t, *ik.infeasible_at) << ": no wheel setting for its geometry";
  const std::vector<WheelAngles>& angles = ik.angles;
  const auto at_rest = [&](std::size_t i) { return t.samples[i].speed_mps == 0.0 && t.samples[i].yaw_rate_radps == 0.0; };
  const auto held = [&](std::size_t j) {  // interval [j, j + 1] keeps the pose
    const planner::TrajectorySample &a = t.samples[j], &b = t.samples[j + 1];
    return std::abs(b.x_m - a.x_m) < 1e-9 && std::abs(b.y_m - a.y_m) < 1e-9 && std::abs(angle_diff(b.heading_rad, a.heading_rad)) < 1e-9;
  };
  const auto dt = [&](std::size_t j) { return t.samples[j + 1].t_s - t.samples[j].t_s; };
  const auto wheel_rate = [&](std::size_t j, std::size_t w) { return dt(j) > 1e-12 ? (angles[j + 1][w] - angles[j][w]) / dt(j) : 0.0; };
  for (std::size_t j = 0; j + 1 < t.samples.size(); ++j) {
    for (std::size_t w = 0; w < 4; ++w) {
      const double turn = std::abs(angles[j + 1][w] - angles[j][w]);
      if (held(j)) {
        const double need = turn >= rate * rate / accel ? turn / rate + rate / accel : 2.0 * std::sqrt(turn / accel);
        if (turn > 1e-9 && dt(j) * slack < need) {
          return testing::AssertionFailure() << at(t, j + 1) << ": wheel " << w << " re-steers " << turn << " rad at rest in " << dt(j)
                                             << " s, needs " << need;
        }
        continue;
      }
      // Next to a sample at rest.
      for (const std::size_t end : {j, j + 1}) {
        if (at_rest(end) && turn > 0.5 * accel * dt(j) * dt(j) * slack + 1e-9) {
          return testing::AssertionFailure() << at(t, j + 1) << ": wheel " << w << " turns " << turn << " rad in " << dt(j)
                                             << " s next to a stop";
        }
      }
      // Between two intervals in motion.
      if (j > 0 && !at_rest(j) && !held(j - 1)) {
        const double change = std::abs(wheel_rate(j, w) - wheel_rate(j - 1, w)), h = 0.5 * (dt(j - 1) + dt(j));
        if (change > accel * h * slack + 1e-9) {
          return testing::AssertionFailure() << at(t, j) << ": wheel " << w << " steering accelerates " << change / h << " rad/s^2";
        }
      }
    }
  }
  return testing::AssertionSuccess();
}

}  // namespace rowpilot::test
