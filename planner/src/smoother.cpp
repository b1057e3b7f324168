#include "rowpilot/planner/smoother.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"
#include "smoother_costs.hpp"
#include "smoothing_pieces.hpp"
#include "time_parametrization.hpp"

namespace rowpilot::planner {
namespace {

using namespace smoothing;

// The corridor a lane piece keeps within, if the options give its lane's.
std::optional<double> corridor_of(const SmootherOptions& o, const Piece& p) {
  if (p.kind != SegmentKind::lane || p.lane_id < 0 || static_cast<std::size_t>(p.lane_id) >= o.corridor_half_width_m.size()) {
    return std::nullopt;
  }
  return o.corridor_half_width_m[static_cast<std::size_t>(p.lane_id)];
}

}  // namespace

std::vector<double> corridor_half_widths(const std::vector<maps::Lane>& lanes) {
  std::vector<double> out;
  out.reserve(lanes.size());
  for (const maps::Lane& l : lanes) out.push_back(l.corridor_half_width_m);
  return out;
}

namespace {

// The curvature the smoother aims for and the limits it checks against.
struct CurvatureBounds {
  double k_max = 0.0;           // the tightest radius through the exact kinematics
  double k_target = 0.0;        // 3 % inside it, so that the result lands within it
  double rate_max_radps = 0.0;  // the steering's
  double sensitivity = 1e-3;    // of the fastest wheel angle to curvature, rad per 1/m

  explicit CurvatureBounds(const MotionModel& model) {
    k_max = 1.0 / model.capabilities().min_radius_counter_phase_m;
    k_target = 0.97 * k_max;
    // The fastest wheel angle's sensitivity to curvature, through the exact
    // kinematics, at the tightest turn (where it is largest).
    Primitive a, b;
    a.kind = b.kind = PrimitiveKind::arc;
    a.curvature_1pm = 0.95 * k_max;
    b.curvature_1pm = 0.95 * k_max - 0.01;
    const auto wa = model.wheel_angles(a, {}), wb = model.wheel_angles(b, {});
    if (wa && wb) {
      for (std::size_t w = 0; w < 4; ++w) sensitivity = std::max(sensitivity, std::abs((*wa)[w] - (*wb)[w]) / 0.01);
    }
    rate_max_radps = model.profile().steering.rate_max_radps;
  }
  // The curvature rate (1/m per m) the steering follows at this speed.
  [[nodiscard]] double rate_limit(double speed_mps) const { return rate_max_radps / (sensitivity * std::max(speed_mps, 0.05)); }
};

// Counter-phase runs with a bend, long enough to bend smoothly; the rest stay as planned.
bool worth_smoothing(const Piece& p) {
  return !p.pivot && p.mode == SteeringMode::counter_phase && p.poses.size() >= 6 && !straight(p) && arc_lengths(p).back() >= 0.5;
}

// A lane run the steering already follows at the lane speed, so smoothing
// has nothing to give: no planned stop inside (it starts and ends at rest,
// where the wheels take its end curvatures), a curvature within the
// tightest turn's, and between its interior points no change of curvature
// faster than the steering follows (a curved row drawn as a fine polyline
// or an arc; a polyline's corners are not followed and are smoothed).
bool followable_as_planned(const Piece& p, const CurvatureBounds& b, double lane_speed_mps) {
  if (p.kind != SegmentKind::lane || !p.stops.empty()) return false;
  const std::vector<double> s = arc_lengths(p);
  const std::vector<double> k = curvatures(p, s);
  const double limit = b.rate_limit(lane_speed_mps);
  for (std::size_t i = 1; i + 1 < k.size(); ++i) {
    if (std::abs(k[i]) > b.k_target) return false;
    if (i >= 2 && std::abs(k[i] - k[i - 1]) > limit * (s[i] - s[i - 1])) return false;
  }
  return true;
}

// ---------------------------------------------------------------- windows
//
// What is smoothed is a window: consecutive linkable pieces smoothed as one
// path, so that the robot rolls from each into the next with continuous
// curvature. A long piece with nothing to smooth (a straight or followable
// lane) is an anchor: it stays as planned, and only its last and first
// metre join the windows after and before it, so that a transition is
// smoothed together with the ends of the lanes it joins and the curvature
// ramps up as the robot leaves one row and down as it enters the next.

constexpr double kAnchorMin_m = 3.0;  // an anchor is at least this long ...
constexpr double kEdge_m = 1.0;       // ... and lends this much of each end to a window

enum class Role { anchor, edge, member, solo };

struct Part {
  Piece piece;
  Role role = Role::solo;
};

// The index of the first pose at arc length >= at.
std::size_t index_at(const std::vector<double>& s, double at) {
  return static_cast<std::size_t>(std::lower_bound(s.begin(), s.end(), at) - s.begin());
}

// The pieces as parts: anchors split into their edges next to a window and
// their body; pieces a window may take are members; crab runs and pivots solo.
std::vector<Part> parts_of(const std::vector<Piece>& pieces, const std::vector<bool>& to_smooth) {
  const auto material = [&](std::size_t i) { return !pieces[i].pivot && pieces[i].mode == SteeringMode::counter_phase; };
  std::vector<bool> anchor(pieces.size());
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    anchor[i] = material(i) && !to_smooth[i] && pieces[i].stops.empty() && arc_lengths(pieces[i]).back() >= kAnchorMin_m;
  }
  const auto window_side = [&](std::size_t i, std::size_t j) {
    return material(j) && !anchor[j] && linkable(pieces[std::min(i, j)], pieces[std::max(i, j)]);
  };
  std::vector<Part> out;
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    const Piece& p = pieces[i];
    if (!anchor[i]) {
      out.push_back({p, material(i) ? Role::member : Role::solo});
      continue;
    }
    const std::vector<double> s = arc_lengths(p);
    const std::size_t last = p.poses.size() - 1;
    const std::size_t head = i > 0 && window_side(i, i - 1) ? std::max<std::size_t>(1, index_at(s, kEdge_m)) : 0;
    const std::size_t tail = i + 1 < pieces.size() && window_side(i, i + 1) ? std::min(last - 1, index_at(s, s.back() - kEdge_m)) : last;
    if (head >= tail) {  // too coarse a polyline to cut: the whole piece stays as planned
      out.push_back({p, Role::anchor});
      continue;
    }
    if (head > 0) {
      out.push_back({sub_piece(p, 0, head), Role::edge});
      out.back().piece.stop_before = p.stop_before;
    }
    out.push_back({sub_piece(p, head, tail), Role::anchor});
    if (head == 0) out.back().piece.stop_before = p.stop_before;
    if (tail < last) out.push_back({sub_piece(p, tail, last), Role::edge});
  }
  return out;
}

