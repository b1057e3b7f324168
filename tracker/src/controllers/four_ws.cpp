// 4ws: rowpilot's decoupled law. Heading and lateral position are controlled
// separately, as in the decoupled front/rear steering laws for 4WS farm
// robots (Lenain et al., INRAE): the yaw rate is the speed times the path's
// curvature (feedforward) minus k_h times the heading error; the direction
// of travel is the path's, turned back toward it by atan(k_y * cross-track).
// A lateral error is therefore removed by crabbing, not by turning, and crab
// segments keep their heading.

#include <cmath>
#include <memory>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/tracker/controller.hpp"

namespace rowpilot::tracker {
namespace {

constexpr GainSpec kGains[] = {
    {"k_lateral_1pm", 0.5, 0.01, 100.0, "k_y: the travel direction turned by atan(k_y e_y) toward the path (1/m)"},
    {"k_heading_1pm", 0.5, 0.01, 100.0, "k_h: yaw rate per rad of heading error, per m/s (1/m)"},
};

class FourWs final : public Controller {
 public:
  explicit FourWs(const ControllerSetup& s) : Controller(s), k_lateral_(s.gains["k_lateral_1pm"]), k_heading_(s.gains["k_heading_1pm"]) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "4ws"; }

  [[nodiscard]] ControlOutput drive(const ControlContext& c) noexcept override {
    const PathPoint& ref = c.reference;
    const double v = c.speed_mps;
    const double e_heading = angle_diff(c.measured.yaw_rad, ref.heading_rad);
    const double travel = ref.travel_rad - std::atan(k_lateral_ * ref.cross_track_m);
    const double rel = travel - c.measured.yaw_rad;
    // In path terms (per metre, times the speed): the wheel angles then do
    // not depend on the speed, and creeping does not make them jitter.
    const double omega = v * (ref.curvature_1pm - k_heading_ * e_heading);
    return realise(c, {v * std::cos(rel), v * std::sin(rel), omega});
  }

 private:
  double k_lateral_, k_heading_;
};

std::unique_ptr<Controller> make(const ControllerSetup& s) { return std::make_unique<FourWs>(s); }

}  // namespace

const ControllerInfo& four_ws_controller() {
  static const ControllerInfo info{
      "4ws", "decoupled 4WS law (rowpilot)", "yaw rate from curvature and heading error, lateral error removed by crabbing", {true}, kGains,
      &make};
  return info;
}

}  // namespace rowpilot::tracker
