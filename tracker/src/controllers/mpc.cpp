// mpc: rowpilot's model-predictive 4WS path follower (docs/tracker.md, "The
// MPC").
//
// State: the body pose in the plane. Inputs: the steering coordinates
// (beta, kappa) at N knots over the horizon: beta the direction of travel
// relative to the heading (crab), kappa the curvature of the body path, so
// that the body twist at speed v is (d v cos beta, d v sin beta, v kappa)
// (d = -1 reversing); between knots they are linear, and knot 0 is the
// twist the wheels hold now. The speed is not decided: the tracker's speed
// (the plan's, braking to the segment's end) is predicted along the plan.
// Model: the commands already sent and not yet acting (the known latency)
// are rolled out first; the body then moves with the twist it is commanded
// (the setpoints stay inside the actuator envelope, so the wheels follow
// them); each wheel's angle is the rigid-body one,
// atan((sin beta + kappa x_i) / (cos beta - kappa y_i)).
// Cost (least squares): the cross-track and heading errors of the predicted
// poses against the plan where the robot will be, the wheels' angle change
// between knots (steering effort), the inputs' distance from the plan's own
// (its crab and curvature: the feedforward), and hinges beyond 90 % of the
// steering's rate, acceleration and range (the worm gear's limits in the
// prediction). Solver: Ceres (Levenberg-Marquardt, dense QR) with a fixed
// number of iterations, warm-started from the last solution: the same
// inputs give the same command on any machine, and no wall-clock budget.
// The command sent now is the inputs' value one control period ahead,
// through the actuator envelope (its exact limits).

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <memory>
#include <optional>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/tracker/controller.hpp"

