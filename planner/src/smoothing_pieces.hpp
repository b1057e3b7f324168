#pragma once
// The pieces a trajectory is cut into for smoothing and timing, and their
// geometry (arc lengths, headings, curvatures, wheel settings). Internal to
// the planner: smoother.cpp and time_parametrization.cpp share them.

#include <cstddef>
#include <optional>
#include <vector>

#include "rowpilot/core/geometry.hpp"
#include "rowpilot/planner/motion_model.hpp"
#include "rowpilot/planner/trajectory.hpp"

namespace rowpilot::planner::smoothing {

// A trajectory is a sequence of pieces: a run (one mode, one direction, one
// kind, one lane; counter-phase or crab) or a pivot. The robot stops between
// pieces unless the later one `rolls_in`: driven into from the earlier
// without stopping, the wheels turning on the move (a smoothed join, or a
// join the plan drives through). It also stops wherever the samples repeat a
// pose inside a piece, unless that piece is smoothed.

struct Piece {
  bool pivot = false;
  SteeringMode mode = SteeringMode::counter_phase;
  DrivingDirection direction = DrivingDirection::forward;
  SegmentKind kind = SegmentKind::lane;
  int lane_id = -1;
  std::vector<Pose2> poses;        // at least two
  std::vector<double> crab;        // per pose (crab runs)
  std::vector<std::size_t> stops;  // indices of poses where the planner stopped inside the piece
  bool stop_before = false;        // the plan stops at the first pose before driving the piece
  bool rolls_in = false;
};

// Poses [from, to] of a piece, as a piece of its own without planned stops.
[[nodiscard]] Piece sub_piece(const Piece& p, std::size_t from, std::size_t to);

// The piece cut at its planned stops, for a run that stays as planned.
[[nodiscard]] std::vector<Piece> split_at_stops(const Piece& p);

// The same pose within 1e-9 (m, rad): where the samples repeat a pose, the robot stops.
[[nodiscard]] bool same_pose(const Pose2& a, const Pose2& b);

[[nodiscard]] bool same_pose(const TrajectorySample& a, const TrajectorySample& b);

// A stop between two stretches of the same mode, direction, kind and lane
// (the planner's re-steer between an arc and a straight) does not end a
// piece: driving through it is what smoothing is for. A change of any of
// those, or a pivot, does.
[[nodiscard]] std::vector<Piece> pieces_of(const Trajectory& t);

// The distance between two poses' positions.
[[nodiscard]] double seg(const Pose2& a, const Pose2& b);

// Headings of a run's poses from its points: the tangent at each point of
// the circle through it and its neighbours (the mean of what each chord
// says: its direction, turned by half the arc it spans), exact on an arc
// however unevenly the points are spaced, and along the neighbours' chord
// for even spacing; reversed when driving backwards. The given headings
// stay at the ends; crab runs keep their heading.
void derive_headings(Piece& p);

// The distance along the piece at each pose (0 at the first).
[[nodiscard]] std::vector<double> arc_lengths(const Piece& p);

// Signed curvature at each pose: Menger's (the circle through the pose and
// its neighbours, exact for points on an arc) inside; at the ends, what
// makes the end interval's heading change agree with its curvature; for a
// run of two points 2 sin(dtheta/2) / chord (exact on an arc too). Crab
// runs: 0.
[[nodiscard]] std::vector<double> curvatures(const Piece& p, const std::vector<double>& s);

// The crab angle of the wheels where a piece starts (or ends): a crab run's
// own; a counter-phase run's when it is straight there (its end curvature
// within kSameSettingCurvature_1pm of 0), a crab at 0; none otherwise.
[[nodiscard]] std::optional<double> crab_at_end(const Piece& p, bool back);

// Whether the robot can drive from `a` into `b` without stopping: in the
// same direction, meeting in one pose, and either both counter-phase runs
// (the wheels turn as it rolls) or with the wheels keeping their angles
// across the joint (a crab ramp from or to straight wheels, or between crab
// runs at one angle). A reversal, a pivot or a jump of the wheels stops it.
[[nodiscard]] bool linkable(const Piece& a, const Piece& b);

// As planned, the robot rolls from one piece into the next where it can and
// the plan did not stop there.
void roll_where_planned(std::vector<Piece>& pieces);

// The primitive the piece drives at a point of this curvature and crab angle.
[[nodiscard]] Primitive primitive_at(const Piece& p, double curvature, double crab);

// The wheel setting of a primitive; a curvature a hair beyond the limit (from
// the sampling of a planned arc at the limit) is taken at the limit, so that
// every re-steer is counted.
[[nodiscard]] WheelAngles setting(const MotionModel& model, Primitive q, const WheelAngles& current);

// The poses of a piece at a uniform spacing near `spacing` (at least one
// interval), its end poses kept exactly. Tiny planned segments (a few
// millimetres of Reeds-Shepp) disappear, which matters because discrete
// curvature over them is noise.
[[nodiscard]] std::vector<Pose2> uniform_poses(const Piece& p, double spacing);

// All the piece's points on one line.
[[nodiscard]] bool straight(const Piece& p);

}  // namespace rowpilot::planner::smoothing
