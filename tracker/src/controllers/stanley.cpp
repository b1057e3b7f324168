// stanley (front-steer only): the Stanley law at the front axle (the rear
// axle when reversing) on the robot driven as a front-only Ackermann
// vehicle: the path's heading there plus atan(k e / (v + 0.1)).

#include <cmath>
#include <memory>

#include "front_steer.hpp"
#include "rowpilot/core/angles.hpp"

namespace rowpilot::tracker {
namespace {

constexpr GainSpec kGains[] = {
    {"k_stanley", 0.25, 0.01, 100.0, "cross-track gain (1/s)"},
};

class Stanley final : public detail::FrontSteered {
 public:
  explicit Stanley(const ControllerSetup& s) : FrontSteered(s), k_(s.gains["k_stanley"]) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "stanley"; }

  [[nodiscard]] ControlOutput drive(const ControlContext& c) noexcept override {
    const double L = wheelbase_m();
    const double h = c.direction > 0 ? c.measured.yaw_rad : wrap_to_pi(c.measured.yaw_rad + kPi);
    const Vec2 front{c.measured.x_m + 0.5 * L * std::cos(h), c.measured.y_m + 0.5 * L * std::sin(h)};
    const PathPoint at_front = c.path.nearest(c.segment, front, c.reference.sample);
    return steer(c, angle_diff(at_front.travel_rad, h) - std::atan2(k_ * at_front.cross_track_m, c.speed_mps + 0.1));
  }

 private:
  double k_;
};

std::unique_ptr<Controller> make(const ControllerSetup& s) { return std::make_unique<Stanley>(s); }

}  // namespace

const ControllerInfo& stanley_controller() {
  static const ControllerInfo info{
      "stanley", "Stanley (front-steer only)", "the Stanley law at the front axle; rear wheels straight", {false}, kGains, &make};
  return info;
}

}  // namespace rowpilot::tracker