namespace rowpilot::tracker {
namespace {

constexpr int kKnots = 8;         // decision knots (knot 0, now, is fixed)
constexpr int kStepsPerKnot = 3;  // rollout steps between knots
constexpr int kSteps = kKnots * kStepsPerKnot;
constexpr int kParams = 2 * kKnots;  // (beta, kappa) per knot
constexpr int kResiduals = 2 * kSteps + 2 * kKnots + 4 * kKnots * 4;

constexpr GainSpec kGains[] = {
    {"horizon_s", 1.2, 0.3, 4.0, "prediction horizon (s); the knots are a horizon / 8 apart"},
    {"w_lateral", 1.0, 0.0, 100.0, "weight of the predicted cross-track error, per cm"},
    {"w_heading", 0.3, 0.0, 100.0, "weight of the predicted heading error, per 0.01 rad"},
    {"w_effort", 1.0, 0.0, 100.0, "weight of each wheel's steering between knots, per the rate limit's reach"},
    {"w_plan", 0.1, 0.0, 100.0, "weight of the inputs' distance from the plan's crab (per 0.1 rad) and curvature (per 0.2 1/m)"},
    {"iterations", 8.0, 1.0, 50.0, "Levenberg-Marquardt iterations per control step (a count, never a time)"},
    {"observer_s", 0.3, 0.0, 10.0, "the pose observer's time constant (s); 0: the measured pose as it comes"},
    {"slip_s", 0.0, 0.0, 100.0, "the slip estimate's time constant (s); 0: no slip estimate"},
};

// What one solve is about; the cost functor reads it.
struct Problem {
  double d = 1.0;                                                            // driving direction
  std::array<double, kSteps> v{};                                            // speed at each rollout step
  std::array<double, kSteps> ref_x{}, ref_y{}, ref_h{}, ref_nx{}, ref_ny{};  // the plan where the robot will be (local frame)
  std::array<double, kKnots + 1> plan_beta{}, plan_kappa{};                  // the plan's inputs at each knot
  double beta0 = 0.0, kappa0 = 0.0;                                          // knot 0: what the wheels hold now
  std::array<double, 4> angle0{}, rate0{};                                   // the wheels' angles and rates now
  double x0 = 0.0, y0 = 0.0, h0 = 0.0;                                       // where the robot is when the first command acts (local frame)
  double slip_vx = 0.0, slip_vy = 0.0, slip_w = 0.0;                         // the observer's slip velocity (body frame)
  double step_s = 0.05, knot_s = 0.15;
  std::array<double, 4> wx{}, wy{};  // wheel positions
  double w_lateral = 1.0, w_heading = 0.3, w_effort = 0.3, w_plan = 0.1;
  double rate_max = 1.0, accel_max = 1.0, angle_min = -1.0, angle_max = 1.0;
  bool rear_straight = false;  // a front-Ackermann segment
};

template <typename T>
T hinge(const T& x) {
  return x > T(0.0) ? x : T(0.0);
}

// A wheel's angle for (beta, kappa): the direction of its velocity as a
// line, kept continuous where the denominator would pass through zero
// (an ICR between the wheel and the body axis: far outside any range).
template <typename T>
T wheel_angle(const T& beta, const T& kappa, double x, double y) {
  const T num = ceres::sin(beta) + kappa * x;
  T den = ceres::cos(beta) - kappa * y;
  if (den < T(0.05) && den > T(-0.05)) den = den < T(0.0) ? T(-0.05) : T(0.05);
  return ceres::atan(num / den);
}

struct Cost {
  const Problem* p;
  template <typename T>
  bool operator()(const T* const u, T* r) const {
    const Problem& q = *p;
    const auto beta_at = [&](int j) { return j == 0 ? T(q.beta0) : u[2 * (j - 1)]; };
    const auto kappa_at = [&](int j) { return j == 0 ? T(q.kappa0) : u[2 * (j - 1) + 1]; };
    int n = 0;
    // The rollout: inputs linear between knots.
    T x(q.x0), y(q.y0), h(q.h0);
    for (int k = 0; k < kSteps; ++k) {
      const int j = k / kStepsPerKnot;
      const double f = (k % kStepsPerKnot + 0.5) / kStepsPerKnot;
      const T beta = beta_at(j) + (beta_at(j + 1) - beta_at(j)) * f;
      const T kappa = kappa_at(j) + (kappa_at(j + 1) - kappa_at(j)) * f;
      const double ds = q.v[static_cast<std::size_t>(k)] * q.step_s;
      const T mid = h + T(0.5 * ds) * kappa + T(0.5 * q.slip_w * q.step_s);
      const T ch = ceres::cos(mid), sh = ceres::sin(mid);
      x += T(q.d * ds) * ceres::cos(mid + beta) + (ch * q.slip_vx - sh * q.slip_vy) * q.step_s;
      y += T(q.d * ds) * ceres::sin(mid + beta) + (sh * q.slip_vx + ch * q.slip_vy) * q.step_s;
      h += T(ds) * kappa + T(q.slip_w * q.step_s);
      const auto i = static_cast<std::size_t>(k);
      r[n++] = T(q.w_lateral / 0.01) * ((x - q.ref_x[i]) * q.ref_nx[i] + (y - q.ref_y[i]) * q.ref_ny[i]);
      r[n++] = T(q.w_heading / 0.01) * (h - q.ref_h[i]);
    }
    // Feedforward: near the plan's own inputs.
    for (int j = 1; j <= kKnots; ++j) {
      const auto i = static_cast<std::size_t>(j);
      r[n++] = T(q.w_plan / 0.1) * (beta_at(j) - q.plan_beta[i]);
      r[n++] = T(q.w_plan / 0.2) * (kappa_at(j) - q.plan_kappa[i]);
    }
    // Per wheel and knot: effort, and the hinges of rate, acceleration and range.
    const double reach = q.rate_max * q.knot_s;
    for (std::size_t w = 0; w < 4; ++w) {
      T last = T(q.angle0[w]);
      T last_rate = T(q.rate0[w]);
      for (int j = 1; j <= kKnots; ++j) {
        const T a = wheel_angle(beta_at(j), kappa_at(j), q.wx[w], q.wy[w]);
        const T rate = (a - last) / T(q.knot_s);
        r[n++] = T(q.w_effort / reach) * (a - last);
        r[n++] = T(30.0 / q.rate_max) * hinge(ceres::abs(rate) - T(0.9 * q.rate_max));
        r[n++] = T(30.0 / (q.accel_max * q.knot_s)) * hinge(ceres::abs(rate - last_rate) - T(0.9 * q.accel_max * q.knot_s));
        const T out = hinge(a - T(q.angle_max - 0.02)) + hinge(T(q.angle_min + 0.02) - a);
        r[n++] = T(300.0) * out + (q.rear_straight && w >= 2 ? T(100.0) * a : T(0.0));
        last = a;
        last_rate = rate;
      }
    }
    return true;
  }
};

// The steering coordinates of a body twist (d: the driving direction).
std::pair<double, double> coordinates(const Twist2& t, double d) {
  const double speed = std::hypot(t.vx_mps, t.vy_mps);
  if (speed < 1e-6) return {0.0, 0.0};
  return {direction_of(d * t.vy_mps, d * t.vx_mps), t.omega_radps / speed};
}

class Mpc final : public Controller {
 public:
  explicit Mpc(const ControllerSetup& s)
      : Controller(s),
        dt_(s.dt_s),
        latency_s_(std::max(0.0, s.latency_s)),
        latency_steps_(static_cast<int>(std::ceil(latency_s_ / s.dt_s - 1e-9))),
        horizon_s_(s.gains["horizon_s"]),
        iterations_(static_cast<int>(std::lround(s.gains["iterations"]))),
        observer_s_(s.gains["observer_s"]),
        slip_s_(s.gains["slip_s"]),
        fk_(s.profile.geometry) {
    p_.w_lateral = s.gains["w_lateral"];
    p_.w_heading = s.gains["w_heading"];
    p_.w_effort = s.gains["w_effort"];
    p_.w_plan = s.gains["w_plan"];
    p_.knot_s = horizon_s_ / kKnots;
    p_.step_s = p_.knot_s / kStepsPerKnot;
    p_.rate_max = s.profile.steering.rate_max_radps;
    p_.accel_max = s.profile.steering.accel_max_radps2;
    p_.angle_min = s.profile.steering.angle_min_rad;
    p_.angle_max = s.profile.steering.angle_max_rad;
    for (Wheel w : kWheels) {
      const Vec2 q = s.profile.geometry.wheel_position(w);
      p_.wx[index(w)] = q.x, p_.wy[index(w)] = q.y;
    }
    problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<Cost, kResiduals, kParams>(new Cost{&p_}), nullptr, u_.data());
    options_.linear_solver_type = ceres::DENSE_QR;
    options_.max_num_iterations = iterations_;
    options_.num_threads = 1;
    options_.logging_type = ceres::SILENT;
    options_.minimizer_progress_to_stdout = false;
    options_.function_tolerance = 1e-8;
    options_.gradient_tolerance = 1e-12;
    options_.parameter_tolerance = 1e-10;
  }
  [[nodiscard]] std::string_view name() const noexcept override { return "mpc"; }

