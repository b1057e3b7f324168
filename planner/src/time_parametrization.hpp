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

// The pieces as the plan drives them: cut at its stops, rolling through the joints it does not stop at.
[[nodiscard]] std::vector<Piece> as_planned(const std::vector<Piece>& pieces);

}  // namespace rowpilot::planner::smoothing
