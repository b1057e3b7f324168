// pure-pursuit-4ws: a 4WS geometric baseline. Each axle is steered to the
// path on its own, as 4WS pure pursuit does. The front and rear axle
// centres each have their own trace in the plan (the body path offset by
// half the wheelbase along the planned heading); each axle moves along its
// trace's tangent where it is nearest (the curvature as feedforward), turned
// toward its trace by the angle at which it sees a point a lookahead further
// along it (pure pursuit's geometry: an offset e is removed over about the
// lookahead distance). The body twist is the rigid motion that moves both
// axle centres that way at the planned speed: an offset is removed by
// crabbing (both axles turn the same way), a heading error by turning.

#include <cmath>
#include <memory>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/tracker/controller.hpp"

namespace rowpilot::tracker {
namespace {

constexpr GainSpec kGains[] = {
    {"lookahead_s", 2.0, 0.01, 10.0, "lookahead distance max(min, v * this) (s)"},
    {"lookahead_min_m", 1.0, 0.01, 10.0, "the lookahead's minimum (m)"},
};

class PurePursuit4ws final : public Controller {
 public:
  explicit PurePursuit4ws(const ControllerSetup& s)
      : Controller(s), lookahead_s_(s.gains["lookahead_s"]), lookahead_min_m_(s.gains["lookahead_min_m"]) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "pure-pursuit-4ws"; }

  [[nodiscard]] ControlOutput drive(const ControlContext& c) noexcept override {
    const double half = 0.5 * profile().geometry.wheelbase_m;
    const double lookahead = std::max(lookahead_min_m_, c.speed_mps * lookahead_s_);
    const double yaw = c.measured.yaw_rad;
    const Vec2 body_x{std::cos(yaw), std::sin(yaw)};
    const Vec2 origin{c.measured.x_m, c.measured.y_m};
    // Where the plan has an axle centre at `ahead` metres past the robot's nearest point.
    const auto trace = [&](double side, double ahead) {
      const PathPoint q = ahead > 0.0 ? c.path.ahead(c.reference, ahead) : c.reference;
      return q.point + Vec2{std::cos(q.heading_rad), std::sin(q.heading_rad)} * (side * half);
    };
    constexpr double kStep = 0.05;
    // Each axle centre's wanted direction of motion, relative to the body axis.
    const auto aim = [&](double side) {
      const Vec2 axle = origin + body_x * (side * half);
      // Its nearest point on its trace, by one projection from the body's.
      const Vec2 n0 = trace(side, 0.0), n1 = trace(side, kStep);
      const Vec2 t = n1 - n0;
      const double along = t.norm() > 1e-9 ? std::clamp((axle - n0).dot(t) / t.dot(t), -10.0, 10.0) * kStep : 0.0;
      const double at = std::max(0.0, along);
      const Vec2 n = trace(side, at), tangent = trace(side, at + kStep) - n, goal = trace(side, at + lookahead);
      const Vec2 seen = goal - axle, chord = goal - n;
      const double direction =
          direction_of(tangent.y, tangent.x) + angle_diff(direction_of(seen.y, seen.x), direction_of(chord.y, chord.x));
      return angle_diff(direction, yaw);
    };
    const double beta_f = aim(1.0), beta_r = aim(-1.0);
    // Axle velocities a u_f and b u_r of one rigid motion share vx:
    // a cos(beta_f) = b cos(beta_r), so a = k cos(beta_r), b = k cos(beta_f);
    // k's sign makes the front axle move the way it aims.
    const double cf = std::cos(beta_f), cr = std::cos(beta_r);
    const double a = cr, b = cf;
    Twist2 tw{a * cf, 0.5 * (a * std::sin(beta_f) + b * std::sin(beta_r)), (a * std::sin(beta_f) - b * std::sin(beta_r)) / (2.0 * half)};
    if (cr < 0.0) tw = tw.scaled(-1.0);
    const double norm = std::hypot(tw.vx_mps, tw.vy_mps);
    return realise(c, norm > 1e-9 ? tw.scaled(c.speed_mps / norm) : Twist2{});
  }

 private:
  double lookahead_s_, lookahead_min_m_;
};

std::unique_ptr<Controller> make(const ControllerSetup& s) { return std::make_unique<PurePursuit4ws>(s); }

}  // namespace

const ControllerInfo& pure_pursuit_4ws_controller() {
  static const ControllerInfo info{"pure-pursuit-4ws",
                                   "4WS pure pursuit (baseline)",
                                   "front and rear axle centres each aimed at their place a lookahead ahead",
                                   {true},
                                   kGains,
                                   &make};
  return info;
}

}  // namespace rowpilot::tracker
