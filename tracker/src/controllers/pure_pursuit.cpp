// pure-pursuit (front-steer only): the classic law from the rear axle (the
// front axle when reversing) toward a point a lookahead ahead, on the robot
// driven as a front-only Ackermann vehicle. It cannot crab or pivot, and
// turns no tighter than front-only steering allows.

#include <cmath>
#include <memory>

#include "front_steer.hpp"
#include "rowpilot/core/angles.hpp"

namespace rowpilot::tracker {
namespace {

constexpr GainSpec kGains[] = {
    {"lookahead_s", 0.8, 0.01, 10.0, "lookahead distance max(min, v * this) (s)"},
    {"lookahead_min_m", 0.6, 0.01, 10.0, "the lookahead's minimum (m)"},
};

class PurePursuit final : public detail::FrontSteered {
 public:
  explicit PurePursuit(const ControllerSetup& s)
      : FrontSteered(s), lookahead_s_(s.gains["lookahead_s"]), lookahead_min_m_(s.gains["lookahead_min_m"]) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "pure-pursuit"; }

  [[nodiscard]] ControlOutput drive(const ControlContext& c) noexcept override {
    const double L = wheelbase_m();
    const double lookahead = std::max(lookahead_min_m_, c.speed_mps * lookahead_s_);
    const PathPoint goal = c.path.ahead(c.reference, lookahead);
    const double h = c.direction > 0 ? c.measured.yaw_rad : wrap_to_pi(c.measured.yaw_rad + kPi);
    const Vec2 axle{c.measured.x_m - 0.5 * L * std::cos(h), c.measured.y_m - 0.5 * L * std::sin(h)};
    const Vec2 to = goal.point - axle;
    const double alpha = angle_diff(direction_of(to.y, to.x), h);
    const double kappa = 2.0 * std::sin(alpha) / std::max(to.norm(), 1e-3);
    return steer(c, std::atan(L * kappa));
  }

 private:
  double lookahead_s_, lookahead_min_m_;
};

std::unique_ptr<Controller> make(const ControllerSetup& s) { return std::make_unique<PurePursuit>(s); }

}  // namespace

const ControllerInfo& pure_pursuit_controller() {
  static const ControllerInfo info{
      "pure-pursuit", "pure pursuit (front-steer only)", "classic pure pursuit from the rear axle; rear wheels straight", {false}, kGains,
      &make};
  return info;
}

}  // namespace rowpilot::tracker
