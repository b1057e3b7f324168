// mppi-omni: a baseline that follows the path as Nav2's MPPI controller
// (nav2_mppi_controller) does for a swerve robot: its "Omni" motion model,
// a body twist (vx, vy, wz) as the control, and no wheel-level steering
// limits. Each control step samples `batch` control sequences around the
// current one (Gaussian noise per step), rolls them out over the horizon,
// scores them with Nav2's path-following critics (PathAlign with the path's
// orientations, PathFollow, Goal and GoalAngle near the segment's end, and
// the Constraint critic), weighs them by exp(-(S - S_min) / temperature)
// with the control cost gamma, smooths the weighted sequence with Nav2's
// Savitzky-Golay filter, and sends its first control. The twist then goes
// through the actuator envelope like every controller's: what the wheels
// cannot do in time is done less (docs/tracker.md, "Baselines").
//
// Where it differs from Nav2, for the same robot and the same job: it drives
// at the tracker's speed (the plan's, braking to the segment's end), as every
// controller here does, and decides the direction of travel and the yaw
// rate (Nav2 would also choose the speed, and stop within a goal tolerance
// of 25 cm where a segment here ends within millimetres); the yaw-rate and
// acceleration limits are the robot's; the noise is drawn anew each step from a generator seeded per
// run, so that runs repeat; and it replans every control period, shifting
// its sequence by the period.

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/tracker/controller.hpp"
#include "rowpilot/vehicle_model/capabilities.hpp"

namespace rowpilot::tracker {
namespace {

constexpr GainSpec kGains[] = {
    {"batch", 300.0, 10.0, 5000.0, "sampled control sequences per step (a count)"},
    {"time_steps", 40.0, 5.0, 200.0, "steps of the horizon (a count)"},
    {"model_dt_s", 0.05, 0.01, 0.2, "rollout step (s)"},
    {"temperature", 1.0, 0.001, 100.0, "softmax temperature"},
    {"gamma", 0.015, 0.0, 10.0, "control-cost weight"},
    {"vx_std", 0.2, 0.0, 5.0, "noise of vx (m/s)"},
    {"vy_std", 0.2, 0.0, 5.0, "noise of vy (m/s)"},
    {"wz_std", 0.4, 0.0, 10.0, "noise of wz (rad/s)"},
    {"wz_max_radps", 3.0, 0.1, 20.0, "yaw-rate limit (rad/s)"},
    {"path_align_weight", 14.0, 0.0, 1000.0, "PathAlign critic weight"},
    {"path_follow_weight", 5.0, 0.0, 1000.0, "PathFollow critic weight"},
    {"goal_weight", 5.0, 0.0, 1000.0, "Goal critic weight"},
    {"goal_angle_weight", 3.0, 0.0, 1000.0, "GoalAngle critic weight"},
    {"constraint_weight", 4.0, 0.0, 1000.0, "Constraint critic weight"},
};

struct Control {
  double vx = 0.0, vy = 0.0, wz = 0.0;
};

// Nav2's 9-tap order-2 Savitzky-Golay kernel.
constexpr std::array<double, 9> kSavGol = {-21.0 / 231, 14.0 / 231, 39.0 / 231, 54.0 / 231, 59.0 / 231,
                                           54.0 / 231,  39.0 / 231, 14.0 / 231, -21.0 / 231};

class MppiOmni final : public Controller {
 public:
  explicit MppiOmni(const ControllerSetup& s)
      : Controller(s),
        dt_(s.dt_s),
        batch_(static_cast<int>(std::lround(s.gains["batch"]))),
        steps_(static_cast<int>(std::lround(s.gains["time_steps"]))),
        model_dt_(s.gains["model_dt_s"]),
        temperature_(s.gains["temperature"]),
        gamma_(s.gains["gamma"]),
        std_{s.gains["vx_std"], s.gains["vy_std"], s.gains["wz_std"]},
        w_align_(s.gains["path_align_weight"]),
        w_follow_(s.gains["path_follow_weight"]),
        w_goal_(s.gains["goal_weight"]),
        w_goal_angle_(s.gains["goal_angle_weight"]),
        w_constraint_(s.gains["constraint_weight"]),
        rng_(s.seed * 0x9E3779B97F4A7C15ull + 7),
        u_(static_cast<std::size_t>(steps_)) {
    w_max_ = s.gains["wz_max_radps"];
    a_max_ = s.profile.drive.max_accel_mps2;
    az_max_ = pivot_yaw_accel_radps2(s.profile);
  }
  [[nodiscard]] std::string_view name() const noexcept override { return "mppi-omni"; }