struct Window {
  std::size_t first = 0, last = 0;                // parts [first, last)
  bool from_anchor = false, into_anchor = false;  // rolls in from / out into an anchor
  Piece path;                                     // the parts joined and resampled
  std::vector<std::size_t> ends;                  // the index in `path` of each part's last pose
  std::vector<double> ds;                         // per interval: its planned length
  std::vector<std::optional<double>> corridor;    // per pose: the lane corridor it keeps within
  std::vector<double> speed;                      // per pose: the speed planned there
  // Points held at each end: three on an anchor's path; at rest, at the
  // start the first point (its heading a StartHeading term: the robot sets
  // its wheels to the first curvature standing), at the end two, the second
  // to last on the end heading (the wheels straighten over the last interval
  // as the robot comes to rest).
  [[nodiscard]] std::size_t held_front() const { return from_anchor ? 3 : 1; }
  [[nodiscard]] std::size_t held_back() const { return into_anchor ? 3 : 2; }
};

// The maximal runs of linkable edges and members.
std::vector<Window> windows_of(const std::vector<Part>& parts) {
  std::vector<Window> out;
  const auto takes = [&](std::size_t i) { return parts[i].role == Role::edge || parts[i].role == Role::member; };
  for (std::size_t i = 0; i < parts.size();) {
    if (!takes(i)) {
      ++i;
      continue;
    }
    Window w;
    w.first = i;
    w.last = i + 1;
    while (w.last < parts.size() && takes(w.last) && linkable(parts[w.last - 1].piece, parts[w.last].piece)) ++w.last;
    // An edge is cut from its anchor, and lies on its path.
    w.from_anchor = parts[w.first].role == Role::edge && w.first > 0 && parts[w.first - 1].role == Role::anchor;
    w.into_anchor = parts[w.last - 1].role == Role::edge && w.last < parts.size() && parts[w.last].role == Role::anchor;
    out.push_back(w);
    i = w.last;
  }
  return out;
}

