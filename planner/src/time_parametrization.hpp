#pragma once
// Timing pieces into a trajectory (speed profiles under the motion model's
// caps, the steering's rate and acceleration, re-steering stops). Internal
// to the planner: the public entry is time_parametrize (smoother.hpp).

#include <vector>

#include "smoothing_pieces.hpp"

namespace rowpilot::planner::smoothing {

// The steering acceleration at each point of a timed drive, the worst wheel's
// (rad/s^2): the change of the wheel's rate from the interval before the point
// to the interval after it, over the mean of their durations. Each end is at
// rest, its wheels still: a rate of 0 over no time on the outside.
[[nodiscard]] std::vector<double> steering_accels(const std::vector<WheelAngles>& angles, const std::vector<double>& t);

// Builds the trajectory from pieces: each drive (a piece and those that roll
// in after it) timed from rest to rest, and a stop sample before it wherever
// the wheels must re-steer.
[[nodiscard]] Trajectory assemble(const Trajectory& like, const std::vector<Piece>& pieces, const MotionModel& model, double lane_speed);

// Times samples driven as one drive, rolling through every joint (a stretch
// spliced into a plan while the robot drives: replan.hpp): from `v_first` at
// the first sample to `v_last` at the last, under the caps time_parametrize
// applies (the mode's and kind's top speeds, the lane speed, the steering's
// rate and acceleration). Sets each sample's t_s and s_m (from the first
// sample's), speed and yaw rate; false, the samples' times unusable, when
// the end speeds cannot be kept (the stretch needs a slower start or end).
[[nodiscard]] bool time_rolled(std::vector<TrajectorySample>& samples, const MotionModel& model, double lane_speed, double v_first,
                               double v_last);

// The pieces as the plan drives them: cut at its stops, rolling through the joints it does not stop at.
[[nodiscard]] std::vector<Piece> as_planned(const std::vector<Piece>& pieces);

}  // namespace rowpilot::planner::smoothing
