#include "rowpilot/tracker/setpoints.hpp"

#include <cmath>

#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/vehicle_model/paper_eds.hpp"

namespace rowpilot::tracker {

namespace {}  // namespace

WheelStates paper_bench_wheels(PaperCase c, EdsMapping mapping, double speed_mps, double t_s, const InverseKinematics& ik,
                               const VehicleProfile& vehicle, const WheelAngles& previous) {
  const double delta = paper_bench_delta_front_rad(c, t_s);
  const auto where = [&] { return std::string(to_string(c)) + " at t = " + fixed(t_s, 2) + " s"; };
  WheelStates wheels{};
  if (mapping == EdsMapping::paper) {
    // The paper's counter-phase: delta_rear = delta_front in its sign convention.
    const auto p = paper_eds(vehicle.geometry, speed_mps, delta, delta);
    if (!p) throw_infeasible(where() + ": the paper's eq. (1) is undefined");
    wheels = p->wheels;
  } else {
    const auto twist = to_twist(CounterPhase{speed_mps, delta}, vehicle.geometry);
    const IkResult r = twist ? ik.solve(*twist, previous) : IkResult{IkStatus::non_finite_input};
    if (!r.ok()) throw_infeasible(where() + ": " + describe_failure(r, vehicle.steering));
    if (r.speed_scale < 1.0) throw_infeasible(where() + ": a wheel would exceed drive.max_speed");
    wheels = r.wheels;
  }
  return wheels;
}

std::vector<TimedWheels> paper_profile_setpoints(PaperCase c, EdsMapping mapping, double speed_mps, double rate_hz,
                                                 const VehicleProfile& vehicle) {
  if (!(std::isfinite(speed_mps) && std::abs(speed_mps) <= vehicle.drive.max_speed_mps)) {
    throw_bad_input("the speed must be finite and within drive.max_speed (" + fixed(vehicle.drive.max_speed_mps, 2) + " m/s)");
  }
  if (!(rate_hz > 0.0 && rate_hz <= 1000.0)) throw_bad_input("the setpoint rate must be in (0, 1000] Hz");
  const InverseKinematics ik(vehicle);
  std::vector<TimedWheels> out;
  WheelAngles current{};
  const auto n = static_cast<std::size_t>(std::floor(paper_bench_duration_s(c) * rate_hz + 1e-9));
  for (std::size_t k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) / rate_hz;
    out.push_back({t, SteeringMode::counter_phase, paper_bench_wheels(c, mapping, speed_mps, t, ik, vehicle, current)});
    current = angles_of(out.back().wheels);
  }
  return out;
}

std::vector<TimedWheels> trajectory_setpoints(const planner::Trajectory& trajectory, const VehicleProfile& vehicle,
                                              const std::string& source) {
  validate(trajectory);
  const InverseKinematics ik(vehicle);
  std::vector<TimedWheels> out;
  out.reserve(trajectory.samples.size());
  WheelAngles current{};
  const double t0 = trajectory.samples.front().t_s;
  for (std::size_t i = 0; i < trajectory.samples.size(); ++i) {
    const planner::TrajectorySample& s = trajectory.samples[i];
    const auto where = [&] { return source + ": sample " + std::to_string(i) + " (t = " + fixed(s.t_s, 2) + " s)"; };
    const IkResult r = ik.solve(s.body_twist(), current);
    if (!r.ok()) throw_infeasible(where() + ": " + describe_failure(r, vehicle.steering));
    if (r.speed_scale < 1.0) {
      throw_infeasible(where() + ": a wheel would exceed drive.max_speed (" + fixed(vehicle.drive.max_speed_mps, 2) + " m/s)");
    }
    current = angles_of(r.wheels);
    out.push_back({s.t_s - t0, s.mode, r.wheels});
  }
  return out;
}

}  // namespace rowpilot::tracker