// The window's parts joined, as planned (for the worth-smoothing test and notes).
Piece joined(const std::vector<Part>& parts, const Window& w) {
  Piece p = parts[w.first].piece;
  for (std::size_t j = w.first + 1; j < w.last; ++j) {
    const Piece& q = parts[j].piece;
    p.poses.insert(p.poses.end(), q.poses.begin() + 1, q.poses.end());
    p.crab.insert(p.crab.end(), q.crab.begin() + 1, q.crab.end());
  }
  // The notes name the window by its first member: the transition, or the lane that needed smoothing.
  for (std::size_t j = w.first; j < w.last; ++j) {
    if (parts[j].role == Role::member) {
      p.kind = parts[j].piece.kind, p.lane_id = parts[j].piece.lane_id;
      break;
    }
  }
  return p;
}

// Fills the window's path: each part resampled on its own (so every join is
// a point), and where the window starts or ends at rest its second and
// second-to-last points placed along the end headings: at the end, holding
// two points holds position and heading; at the start, the solver's first
// guess (a StartHeading term holds the heading). Next to an anchor three
// points are held, all on the anchor's path: curvature continues from it.
void resample(Window& w, const std::vector<Part>& parts, const SmootherOptions& o, const MotionModel& model) {
  Piece& path = w.path;
  path = parts[w.first].piece;
  path.stops.clear();
  path.poses.clear();
  path.crab.clear();
  w.ends.clear();
  w.ds.clear();
  w.corridor.clear();
  w.speed.clear();
  for (std::size_t j = w.first; j < w.last; ++j) {
    const Piece& q = parts[j].piece;
    const std::vector<Pose2> u = uniform_poses(q, o.spacing_m);
    const std::optional<double> corridor = corridor_of(o, q);
    const double speed = std::min(q.kind == SegmentKind::lane ? o.lane_speed_mps : model.limits().speed_cap_mps(q.kind),
                                  model.profile().mode_limits.counter_phase_mps);
    for (std::size_t i = path.poses.empty() ? 0 : 1; i < u.size(); ++i) {
      if (!path.poses.empty()) w.ds.push_back(std::max(1e-3, seg(path.poses.back(), u[i])));
      path.poses.push_back(u[i]);
      path.crab.push_back(q.crab.front());
      w.corridor.push_back(corridor);
      w.speed.push_back(speed);
    }
    w.ends.push_back(path.poses.size() - 1);
  }
  const std::size_t n = path.poses.size();
  if (n < 5) return;
  const double flip = path.direction == DrivingDirection::reverse ? kPi : 0.0;
  const Pose2 a = path.poses.front(), b = path.poses.back();
  if (!w.from_anchor) {
    path.poses[1].x_m = a.x_m + w.ds.front() * std::cos(a.yaw_rad + flip);
    path.poses[1].y_m = a.y_m + w.ds.front() * std::sin(a.yaw_rad + flip);
  }
  if (!w.into_anchor) {
    path.poses[n - 2].x_m = b.x_m - w.ds.back() * std::cos(b.yaw_rad + flip);
    path.poses[n - 2].y_m = b.y_m - w.ds.back() * std::sin(b.yaw_rad + flip);
  }
}

// One Ceres problem over every window worth smoothing: each window's points
// are parameter blocks, its ends held.
class SmoothingProblem {
 public:
  SmoothingProblem(const MotionModel& model, const FootprintChecker& checker, const SmootherOptions& o)
      : model_(model),
        checker_(checker),
        o_(o),
        bounds_(model),
        grid_(checker.distance_field().values().data(), 0, checker.distance_field().spec().height, 0,
              checker.distance_field().spec().width),
        field_(grid_) {}

  [[nodiscard]] const CurvatureBounds& bounds() const noexcept { return bounds_; }

