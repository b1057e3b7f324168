#include "rowpilot/tracker/run.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <set>
#include <utility>
#include <vector>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"

namespace rowpilot::tracker {

double CrossTrackStats::rms_m() const noexcept {
  if (abs_m_.empty()) return 0.0;
  double sq = 0.0;
  for (double e : abs_m_) sq += e * e;
  return std::sqrt(sq / static_cast<double>(abs_m_.size()));
}

double CrossTrackStats::p95_m() const {
  if (abs_m_.empty()) return 0.0;
  std::vector<double> sorted = abs_m_;
  const auto k = static_cast<std::ptrdiff_t>(0.95 * static_cast<double>(sorted.size() - 1));
  std::nth_element(sorted.begin(), sorted.begin() + k, sorted.end());
  return sorted[static_cast<std::size_t>(k)];
}

double CrossTrackStats::max_m() const noexcept { return abs_m_.empty() ? 0.0 : *std::max_element(abs_m_.begin(), abs_m_.end()); }

LaneTally::LaneTally(const planner::Trajectory& plan) { follow(plan); }

void LaneTally::follow(const planner::Trajectory& plan) {
  plan_ = &plan;
  drives_.clear();
  const auto& samples = plan.samples;
  std::set<int> lanes;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (samples[i].kind != planner::SegmentKind::lane) continue;
    lanes.insert(samples[i].lane_id);
    if (drives_.empty() || drives_.back().last + 1 != i || drives_.back().lane != samples[i].lane_id) {
      drives_.push_back({i, i, samples[i].lane_id});
    } else {
      drives_.back().last = i;
    }
  }
  total_ = lanes.size();
}

std::vector<int> LaneTally::passed(std::size_t i) {
  std::vector<int> now;
  for (; next_ < drives_.size() && drives_[next_].last <= i; ++next_) {
    const int lane = drives_[next_].lane;
    if (std::find(done_.begin(), done_.end(), lane) == done_.end()) done_.push_back(lane), now.push_back(lane);
  }
  return now;
}

std::optional<std::pair<int, double>> LaneTally::lane_at(std::size_t i) const {
  for (std::size_t k = next_; k < drives_.size() && drives_[k].first <= i; ++k) {
    if (i <= drives_[k].last) return std::pair{drives_[k].lane, plan_->samples[i].s_m - plan_->samples[drives_[k].first].s_m};
  }
  return std::nullopt;
}

namespace {

// What a run measures, step by step; `finish` turns it into the metrics.
class RunRecorder {
 public:
  // A lane is done once the robot is past its last sample: a segment may
  // drive several lanes and the transitions between them without stopping.
  // It follows the tracker's path, spliced or not.
  RunRecorder(const PathTracker& tracker, double dt) : tracker_(tracker), path_(&tracker.path()), dt_(dt), lanes_(path_->trajectory()) {}

  // One control step: the tracker's answer and the simulator right after the command.
  RunLogRow step(const StepResult& r, std::size_t segment_before, bool segment_done, const Pose2& seen, const Simulator& sim) {
    if (path_ != &tracker_.path()) path_ = &tracker_.path(), lanes_.follow(path_->trajectory());
    if (segment_done) passed(path_->segments()[segment_before].last);
    if (r.limited) ++m_.limited_steps;
    if (!r.rigid) ++m_.non_rigid_steps;
    if (r.stop_reason) ++m_.stopped_steps;
    // What the setpoints ask of the actuators, from one step to the next
    // (the tracker starts from the wheels at rest).
    for (std::size_t i = 0; i < 4; ++i) {
      const double rate = (r.setpoints[i].angle_rad - last_sp_[i].angle_rad) / dt_;
      m_.peak_steer_rate_radps = std::max(m_.peak_steer_rate_radps, std::abs(rate));
      m_.peak_steer_accel_radps2 = std::max(m_.peak_steer_accel_radps2, std::abs(rate - last_rate_[i]) / dt_);
      m_.peak_wheel_accel_mps2 = std::max(m_.peak_wheel_accel_mps2, std::abs(r.setpoints[i].speed_mps - last_sp_[i].speed_mps) / dt_);
      m_.steer_travel_rad += 0.25 * std::abs(rate) * dt_;
      last_rate_[i] = rate;
    }
    last_sp_ = r.setpoints;
    RunLogRow row;
    row.t_s = sim.time_s();
    row.pose = sim.true_pose();
    row.measured = seen;
    row.reference = r.reference;
    row.setpoints = r.setpoints;
    row.actual = sim.wheels();
    row.phase = r.phase;
    row.segment = r.segment;
    row.rtk_fixed = sim.rtk_fixed();
    if (r.phase == TrackerPhase::drive && r.segment < path_->segments().size()) driving(r, sim, row);
    return row;
  }

  void moved(double distance_m) { m_.distance_m += distance_m; }