  void begin_segment(const PathReference&, std::size_t) override {
    std::fill(u_.begin(), u_.end(), Control{});
    history_.clear();
    last_ = {};
  }

  [[nodiscard]] ControlOutput drive(const ControlContext& c) noexcept override {
    const double speed_cap = std::max(c.speed_mps, 0.05);
    const double travel = angle_diff(c.reference.travel_rad, c.measured.yaw_rad);  // the path's direction, in the body frame
    // The local path ahead (Nav2's pruned plan), every 5 cm, with its headings.
    path_.clear();
    const double length = std::min(c.reference.remaining_m, 1.5 * speed_cap * steps_ * model_dt_ + 1.0);
    for (double s = 0.0; s <= length + 1e-9; s += 0.05) path_.push_back(c.path.ahead(c.reference, s));
    if (path_.size() < 2) path_.push_back(c.path.ahead(c.reference, c.reference.remaining_m));
    std::vector<double> cumulative(path_.size(), 0.0);
    for (std::size_t i = 1; i < path_.size(); ++i) cumulative[i] = cumulative[i - 1] + (path_[i].point - path_[i - 1].point).norm();
    const PathPoint& goal = c.path.ahead(c.reference, c.reference.remaining_m);
    const double to_goal = c.reference.remaining_m;

    // Shift the sequence by the control period since the last step (Nav2 shifts by one model step).
    shift_ += dt_ / model_dt_;
    while (shift_ >= 1.0) {
      std::rotate(u_.begin(), u_.begin() + 1, u_.end());
      u_.back() = u_[u_.size() - 2];
      shift_ -= 1.0;
    }
    // Sample, roll out, score.
    std::normal_distribution<double> n(0.0, 1.0);
    const auto B = static_cast<std::size_t>(batch_), T = static_cast<std::size_t>(steps_);
    const double now = std::hypot(last_.vx, last_.vy);
    speed_at.resize(T);
    for (std::size_t t = 0; t < T; ++t) speed_at[t] = std::min(speed_cap, now + a_max_ * (dt_ + model_dt_ * static_cast<double>(t)));
    noise_.resize(B * T);
    costs_.assign(B, 0.0);
    ends_.resize(B);
    std::vector<Pose2> traj(T);
    std::vector<std::size_t> furthest(B, 0);
    std::size_t furthest_all = 0;
    for (std::size_t k = 0; k < B; ++k) {
      Pose2 pose{c.measured.x_m, c.measured.y_m, c.measured.yaw_rad};
      Control v = last_;
      double s_traj = 0.0, control_cost = 0.0, constraint = 0.0;
      for (std::size_t t = 0; t < T; ++t) {
        Control& e = noise_[k * T + t];
        e = {std_[0] * n(rng_), std_[1] * n(rng_), std_[2] * n(rng_)};
        Control cv{u_[t].vx + e.vx, u_[t].vy + e.vy, u_[t].wz + e.wz};
        // Nav2's control cost: gamma / sigma^2 * u (cv - u).
        for (int a = 0; a < 3; ++a) {
          const double sd = std_[static_cast<std::size_t>(a)];
          if (sd > 0.0) control_cost += gamma_ / (sd * sd) * get(u_[t], a) * get(e, a);
        }
        // The Omni model: accelerations clamped, velocities as sampled (the Constraint critic scores those).
        v.vx = std::clamp(cv.vx, v.vx - a_max_ * model_dt_, v.vx + a_max_ * model_dt_);
        v.vy = std::clamp(cv.vy, v.vy - a_max_ * model_dt_, v.vy + a_max_ * model_dt_);
        v.wz = std::clamp(cv.wz, v.wz - az_max_ * model_dt_, v.wz + az_max_ * model_dt_);
        constraint += std::max(0.0, std::abs(v.wz) - w_max_) * model_dt_;
        // The tracker's speed, reached from the present one within the
        // drive's acceleration: the sample decides the direction of travel.
        const double target = speed_at[t];
        const double sp = std::hypot(v.vx, v.vy);
        if (sp > 1e-9)
          v.vx *= target / sp, v.vy *= target / sp;
        else
          v.vx = target * std::cos(travel), v.vy = target * std::sin(travel);
        const Pose2 before = pose;
        pose = integrate(pose, {v.vx, v.vy, v.wz}, model_dt_);
        s_traj += std::hypot(pose.x_m - before.x_m, pose.y_m - before.y_m);
        traj[t] = pose;
      }
      // The furthest path point the trajectory reaches: the nearest to its end among those within its length.
      const std::size_t m = std::min<std::size_t>(
          path_.size() - 1, static_cast<std::size_t>(std::lower_bound(cumulative.begin(), cumulative.end(), s_traj) - cumulative.begin()));
      double best = 1e300;
      for (std::size_t i = 0; i <= m; ++i) {
        const double d = (path_[i].point - Vec2{traj.back().x_m, traj.back().y_m}).norm();
        if (d < best) best = d, furthest[k] = i;
      }
      furthest_all = std::max(furthest_all, furthest[k]);
      costs_[k] = control_cost + w_constraint_ * constraint;
      // PathAlign: every 4th point, to the path point at the same distance along, with orientations.
      double align = 0.0;
      int count = 0;
      double along = 0.0;
      std::size_t j = 0;
      Pose2 prev{c.measured.x_m, c.measured.y_m, c.measured.yaw_rad};
      for (std::size_t t = 0; t < T; ++t) {
        along += std::hypot(traj[t].x_m - prev.x_m, traj[t].y_m - prev.y_m);
        prev = traj[t];
        if (t % 4 != 3) continue;
        while (j + 1 < path_.size() && std::abs(cumulative[j + 1] - along) <= std::abs(cumulative[j] - along)) ++j;
        const double dx = traj[t].x_m - path_[j].point.x, dy = traj[t].y_m - path_[j].point.y;
        const double dyaw = angle_diff(traj[t].yaw_rad, path_[j].heading_rad);
        align += std::sqrt(dx * dx + dy * dy + dyaw * dyaw);
        ++count;
      }
      if (count > 0 && to_goal >= 0.5) costs_[k] += w_align_ * align / count;
      // Goal and GoalAngle near the segment's end: the mean over the trajectory.
      if (to_goal <= 1.4) {
        double g = 0.0, ga = 0.0;
        for (const Pose2& p : traj)
          g += std::hypot(p.x_m - goal.point.x, p.y_m - goal.point.y), ga += std::abs(angle_diff(p.yaw_rad, goal.heading_rad));
        costs_[k] += w_goal_ * g / static_cast<double>(T);
        if (to_goal <= 0.5) costs_[k] += w_goal_angle_ * ga / static_cast<double>(T);
      }
      ends_[k] = {traj.back().x_m, traj.back().y_m};
    }
    // PathFollow: the end toward the path point a little past the furthest reached.
    if (to_goal >= 1.4) {
      const PathPoint& target = path_[std::min(path_.size() - 1, furthest_all + 6)];
      for (std::size_t k = 0; k < B; ++k) costs_[k] += w_follow_ * (ends_[k] - target.point).norm();
    }
    // Softmax over the min-normalised costs.
    const double s_min = *std::min_element(costs_.begin(), costs_.end());
    double total = 0.0;
    for (double& s : costs_) s = std::exp(-(s - s_min) / temperature_), total += s;
    std::vector<Control> next(T);
    for (std::size_t t = 0; t < T; ++t) {
      Control sum;
      for (std::size_t k = 0; k < B; ++k) {
        const double w = costs_[k] / total;
        const Control& e = noise_[k * T + t];
        sum.vx += w * (u_[t].vx + e.vx), sum.vy += w * (u_[t].vy + e.vy), sum.wz += w * (u_[t].wz + e.wz);
      }
      next[t] = sum;
    }
    // Savitzky-Golay, the past from the controls sent, the end padded with the last.
    std::vector<Control> smooth(T);
    for (std::size_t t = 0; t < T; ++t) {
      Control acc;
      for (int q = -4; q <= 4; ++q) {
        const long idx = static_cast<long>(t) + q;
        const Control& x = idx < 0 ? (static_cast<long>(history_.size()) + idx >= 0
                                          ? history_[static_cast<std::size_t>(static_cast<long>(history_.size()) + idx)]
                                          : next.front())
                                   : next[static_cast<std::size_t>(std::min<long>(idx, static_cast<long>(T) - 1))];
        const double k = kSavGol[static_cast<std::size_t>(q + 4)];
        acc.vx += k * x.vx, acc.vy += k * x.vy, acc.wz += k * x.wz;
      }
      smooth[t] = t + 1 == T ? next[t] : acc;
    }
    // The robot's limits on the sequence: speed, yaw rate, then acceleration from what was sent.
    Control prev = last_;
    for (std::size_t t = 0; t < T; ++t) {
      Control& x = smooth[t];
      x.wz = std::clamp(x.wz, -w_max_, w_max_);
      const double h = t == 0 ? dt_ : model_dt_;
      x.vx = std::clamp(x.vx, prev.vx - a_max_ * h, prev.vx + a_max_ * h);
      x.vy = std::clamp(x.vy, prev.vy - a_max_ * h, prev.vy + a_max_ * h);
      x.wz = std::clamp(x.wz, prev.wz - az_max_ * h, prev.wz + az_max_ * h);
      prev = x;
    }
    u_ = smooth;
    last_ = u_.front();
    const double sp = std::hypot(last_.vx, last_.vy);
    const double first = std::min(speed_cap, now + a_max_ * dt_);
    if (sp > 1e-9)
      last_.vx *= first / sp, last_.vy *= first / sp;
    else
      last_.vx = first * std::cos(travel), last_.vy = first * std::sin(travel);
    history_.push_back(last_);
    if (history_.size() > 4) history_.erase(history_.begin());
    ControlOutput out = realise(c, {last_.vx, last_.vy, last_.wz});
    // The next step starts from what the wheels were set to do, as Nav2's
    // starts from the odometry's velocity.
    last_ = {out.twist.vx_mps, out.twist.vy_mps, out.twist.omega_radps};
    return out;
  }

