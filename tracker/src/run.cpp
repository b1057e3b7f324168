#include "rowpilot/tracker/run.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "rowpilot/core/angles.hpp"

namespace rowpilot::tracker {

RunResult run_closed_loop(const Trajectory& plan, const VehicleProfile& profile, ControllerKind controller, const SimOptions& sim_options,
                          const RunOptions& options, const TrackerGains& gains) {
  const PathReference path(plan);
  PathTracker tracker(path, profile, controller, gains);
  const TrajectorySample& first = plan.samples.front();
  Simulator sim(profile, sim_options, options.start.value_or(first.pose()));
  RunResult result;
  RunMetrics& m = result.metrics;
  const double dt = 1.0 / options.control_hz;
  const double limit = options.time_limit_factor * plan.duration_s() + 30.0;
  std::vector<double> errors;
  double heading_sq = 0.0, scrub_sum = 0.0;
  std::array<double, 4> speed_err_sum{};
  std::array<int, 4> speed_err_n{};
  int driving = 0;
  std::size_t hint = 0;
  std::set<int> lanes_done, lanes_all;
  for (const Segment& g : path.segments()) {
    const TrajectorySample& s = plan.samples[g.last];
    if (s.kind == SegmentKind::lane) lanes_all.insert(s.lane_id);
  }
  std::optional<WheelStates> last_sp;
  TrackerPhase last_phase = TrackerPhase::resteer;
  Pose2 last_pose = sim.true_pose();
  while (!tracker.finished() && sim.time_s() < limit) {
    const Pose2 seen = sim.measured_pose();
    const std::size_t seg_before = tracker.segment();
    const StepResult r = tracker.step(seen, sim.wheel_angles());
    if (r.phase == TrackerPhase::done || tracker.segment() != seg_before) {
      const Segment& g = path.segments()[seg_before];
      const TrajectorySample& s = plan.samples[g.last];
      if (s.kind == SegmentKind::lane) lanes_done.insert(s.lane_id);
    }
    sim.command(r.setpoints);
    if (r.feedback_reduced) ++m.feedback_reduced_steps;
    if (r.stop_reason != nullptr) ++m.stopped_steps;
    // The steering rate the controller asks for while driving (a re-steer at
    // rest jumps its setpoint on purpose: the actuators take their time).
    if (last_sp && r.phase == TrackerPhase::drive && last_phase == TrackerPhase::drive) {
      for (std::size_t i = 0; i < 4; ++i) m.peak_steer_rate_radps = std::max(m.peak_steer_rate_radps, std::abs(r.setpoints[i].angle_rad - (*last_sp)[i].angle_rad) / dt);
    }
    last_sp = r.setpoints;
    last_phase = r.phase;
    RunLogRow row;
    row.t_s = sim.time_s();
    row.pose = sim.true_pose();
    row.measured = seen;
    row.reference = r.reference;
    row.setpoints = r.setpoints;
    row.actual = sim.wheels();
    row.phase = r.phase;
    row.segment = r.segment;
    // The true cross-track error, on the segment being driven.
    if (r.phase == TrackerPhase::drive && r.segment < path.segments().size()) {
      hint = std::max(hint, path.segments()[r.segment].first);
      const PathPoint at = path.nearest(r.segment, {row.pose.x_m, row.pose.y_m}, hint);
      hint = at.sample;
      row.cross_track_m = at.cross_track_m;
      row.heading_error_rad = angle_diff(row.pose.yaw_rad, at.heading_rad);
      errors.push_back(std::abs(at.cross_track_m));
      heading_sq += row.heading_error_rad * row.heading_error_rad;
      scrub_sum += sim.scrub_rms_mps();
      ++driving;
      for (std::size_t i = 0; i < 4; ++i) {
        const double sp = std::abs(r.setpoints[i].speed_mps);
        if (sp > 0.1) {
          speed_err_sum[i] += std::abs(std::abs(sim.wheels()[i].speed_mps) - sp) / sp;
          ++speed_err_n[i];
        }
      }
    }
    result.log.push_back(row);
    sim.advance(sim.time_s() + dt);
    m.distance_m += std::hypot(sim.true_pose().x_m - last_pose.x_m, sim.true_pose().y_m - last_pose.y_m);
    last_pose = sim.true_pose();
  }
  m.finished = tracker.finished();
  m.time_s = sim.time_s();
  m.lanes_total = static_cast<int>(lanes_all.size());
  m.lanes_completed = static_cast<int>(lanes_done.size());
  if (!errors.empty()) {
    double sq = 0.0;
    for (double e : errors) sq += e * e;
    m.cross_track_rms_m = std::sqrt(sq / static_cast<double>(errors.size()));
    std::vector<double> sorted = errors;
    std::sort(sorted.begin(), sorted.end());
    m.cross_track_p95_m = sorted[static_cast<std::size_t>(0.95 * static_cast<double>(sorted.size() - 1))];
    m.cross_track_max_m = sorted.back();
    m.heading_rms_rad = std::sqrt(heading_sq / driving);
    m.scrub_rms_mps = scrub_sum / driving;
  }
  for (std::size_t i = 0; i < 4; ++i) m.wheel_speed_error_pct[i] = speed_err_n[i] ? 100.0 * speed_err_sum[i] / speed_err_n[i] : 0.0;
  return result;
}

}  // namespace rowpilot::tracker