  // Adds the residuals of a resampled window; `pts` is its points' storage.
  void add_window(const Window& win, std::vector<std::array<double, 2>>& pts) {
    const Piece& r = win.path;
    const std::size_t n = r.poses.size();
    pts.resize(n);
    for (std::size_t i = 0; i < n; ++i) pts[i] = {r.poses[i].x_m, r.poses[i].y_m};
    const SmootherWeights& w = o_.weights;
    for (std::size_t i = 0; i < n; ++i) {
      problem_.AddParameterBlock(pts[i].data(), 2);
      problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<Deviation, 2, 2>(new Deviation{w.deviation, pts[i][0], pts[i][1]}), nullptr,
                                pts[i].data());
      if (const auto half = win.corridor[i]) {
        problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<Corridor, 1, 2>(new Corridor{w.corridor, pts[i][0], pts[i][1], *half}),
                                  nullptr, pts[i].data());
      }
    }
    for (std::size_t i = 0; i + 1 < n; ++i) {
      problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<Spacing, 1, 2, 2>(new Spacing{w.spacing, win.ds[i]}), nullptr,
                                pts[i].data(), pts[i + 1].data());
    }
    for (std::size_t i = 1; i + 1 < n; ++i) {
      double* a = pts[i - 1].data();
      double* b = pts[i].data();
      double* c = pts[i + 1].data();
      problem_.AddResidualBlock(
          new ceres::AutoDiffCostFunction<CurvatureLimit, 1, 2, 2, 2>(new CurvatureLimit{w.curvature, bounds_.k_target}), nullptr, a, b, c);
      // Clearance terms only where an obstacle is near enough to matter: the
      // deviation term keeps points within a few decimetres of the plan.
      if (checker_.clearance(r.poses[i]) <= 0.5) add_clearance(a, b, c);
      if (i + 2 < n) {
        double* d = pts[i + 2].data();
        const double ds = 0.5 * (win.ds[i - 1] + win.ds[i + 1]);
        problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<CurvatureChange, 1, 2, 2, 2, 2>(new CurvatureChange{w.smoothness}),
                                  nullptr, a, b, c, d);
        problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<CurvatureRate, 1, 2, 2, 2, 2>(
                                      new CurvatureRate{w.curvature_rate, 1.0 / ds, bounds_.rate_limit(win.speed[i])}),
                                  nullptr, a, b, c, d);
      }
    }
    // The ends are held: their positions and headings, and next to an anchor its curvature.
    for (std::size_t i = 0; i < win.held_front(); ++i) problem_.SetParameterBlockConstant(pts[i].data());
    for (std::size_t i = 0; i < win.held_back(); ++i) problem_.SetParameterBlockConstant(pts[n - 1 - i].data());
    const double flip = r.direction == DrivingDirection::reverse ? kPi : 0.0;
    if (!win.from_anchor) {
      const double h = r.poses.front().yaw_rad + flip;
      problem_.AddResidualBlock(
          new ceres::AutoDiffCostFunction<StartHeading, 1, 2, 2, 2>(new StartHeading{w.start_heading, std::cos(h), std::sin(h)}), nullptr,
          pts[0].data(), pts[1].data(), pts[2].data());
    }
  }

  // Solves (single-threaded: the same result on any machine); false when
  // Ceres' solution is not usable. `summary_line` gets the solver's summary.
  bool solve(std::string& summary_line) {
    if (problem_.NumResidualBlocks() == 0) return true;
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    so.max_num_iterations = o_.max_iterations;
    so.function_tolerance = 1e-8;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem_, &summary);
    summary_line = "Ceres: " + std::to_string(summary.iterations.size()) + " iterations, cost " + fixed(summary.initial_cost, 3) + " -> " +
                   fixed(summary.final_cost, 3) + (summary.IsSolutionUsable() ? "" : " (not usable: kept as planned)");
    return summary.IsSolutionUsable();
  }

  // Why a smoothed run cannot be taken (collision, a wheel beyond its range,
  // a kink, uneven points, leaving the corridor), or nothing when it can.
  // `before`: the run as resampled before smoothing.
  [[nodiscard]] std::optional<std::string> refusal(const Piece& candidate, const Window& before) const {
    const std::vector<double> s = arc_lengths(candidate);
    const std::vector<double> k = curvatures(candidate, s);
    for (std::size_t i = 0; i < candidate.poses.size(); ++i) {
      if (checker_.clearance(candidate.poses[i]) < 0.0) return "would collide";
      Primitive arc;
      arc.kind = PrimitiveKind::arc;
      arc.direction = candidate.direction;
      arc.curvature_1pm = k[i];
      if (!model_.wheel_angles(arc, {})) return "would need a wheel beyond its angle limit";
      // The headings must agree: no interval may turn faster than the tightest radius allows.
      if (i > 0 && std::abs(angle_diff(candidate.poses[i].yaw_rad, candidate.poses[i - 1].yaw_rad)) >
                       bounds_.k_max * (s[i] - s[i - 1]) * 1.05 + 1e-9) {
        return "would kink (a heading step beyond the tightest turn)";
      }
      // Points stay about evenly spaced: a trajectory's samples are at most 1.5 spacings apart.
      if (i > 0 && s[i] - s[i - 1] > 1.4 * o_.spacing_m) return "would spread its points unevenly";
      const Pose2& planned = before.path.poses[i];
      if (before.corridor[i] &&
          std::hypot(candidate.poses[i].x_m - planned.x_m, candidate.poses[i].y_m - planned.y_m) > *before.corridor[i]) {
        return "would leave the lane corridor";
      }
    }
    return std::nullopt;
  }

 private:
  void add_clearance(double* a, double* b, double* c) {
    const int nc = static_cast<int>(checker_.circle_centres().size());
    auto* clear = new ceres::DynamicAutoDiffCostFunction<Clearance>(
        new Clearance{&field_, &checker_.distance_field().spec(), &checker_.circle_centres(), o_.weights.clearance,
                      checker_.circle_radius_m(), checker_.margin_m() + o_.target_clearance_m, std::numeric_limits<double>::quiet_NaN()});
    clear->AddParameterBlock(2);
    clear->AddParameterBlock(2);
    clear->AddParameterBlock(2);
    clear->SetNumResiduals(nc);
    problem_.AddResidualBlock(clear, nullptr, a, b, c);
  }

  const MotionModel& model_;
  const FootprintChecker& checker_;
  const SmootherOptions& o_;
  CurvatureBounds bounds_;
  ceres::Grid2D<double, 1> grid_;
  Interpolator field_;
  ceres::Problem problem_;
};