  void begin_segment(const PathReference&, std::size_t) override {
    sent_.clear();
    holding_.reset();
    warm_ = false;
    estimate_ = {}, observed_ = false;  // the slip estimate is kept: the ground has not changed
  }

  // The observer: the pose predicted from wheel odometry (the twist of the
  // measured wheels, by forward kinematics) and the slip estimate, corrected
  // toward each measurement as an alpha-beta filter:
  // the pose by alpha of the innovation, the body-frame slip velocity by
  // beta of it per period (alpha = dt / observer_s, beta = alpha dt /
  // slip_s). It filters white pose noise and makes the prediction
  // offset-free against a steady slip (a side slope, the tyres' slip angles
  // in a turn).
  Pose2 observe(const Pose2& z, const WheelStates& wheels) {
    if (observer_s_ <= 0.0) return z;
    if (!observed_) {
      estimate_ = z, observed_ = true;
      return z;
    }
    // What the wheels do (wheel odometry: their measured angles and speeds).
    const Twist2 acting = fk_.solve(wheels).twist;
    estimate_ =
        integrate(estimate_, {acting.vx_mps + slip_.vx_mps, acting.vy_mps + slip_.vy_mps, acting.omega_radps + slip_.omega_radps}, dt_);
    const double alpha = std::min(1.0, dt_ / observer_s_), beta = slip_s_ > 0.0 ? alpha * std::min(1.0, dt_ / slip_s_) : 0.0;
    const double ex = z.x_m - estimate_.x_m, ey = z.y_m - estimate_.y_m, eh = angle_diff(z.yaw_rad, estimate_.yaw_rad);
    estimate_ = {estimate_.x_m + alpha * ex, estimate_.y_m + alpha * ey, wrap_to_pi(estimate_.yaw_rad + alpha * eh)};
    const double cy = std::cos(estimate_.yaw_rad), sy = std::sin(estimate_.yaw_rad);
    slip_.vx_mps += beta / dt_ * (cy * ex + sy * ey);
    slip_.vy_mps += beta / dt_ * (-sy * ex + cy * ey);
    slip_.omega_radps += beta / dt_ * eh;
    // A slip estimate is a few cm/s and a few deg/s; more is a jump in the poses, not slip.
    slip_ = {std::clamp(slip_.vx_mps, -0.2, 0.2), std::clamp(slip_.vy_mps, -0.2, 0.2), std::clamp(slip_.omega_radps, -0.3, 0.3)};
    return estimate_;
  }