  RunMetrics finish(bool finished, double time_s) {
    m_.finished = finished;
    m_.time_s = time_s;
    m_.lanes_total = static_cast<int>(lanes_.total());
    m_.lanes_completed = static_cast<int>(lanes_.done().size());
    m_.cross_track_rms_m = cross_track_.rms_m();
    m_.cross_track_p95_m = cross_track_.p95_m();
    m_.cross_track_max_m = cross_track_.max_m();
    if (driving_ > 0) {
      m_.heading_rms_rad = std::sqrt(heading_sq_ / driving_);
      m_.scrub_rms_mps = scrub_sum_ / driving_;
    }
    for (std::size_t i = 0; i < 4; ++i) m_.wheel_speed_error_pct[i] = speed_err_n_[i] ? 100.0 * speed_err_sum_[i] / speed_err_n_[i] : 0.0;
    return m_;
  }

 private:
  void passed(std::size_t i) { (void)lanes_.passed(i); }

  // The true errors, on the segment being driven.
  void driving(const StepResult& r, const Simulator& sim, RunLogRow& row) {
    hint_ = std::max(hint_, path_->segments()[r.segment].first);
    const PathPoint at = path_->nearest(r.segment, {row.pose.x_m, row.pose.y_m}, hint_);
    hint_ = at.sample;
    passed(at.sample);
    row.cross_track_m = at.cross_track_m;
    row.heading_error_rad = angle_diff(row.pose.yaw_rad, at.heading_rad);
    cross_track_.add(at.cross_track_m);
    heading_sq_ += row.heading_error_rad * row.heading_error_rad;
    scrub_sum_ += sim.scrub_rms_mps();
    ++driving_;
    for (std::size_t i = 0; i < 4; ++i) {
      const double sp = std::abs(r.setpoints[i].speed_mps);
      if (sp > 0.1) {
        speed_err_sum_[i] += std::abs(std::abs(sim.wheels()[i].speed_mps) - sp) / sp;
        ++speed_err_n_[i];
      }
    }
  }

  const PathTracker& tracker_;
  const PathReference* path_;
  double dt_;
  RunMetrics m_;
  CrossTrackStats cross_track_;
  double heading_sq_ = 0.0, scrub_sum_ = 0.0;
  std::array<double, 4> speed_err_sum_{};
  std::array<int, 4> speed_err_n_{};
  int driving_ = 0;
  std::size_t hint_ = 0;
  LaneTally lanes_;
  WheelStates last_sp_{};
  WheelArray<double> last_rate_{};
};

// The true footprint against the obstacles standing.
void watch_obstacles(const ObstacleGuard& guard, const Geometry& geometry, const Pose2& pose, ObstacleRunReport& report) {
  for (const maps::LiveObstacle& o : guard.obstacles().obstacles()) {
    const double c = maps::obstacle_clearance(o, geometry, pose);
    report.min_clearance_m = std::min(report.min_clearance_m.value_or(c), c);
    if (c <= 0.0) {
      ++report.collision_steps;
      return;
    }
  }
}

}  // namespace

RunResult run_closed_loop(const planner::Trajectory& plan, const VehicleProfile& profile, const TrackerConfig& config,
                          const SimOptions& sim_options, const RunOptions& options) {
  if (!(options.control_hz >= 1.0 && options.control_hz <= 1000.0)) throw_bad_input("the control rate must be in [1, 1000] Hz");
  const auto path = std::make_shared<const PathReference>(plan);
  const double dt = 1.0 / options.control_hz;
  PathTracker tracker = make_tracker(path, profile, config, dt);
  Simulator sim(profile, sim_options, options.start.value_or(plan.samples.front().pose()));
  const double limit = options.time_limit_factor * plan.duration_s() + 30.0;
  RunRecorder recorder(tracker, dt);
  RunResult result;
  Pose2 last_pose = sim.true_pose();
  ObstacleGuard guard(profile, options.boundary ? *options.boundary : plan_area(plan));
  guard.set_replanner(options.replanner);
  while (!tracker.finished() && sim.time_s() < limit) {
    const Pose2 seen = sim.measured_pose();
    const std::size_t seg_before = tracker.segment();
    WheelStates measured = sim.wheels();
    for (std::size_t i = 0; i < 4; ++i) measured[i].speed_mps = sim.measured_speeds_mps()[i];  // the encoders' view
    if (options.obstacles) {
      for (const maps::ObstacleReport& report : options.obstacles(sim.time_s(), sim.true_pose())) guard.report(report, sim.time_s());
      guard.update(tracker, sim.time_s(), measured);
      watch_obstacles(guard, profile.geometry, sim.true_pose(), result.obstacles);
    }
    const StepResult r = tracker.step(seen, measured);
    if (r.held) ++result.obstacles.held_steps;
    sim.command(r.setpoints);
    result.log.push_back(recorder.step(r, seg_before, r.phase == TrackerPhase::done || tracker.segment() != seg_before, seen, sim));
    sim.advance(sim.time_s() + dt);
    recorder.moved(std::hypot(sim.true_pose().x_m - last_pose.x_m, sim.true_pose().y_m - last_pose.y_m));
    last_pose = sim.true_pose();
  }
  result.metrics = recorder.finish(tracker.finished(), sim.time_s());
  result.obstacles.counts = guard.counts();
  result.obstacles.events = guard.events();
  return result;
}

}  // namespace rowpilot::tracker