 private:
  static double get(const Control& c, int a) noexcept { return a == 0 ? c.vx : (a == 1 ? c.vy : c.wz); }

  double dt_;
  int batch_, steps_;
  double model_dt_, temperature_, gamma_;
  std::array<double, 3> std_;
  double w_align_, w_follow_, w_goal_, w_goal_angle_, w_constraint_;
  double w_max_ = 0.0, a_max_ = 0.0, az_max_ = 0.0;
  std::mt19937_64 rng_;
  std::vector<Control> u_;
  std::vector<Control> noise_;
  std::vector<double> costs_;
  std::vector<Vec2> ends_;
  std::vector<double> speed_at;  // the speed at each rollout step
  std::vector<PathPoint> path_;
  std::vector<Control> history_;
  Control last_;
  double shift_ = 0.0;
};

std::unique_ptr<Controller> make(const ControllerSetup& s) { return std::make_unique<MppiOmni>(s); }

}  // namespace

const ControllerInfo& mppi_omni_controller() {
  static const ControllerInfo info{"mppi-omni",
                                   "MPPI, Nav2's omni model (baseline)",
                                   "sampling MPC over body twists with Nav2's path critics; knows no steering limits",
                                   {true},
                                   kGains,
                                   &make};
  return info;
}

}  // namespace rowpilot::tracker
