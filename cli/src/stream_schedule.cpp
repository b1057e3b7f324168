#include "stream_schedule.hpp"

#include <cmath>

#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/link/wire_units.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/paper_eds.hpp"

namespace rowpilot::cli {
namespace {

link::TimedSetpoint timed(double t_s, SteeringMode mode, const WheelStates& wheels, const FirmwareUnits& units,
                          const std::string& where) {
  const auto s = link::to_wire_setpoint(mode, wheels, units, 0);
  if (!s) throw_infeasible(where + ": a wheel angle or speed does not fit the protocol's int16 fields");
  return {t_s, *s};
}

WheelAngles angles_of(const WheelStates& w) { return {w[0].angle_rad, w[1].angle_rad, w[2].angle_rad, w[3].angle_rad}; }

}  // namespace

std::vector<link::TimedSetpoint> paper_profile_schedule(PaperCase c, EdsModel model, double speed_mps, double rate_hz,
                                                        const VehicleProfile& vehicle) {
  if (!(std::isfinite(speed_mps) && std::abs(speed_mps) <= vehicle.drive.max_speed_mps)) {
    throw_bad_input("--speed must be finite and within drive.max_speed (" + fixed(vehicle.drive.max_speed_mps, 2) + " m/s)");
  }
  if (!(rate_hz > 0.0 && rate_hz <= 1000.0)) throw_bad_input("--rate must be in (0, 1000] Hz");
  const FirmwareUnits units(vehicle);
  const InverseKinematics ik(vehicle);
  std::vector<link::TimedSetpoint> out;
  WheelAngles current{};
  const auto n = static_cast<std::size_t>(std::floor(paper_bench_duration_s(c) * rate_hz + 1e-9));
  for (std::size_t k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) / rate_hz;
    const double delta = paper_bench_delta_front_rad(c, t);
    const std::string where = std::string(to_string(c)) + " at t = " + fixed(t, 2) + " s";
    WheelStates wheels{};
    if (model == EdsModel::paper) {
      // The paper's counter-phase: delta_rear = delta_front in its sign convention.
      const auto p = paper_eds(vehicle.geometry, speed_mps, delta, delta);
      if (!p) throw_infeasible(where + ": the paper's eq. (1) is undefined");
      wheels = p->wheels;
    } else {
      const auto twist = to_twist(CounterPhase{speed_mps, delta}, vehicle.geometry);
      const IkResult r = twist ? ik.solve(*twist, current) : IkResult{IkStatus::non_finite_input};
      if (!r.ok()) throw_infeasible(where + ": " + describe_failure(r, vehicle.steering));
      if (r.speed_scale < 1.0) throw_infeasible(where + ": a wheel would exceed drive.max_speed");
      wheels = r.wheels;
    }
    current = angles_of(wheels);
    out.push_back(timed(t, SteeringMode::counter_phase, wheels, units, where));
  }
  return out;
}

std::vector<link::TimedSetpoint> trajectory_schedule(const Trajectory& trajectory, const VehicleProfile& vehicle,
                                                     const std::string& source) {
  validate(trajectory);
  const FirmwareUnits units(vehicle);
  const InverseKinematics ik(vehicle);
  std::vector<link::TimedSetpoint> out;
  out.reserve(trajectory.samples.size());
  WheelAngles current{};
  const double t0 = trajectory.samples.front().t_s;
  for (std::size_t i = 0; i < trajectory.samples.size(); ++i) {
    const TrajectorySample& s = trajectory.samples[i];
    const std::string where = source + ": sample " + std::to_string(i) + " (t = " + fixed(s.t_s, 2) + " s)";
    const IkResult r = ik.solve(s.body_twist(), current);
    if (!r.ok()) throw_infeasible(where + ": " + describe_failure(r, vehicle.steering));
    if (r.speed_scale < 1.0) {
      throw_infeasible(where + ": a wheel would exceed drive.max_speed (" + fixed(vehicle.drive.max_speed_mps, 2) + " m/s)");
    }
    current = angles_of(r.wheels);
    out.push_back(timed(s.t_s - t0, s.mode, r.wheels, units, where));
  }
  return out;
}

}  // namespace rowpilot::cli
