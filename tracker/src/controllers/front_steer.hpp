#pragma once
// What the front-steered baselines (pure-pursuit, stanley) share: the robot
// driven as a front-only Ackermann vehicle, rear wheels straight.

#include <algorithm>

#include "rowpilot/tracker/controller.hpp"
#include "rowpilot/vehicle_model/capabilities.hpp"
#include "rowpilot/vehicle_model/steering_mode.hpp"

namespace rowpilot::tracker::detail {

class FrontSteered : public Controller {
 public:
  explicit FrontSteered(const ControllerSetup& s) : Controller(s), max_delta_rad_(capabilities(s.profile).max_delta_front_ackermann_rad) {}

  // Every segment starts with all four wheels straight.
  [[nodiscard]] WheelAngles start_setting(const PathReference&, std::size_t, const WheelAngles&) const override { return {}; }

 protected:
  // The twist of a front steering angle (clamped to what front-only steering reaches) at the context's speed.
  [[nodiscard]] ControlOutput steer(const ControlContext& c, double delta_rad) const noexcept {
    const double delta = std::clamp(delta_rad, -max_delta_rad_, max_delta_rad_);
    const Twist2 t = to_twist(FrontAckermann{c.direction * c.speed_mps, c.direction * delta}, profile().geometry).value_or(Twist2{});
    return realise(c, t, true);
  }
  [[nodiscard]] double wheelbase_m() const noexcept { return profile().geometry.wheelbase_m; }

 private:
  double max_delta_rad_;
};

}  // namespace rowpilot::tracker::detail