  [[nodiscard]] ControlOutput drive(const ControlContext& context) noexcept override {
    ControlContext c = context;
    c.measured = observe(context.measured, context.wheels);
    if (observer_s_ > 0.0) {
      c.reference = c.path.nearest(c.segment, {c.measured.x_m, c.measured.y_m}, context.reference.sample);
    }
    const PathReference& path = c.path;
    const double d = c.direction;
    p_.d = d;
    p_.rear_straight = path.segments()[c.segment].mode == SteeringMode::front_ackermann;
    // The local frame: the measured pose at the origin, heading along x.
    const double cy = std::cos(c.measured.yaw_rad), sy = std::sin(c.measured.yaw_rad);
    const auto local = [&](Vec2 q) {
      const Vec2 r{q.x - c.measured.x_m, q.y - c.measured.y_m};
      return Vec2{cy * r.x + sy * r.y, -sy * r.x + cy * r.y};
    };
    // The commands in flight: rolled out before the first one of ours acts.
    // The oldest acts for what is left of the latency, each later one for a period.
    Pose2 start{0.0, 0.0, 0.0};
    double travelled = 0.0;
    for (std::size_t k = 0; k < sent_.size(); ++k) {
      const double span = k == 0 ? latency_s_ - dt_ * static_cast<double>(sent_.size() - 1) : dt_;
      start = integrate(start, sent_[k], span);
      travelled += std::hypot(sent_[k].vx_mps, sent_[k].vy_mps) * span;
    }
    p_.x0 = start.x_m, p_.y0 = start.y_m, p_.h0 = start.yaw_rad;
    p_.slip_vx = slip_.vx_mps, p_.slip_vy = slip_.vy_mps, p_.slip_w = slip_.omega_radps;
    // Knot 0: the twist the wheels hold now (the last one sent), or the plan's at rest.
    const Twist2 now = holding_.value_or(Twist2{});
    const auto [beta_now, kappa_now] = coordinates(now, d);
    const bool moving = std::hypot(now.vx_mps, now.vy_mps) > 1e-3;
    p_.beta0 = moving ? beta_now : c.reference.crab_rad;
    p_.kappa0 = moving ? kappa_now : c.reference.curvature_1pm;
    for (std::size_t w = 0; w < 4; ++w) p_.angle0[w] = c.envelope.last()[w].angle_rad, p_.rate0[w] = c.envelope.steer_rates_radps()[w];
    // The plan along the prediction, at the speed the tracker will drive.
    const double remaining0 = c.reference.remaining_m;
    const double decel = 0.9 * std::max(profile().drive.max_accel_mps2, profile().drive.brake_decel_mps2);
    double s = travelled;
    double h_prev = 0.0;
    for (int k = 0; k < kSteps; ++k) {
      const PathPoint here = path.ahead(c.reference, s);
      const double planned = here.speed_mps > 0.0 ? here.speed_mps : c.speed_mps;
      const double v = k == 0 ? c.speed_mps : std::max(0.05, std::min(planned, std::sqrt(2.0 * decel * std::max(0.0, remaining0 - s))));
      const auto i = static_cast<std::size_t>(k);
      p_.v[i] = std::min(v, std::max(c.speed_mps, 0.05) + profile().drive.max_accel_mps2 * p_.step_s * (k + 1));
      s += p_.v[i] * p_.step_s;  // where the robot will be after this step
      const PathPoint q = path.ahead(c.reference, s);
      const Vec2 at = local(q.point);
      p_.ref_x[i] = at.x, p_.ref_y[i] = at.y;
      // Headings unwrapped along the prediction, relative to the robot's.
      const double h =
          k == 0 ? angle_diff(q.heading_rad, c.measured.yaw_rad) : h_prev + angle_diff(q.heading_rad, h_prev + c.measured.yaw_rad);
      p_.ref_h[i] = h_prev = h;
      const double travel = angle_diff(q.travel_rad, c.measured.yaw_rad);
      p_.ref_nx[i] = -std::sin(travel), p_.ref_ny[i] = std::cos(travel);
    }
    for (int j = 0; j <= kKnots; ++j) {
      const PathPoint q = path.ahead(c.reference, travelled + j * p_.knot_s * std::max(c.speed_mps, 0.05));
      p_.plan_beta[static_cast<std::size_t>(j)] = q.crab_rad;
      p_.plan_kappa[static_cast<std::size_t>(j)] = q.curvature_1pm;
    }
    // Warm start: the last solution one control period on; or the plan.
    if (warm_) {
      std::array<double, kParams> next{};
      for (int j = 1; j <= kKnots; ++j) {
        const double t = (j - 1) + dt_ / p_.knot_s;  // in knots of the last solution, from its knot 1
        const int a = std::min(static_cast<int>(t), kKnots - 1), b = std::min(a + 1, kKnots - 1);
        const double f = std::min(1.0, t - a);
        for (int m = 0; m < 2; ++m)
          next[static_cast<std::size_t>(2 * (j - 1) + m)] =
              u_[static_cast<std::size_t>(2 * a + m)] * (1 - f) + u_[static_cast<std::size_t>(2 * b + m)] * f;
      }
      u_ = next;
    } else {
      for (int j = 1; j <= kKnots; ++j) {
        u_[static_cast<std::size_t>(2 * (j - 1))] = p_.plan_beta[static_cast<std::size_t>(j)];
        u_[static_cast<std::size_t>(2 * (j - 1) + 1)] = p_.plan_kappa[static_cast<std::size_t>(j)];
      }
    }
    ceres::Solver::Summary summary;
    ceres::Solve(options_, &problem_, &summary);
    warm_ = true;
    // The command now: the inputs one control period on from knot 0.
    const double f = std::min(1.0, dt_ / p_.knot_s);
    const double beta = p_.beta0 + (u_[0] - p_.beta0) * f;
    const double kappa = p_.kappa0 + (u_[1] - p_.kappa0) * f;
    const double v = c.speed_mps;
    const Twist2 wish{d * v * std::cos(beta), d * v * std::sin(beta), v * kappa};
    ControlOutput out = realise(c, wish, p_.rear_straight);
    holding_ = out.twist;
    sent_.push_back(out.twist);
    while (static_cast<int>(sent_.size()) > latency_steps_) sent_.pop_front();
    return out;
  }

 private:
  double dt_;
  double latency_s_;
  int latency_steps_;
  double horizon_s_;
  int iterations_;
  Problem p_;
  std::array<double, kParams> u_{};
  bool warm_ = false;
  std::deque<Twist2> sent_;        // the twists sent within the latency, oldest first
  std::optional<Twist2> holding_;  // the last twist sent (without latency too)
  double observer_s_, slip_s_;
  ForwardKinematics fk_;
  Pose2 estimate_{};
  Twist2 slip_{};
  bool observed_ = false;
  ceres::Problem problem_;
  ceres::Solver::Options options_;
};

std::unique_ptr<Controller> make(const ControllerSetup& s) { return std::make_unique<Mpc>(s); }

}  // namespace

const ControllerInfo& mpc_controller() {
  static const ControllerInfo info{"mpc",
                                   "model-predictive 4WS (rowpilot)",
                                   "receding horizon over crab and curvature with the steering's limits and the latency predicted through",
                                   {true},
                                   kGains,
                                   &make};
  return info;
}

}  // namespace rowpilot::tracker