// The note for a window kept as planned. A transition carries the lane it
// leads to; the last leads to none.
std::string kept_note(const Piece& kept, const std::string& why) {
  const std::string which =
      kept.lane_id >= 0 ? (kept.kind == SegmentKind::lane ? " of lane " : " into lane ") + std::to_string(kept.lane_id) : " to the end";
  return "a " + std::string(to_string(kept.kind)) + " run" + which + " kept as planned: smoothing " + why;
}

// The windows' pieces as smoothed (or, refused or not smoothed, as planned
// with their stops) and the anchors between, in order, each marked where the
// robot rolls into it.
std::vector<Piece> assemble_parts(const std::vector<Part>& parts, const std::vector<Window>& windows,
                                  const std::vector<std::optional<Piece>>& smoothed) {
  std::vector<Piece> out;
  std::vector<bool> rolled;  // set by a smoothed window, per output piece
  std::size_t wi = 0;
  for (std::size_t i = 0; i < parts.size();) {
    if (wi < windows.size() && windows[wi].first == i) {
      const Window& w = windows[wi];
      if (const auto& path = smoothed[wi]) {
        std::size_t from = 0;
        for (std::size_t j = w.first; j < w.last; ++j) {
          Piece q = parts[j].piece;
          const std::size_t to = w.ends[j - w.first];
          q.poses.assign(path->poses.begin() + static_cast<std::ptrdiff_t>(from),
                         path->poses.begin() + static_cast<std::ptrdiff_t>(to) + 1);
          q.crab.assign(q.poses.size(), parts[j].piece.crab.front());
          q.stops.clear();
          out.push_back(std::move(q));
          rolled.push_back(j > w.first || w.from_anchor);
          from = to;
        }
      } else {
        for (std::size_t j = w.first; j < w.last; ++j) {
          for (Piece& q : split_at_stops(parts[j].piece)) {
            out.push_back(std::move(q));
            rolled.push_back(false);
          }
        }
      }
      i = w.last;
      // The anchor a smoothed window ends in is rolled into.
      if (smoothed[wi] && w.into_anchor && i < parts.size()) {
        const std::size_t at = out.size();
        for (Piece& q : split_at_stops(parts[i].piece)) {
          out.push_back(std::move(q));
          rolled.push_back(false);
        }
        rolled[at] = true;
        ++i;
      }
      ++wi;
      continue;
    }
    for (Piece& q : split_at_stops(parts[i].piece)) {
      out.push_back(std::move(q));
      rolled.push_back(false);
    }
    ++i;
  }
  roll_where_planned(out);
  for (std::size_t i = 0; i < out.size(); ++i) out[i].rolls_in = out[i].rolls_in || rolled[i];
  return out;
}

}  // namespace

