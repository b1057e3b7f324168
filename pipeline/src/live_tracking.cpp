#include "rowpilot/pipeline/live_tracking.hpp"

#include <algorithm>
#include <cmath>

#include "rowpilot/core/format.hpp"
#include "rowpilot/link/wire_units.hpp"

namespace rowpilot::pipeline {

TrackingSource::TrackingSource(const planner::Trajectory& plan, const VehicleProfile& vehicle, const tracker::TrackerConfig& config,
                               double rate_hz)
    : path_(std::make_shared<const tracker::PathReference>(plan)),
      units_(link::wire_units(vehicle)),
      tracker_(tracker::make_tracker(path_, vehicle, config, 1.0 / rate_hz)),
      odometry_(vehicle.geometry, plan.samples.front().pose()),
      duration_s_(plan.duration_s()),
      guard_(vehicle, tracker::plan_area(plan)),
      lanes_(path_->trajectory()) {
  s_.segments_total = path_->segments().size();
  s_.lanes_total = lanes_.total();
}

void TrackingSource::keep_progress(std::filesystem::path path, FieldProgress progress) {
  progress_path_ = std::move(path);
  progress_ = std::move(progress);
  progress_->pose = odometry_.pose();
  progress_->finished = false;
  write_progress(progress_path_, *progress_);  // a path that cannot be written is an error before anything moves
}

void TrackingSource::record_progress(const tracker::StepResult& r, std::size_t segment_before, double t_s) {
  const auto& segments = path_->segments();
  std::vector<int> now;
  if (tracker_.finished() || tracker_.segment() != segment_before) {
    now = lanes_.passed(segments[std::min(segment_before, segments.size() - 1)].last);
  }
  if (r.phase == tracker::TrackerPhase::drive) {
    for (int lane : lanes_.passed(r.reference.sample)) now.push_back(lane);
  }
  s_.lanes_done = lanes_.done().size();
  if (!progress_) return;
  for (int lane : now) {
    const auto index = static_cast<std::size_t>(lane);
    if (lane >= 0 && index < progress_->lanes.size() &&
        std::find(progress_->done.begin(), progress_->done.end(), index) == progress_->done.end()) {
      progress_->done.push_back(index);
    }
  }
  const bool due = !now.empty() || tracker_.finished() || !progress_written_s_ || t_s >= *progress_written_s_ + 1.0;
  if (!due) return;
  const auto lane = lanes_.lane_at(r.reference.sample);
  progress_->current = lane && lane->first >= 0 ? std::optional<std::size_t>(static_cast<std::size_t>(lane->first)) : std::nullopt;
  progress_->current_m = lane ? lane->second : 0.0;
  progress_->pose = odometry_.pose();
  progress_->stream_time_s = t_s;
  progress_->finished = tracker_.finished();
  try {
    write_progress(progress_path_, *progress_);
    progress_written_s_ = t_s;
  } catch (const Error& e) {
    s_.progress_error = e.what();
    progress_written_s_ = t_s;  // try again in a second
  }
}

void TrackingSource::watch_obstacles(inputs::ObstacleInput* input, std::optional<maps::Polygon> area) {
  obstacle_input_ = input;
  if (area) guard_.set_area(std::move(area));
}

void TrackingSource::report_obstacle(const maps::ObstacleReport& report) {
  const std::lock_guard<std::mutex> lock(reported_mutex_);
  reported_.push_back(report);
}

void TrackingSource::take_obstacles(double t_s) {
  std::vector<maps::ObstacleReport> reports;
  {
    const std::lock_guard<std::mutex> lock(reported_mutex_);
    reports.swap(reported_);
  }
  if (obstacle_input_ != nullptr) {
    for (maps::ObstacleReport& r : obstacle_input_->poll()) reports.push_back(std::move(r));
  }
  for (const maps::ObstacleReport& r : reports) guard_.report(r, t_s);
  guard_.update(tracker_, t_s, wheels_);
  for (; told_ < guard_.events().size(); ++told_) {
    if (tell_) tell_(guard_.events()[told_].t_s + host_minus_stream_s_, guard_.events()[told_]);
  }
}

TrackingSource::TrackingSource(const planner::Trajectory& plan, const VehicleProfile& vehicle, const tracker::TrackerConfig& config,
                               double rate_hz, inputs::PoseInput& poses, const inputs::PoseGateOptions& gate)
    : TrackingSource(plan, vehicle, config, rate_hz) {
  poses_ = &poses;
  gate_ = gate;
}

void TrackingSource::on_frame(double host_time_s, link::Direction direction, const link::protocol::Frame& frame, double stream_time_s) {
  host_minus_stream_s_ = host_time_s - stream_time_s;
  link::protocol::Telemetry t;
  if (direction != link::Direction::firmware_to_host || !link::protocol::parse(frame, t)) return;
  const WheelStates measured = link::wheels_of(t, units_);
  odometry_.update(measured, static_cast<double>(t.time_ms) / 1000.0);
  wheels_ = measured;
  ++s_.telemetry;
  const Vec2 at{odometry_.pose().x_m, odometry_.pose().y_m};
  if (path_points_.empty() || (at - path_points_.back()).norm() >= 0.05) path_points_.push_back(at);
}

bool TrackingSource::take_pose(double t_s) {
  const auto fix = poses_->poll();
  if (fix) {
    const auto jump = inputs::pose_jump(*fix, odometry_.pose(), odometry_.distance_m() - distance_at_fix_m_,
                                        odometry_.turned_rad() - turned_at_fix_rad_, gate_);
    if (jump) {
      ++s_.jumps_rejected;
      s_.last_jump = *jump;
      if (++rejected_in_a_row_ >= gate_.max_rejected_in_a_row) {
        s_.abort_reason = std::to_string(rejected_in_a_row_) + " external poses in a row disagree with the odometry (the last " + *jump +
                          (last_fix_s_ ? "): the pose source is wrong, or the odometry has drifted (wheel slip)"
                                       : "): the robot is not where the plan starts, or the pose source is wrong");
        return false;
      }
    } else {
      odometry_.reset(*fix);
      ++s_.fixes;
      last_fix_s_ = t_s;
      distance_at_fix_m_ = odometry_.distance_m();
      turned_at_fix_rad_ = odometry_.turned_rad();
      rejected_in_a_row_ = 0;
    }
  }
  if (last_fix_s_) s_.max_fix_gap_s = std::max(s_.max_fix_gap_s, t_s - *last_fix_s_);
  if (!first_step_s_) first_step_s_ = t_s;
  const double silent_s = t_s - last_fix_s_.value_or(*first_step_s_);
  if (gate_.max_silence_s > 0.0 && silent_s > gate_.max_silence_s) {
    s_.abort_reason = (last_fix_s_ ? "no external pose accepted for " : "no external pose accepted in the first ") + fixed(silent_s, 1) +
                      " s (the limit is " + fixed(gate_.max_silence_s, 1) + " s): the pose source is silent, or all its poses are rejected";
    return false;
  }
  return true;
}

link::SourceStep TrackingSource::next(double t_s) {
  if (poses_ != nullptr) {
    if (!take_pose(t_s)) return {link::SourceStep::Kind::finished, {}};
    if (!last_fix_s_) return hold();
  }
  if (tracker_.finished()) {
    s_.finished = true;
    return {link::SourceStep::Kind::finished, {}};
  }
  // Setpoints start from the wheels the firmware first reported (the robot stands until then).
  if (!from_wheels_ && s_.telemetry > 0) tracker_.start_from(wheels_), from_wheels_ = true;
  take_obstacles(t_s);
  if (tracker_.shared_path() != path_) {  // a dodge was spliced in: count on along it
    path_ = tracker_.shared_path();
    lanes_.follow(path_->trajectory());
    s_.segments_total = path_->segments().size();
  }
  const std::size_t segment_before = tracker_.segment();
  const tracker::StepResult r = tracker_.step(odometry_.pose(), wheels_);
  ++s_.steps;
  if (r.held) ++s_.held_steps;
  record_progress(r, segment_before, t_s);
  s_.segments_done = tracker_.finished() ? path_->segments().size() : tracker_.segment();
  if (r.limited) ++s_.limited;
  if (r.stop_reason) ++s_.stopped, s_.last_stop_reason = *r.stop_reason;
  if (r.phase == tracker::TrackerPhase::drive) {
    cross_track_.add(r.reference.cross_track_m);
  }
  // The mode of the stretch driven (informational on the wire): a segment that rolls from straight wheels into a crab changes it on the
  // move.
  const SteeringMode mode = r.phase == tracker::TrackerPhase::drive ? r.reference.mode
                            : r.segment < path_->segments().size()  ? path_->segments()[r.segment].mode
                                                                    : SteeringMode::counter_phase;
  const auto wire = link::to_wire_setpoint(mode, r.setpoints, units_, 0);
  if (!wire) {
    // Cannot happen within the profile's limits, which the tracker keeps; stop rather than send nonsense.
    s_.abort_reason = "a setpoint does not fit the protocol's fields";
    return {link::SourceStep::Kind::finished, {}};
  }
  return {link::SourceStep::Kind::setpoint, *wire};
}

link::SourceStep TrackingSource::hold() {
  ++s_.steps_waiting;
  WheelStates still{};
  for (std::size_t i = 0; i < 4; ++i) still[i].angle_rad = wheels_[i].angle_rad;
  const auto wire = link::to_wire_setpoint(path_->segments().front().mode, still, units_, 0);
  if (!wire) return {link::SourceStep::Kind::finished, {}};  // angles from TELEMETRY always fit
  return {link::SourceStep::Kind::setpoint, *wire};
}

LiveTrackingSummary TrackingSource::summary() const {
  LiveTrackingSummary s = s_;
  s.cross_track_rms_m = cross_track_.rms_m();
  s.cross_track_max_m = cross_track_.max_m();
  const planner::TrajectorySample& end = path_->trajectory().samples.back();
  s.end_error_m = std::hypot(odometry_.pose().x_m - end.x_m, odometry_.pose().y_m - end.y_m);
  s.distance_m = odometry_.distance_m();
  s.obstacles = guard_.counts();
  s.obstacle_events = guard_.events();
  return s;
}

}  // namespace rowpilot::pipeline