void SmootherOptions::validate() const {
  require_option_in("SmootherOptions::lane_speed_mps", lane_speed_mps, 0.0, 20.0, true, "m/s");
  require_option_in("SmootherOptions::spacing_m", spacing_m, 0.0, 5.0, true, "m");
  require_option_in("SmootherOptions::target_clearance_m", target_clearance_m, 0.0, 1.0, false, "m");
  require_option_in("SmootherOptions::max_iterations", max_iterations, 1.0, 100000.0, false, "");
}

SmoothResult smooth(const Trajectory& planned, const MotionModel& model, const FootprintChecker& checker, const SmootherOptions& o) {
  o.validate();
  validate(planned);
  SmoothResult result;
  result.before = path_stats(planned, model, checker);
  const std::vector<Piece> pieces = pieces_of(planned);
  SmoothingProblem problem(model, checker, o);
  std::vector<bool> to_smooth(pieces.size());
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    to_smooth[i] = worth_smoothing(pieces[i]) && !followable_as_planned(pieces[i], problem.bounds(), o.lane_speed_mps);
  }
  const std::vector<Part> parts = parts_of(pieces, to_smooth);
  std::vector<Window> windows = windows_of(parts);
  result.runs_needing_none = static_cast<int>(
      std::count_if(parts.begin(), parts.end(), [](const Part& p) { return p.role == Role::anchor || p.role == Role::solo; }));
  std::vector<std::vector<std::array<double, 2>>> points(windows.size());
  std::vector<bool> optimised(windows.size(), false);
  for (std::size_t wi = 0; wi < windows.size(); ++wi) {
    Window& w = windows[wi];
    if (!worth_smoothing(joined(parts, w))) {
      ++result.runs_needing_none;
      continue;
    }
    resample(w, parts, o, model);
    if (w.path.poses.size() < w.held_front() + w.held_back() + 1) {
      ++result.runs_needing_none;
      continue;
    }
    optimised[wi] = true;
    problem.add_window(w, points[wi]);
  }
  const bool usable = problem.solve(result.solver);
  std::vector<std::optional<Piece>> smoothed(windows.size());
  const auto refuse = [&](std::size_t wi, const std::string& why) {
    ++result.runs_refused;
    ++result.refused_because[why];
    result.notes.push_back(kept_note(joined(parts, windows[wi]), why));
  };
  // Take each smoothed window only if the checks pass.
  for (std::size_t wi = 0; wi < windows.size(); ++wi) {
    if (!optimised[wi]) continue;
    if (!usable) {
      refuse(wi, "found no usable solution (Ceres)");
      continue;
    }
    Piece candidate = windows[wi].path;
    for (std::size_t i = 0; i < candidate.poses.size(); ++i)
      candidate.poses[i].x_m = points[wi][i][0], candidate.poses[i].y_m = points[wi][i][1];
    derive_headings(candidate);
    if (const auto why = problem.refusal(candidate, windows[wi])) {
      refuse(wi, *why);
    } else {
      smoothed[wi] = std::move(candidate);
      ++result.runs_smoothed;
    }
  }
  result.trajectory = assemble(planned, assemble_parts(parts, windows, smoothed), model, o.lane_speed_mps);
  validate(result.trajectory);
  result.after = path_stats(result.trajectory, model, checker);
  return result;
}

}  // namespace rowpilot::planner
