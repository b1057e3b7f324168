// rowpilot._rowpilot: the compiled half of the Python package (docs/python.md).
// Vectorised calls take and return numpy arrays and release the GIL while
// they run; rowpilot::Error becomes BadInput, Infeasible or LinkError (exit
// codes 2, 3, 4) with the same message.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cmath>
#include <string>
#include <string_view>

#include "module.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/named.hpp"
#include "rowpilot/inputs/pose_input.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/planner/transition.hpp"
#include "rowpilot/tracker/controller.hpp"
#include "rowpilot/tracker/obstacle_guard.hpp"
#include "rowpilot/vehicle_model/kinematics.hpp"
#include "rowpilot/vehicle_model/paper_eds.hpp"
#include "rowpilot/vehicle_model/profile.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"
#include "rowpilot/vehicle_model/steering_mode.hpp"

namespace py = pybind11;
using namespace rowpilot;

namespace {

using Doubles = py::array_t<double, py::array::c_style | py::array::forcecast>;

// An n x k array of doubles (anything numpy converts: lists, other dtypes),
// or BadInput naming `what`.
Doubles rows_of(const py::object& o, py::ssize_t k, const char* what) {
  const Doubles a = Doubles::ensure(o);
  if (!a || a.ndim() != 2 || a.shape(1) != k) {
    throw Error(ErrorKind::bad_input, std::string(what) + " must be an n x " + std::to_string(k) + " array");
  }
  return a;
}

// rowpilot.ik: n x 3 twists (vx, vy, omega) -> n x 4 angles, n x 4 speeds,
// n booleans (a setting within the limits), each row's wheels flipped
// nearest the previous row's angles (a trajectory's order).
py::tuple ik(const VehicleProfile& v, const py::object& twists_in) {
  const Doubles twists = rows_of(twists_in, 3, "twists");
  const py::ssize_t n = twists.shape(0);
  Doubles angles({n, py::ssize_t{4}}), speeds({n, py::ssize_t{4}});
  py::array_t<bool> ok(n);
  auto t = twists.unchecked<2>();
  auto a = angles.mutable_unchecked<2>();
  auto s = speeds.mutable_unchecked<2>();
  auto o = ok.mutable_unchecked<1>();
  {
    py::gil_scoped_release release;
    const InverseKinematics solver(v);
    WheelAngles current{};
    for (py::ssize_t i = 0; i < n; ++i) {
      const IkResult r = solver.solve({t(i, 0), t(i, 1), t(i, 2)}, current);
      for (py::ssize_t w = 0; w < 4; ++w) {
        a(i, w) = r.wheels[static_cast<std::size_t>(w)].angle_rad;
        s(i, w) = r.wheels[static_cast<std::size_t>(w)].speed_mps;
      }
      o(i) = r.ok();
      current = angles_of(r.wheels);
    }
  }
  return py::make_tuple(angles, speeds, ok);
}

// rowpilot.fk: n x 4 angles and speeds -> n x 3 least-squares twists and n rms residuals.
py::tuple fk(const VehicleProfile& v, const py::object& angles_in, const py::object& speeds_in) {
  const Doubles angles = rows_of(angles_in, 4, "angles"), speeds = rows_of(speeds_in, 4, "speeds");
  if (angles.shape(0) != speeds.shape(0)) throw Error(ErrorKind::bad_input, "angles and speeds must have as many rows");
  const py::ssize_t n = angles.shape(0);
  Doubles twists({n, py::ssize_t{3}}), residual(n);
  auto a = angles.unchecked<2>();
  auto s = speeds.unchecked<2>();
  auto t = twists.mutable_unchecked<2>();
  auto r = residual.mutable_unchecked<1>();
  {
    py::gil_scoped_release release;
    const ForwardKinematics solver(v.geometry);
    for (py::ssize_t i = 0; i < n; ++i) {
      WheelStates w{};
      for (py::ssize_t k = 0; k < 4; ++k) w[static_cast<std::size_t>(k)] = {a(i, k), s(i, k)};
      const FkResult f = solver.solve(w);
      t(i, 0) = f.twist.vx_mps, t(i, 1) = f.twist.vy_mps, t(i, 2) = f.twist.omega_radps;
      r(i) = f.residual_rms_mps;
    }
  }
  return py::make_tuple(twists, residual);
}

// rowpilot.paper_eds: the paper's eq. (1)-(4) for one command, or None where eq. (1) is undefined.
py::object paper(const VehicleProfile& v, const py::object& speed, const py::object& front, const py::object& rear) {
  const double speed_mps = value_of<double>(speed, "paper_eds: speed_mps"),
               delta_front_rad = value_of<double>(front, "paper_eds: delta_front_rad"),
               delta_rear_rad = value_of<double>(rear, "paper_eds: delta_rear_rad");
  if (!std::isfinite(speed_mps) || !std::isfinite(delta_front_rad) || !std::isfinite(delta_rear_rad)) {
    throw Error(ErrorKind::bad_input, "paper_eds: the speed and both angles must be finite");
  }
  const auto r = paper_eds(v.geometry, speed_mps, delta_front_rad, delta_rear_rad);
  if (!r) return py::none();
  py::dict d;
  py::list angles, speeds;
  for (const WheelState& w : r->wheels) angles.append(w.angle_rad), speeds.append(w.speed_mps);
  d["angles_rad"] = angles;
  d["speeds_mps"] = speeds;
  d["C1_m"] = r->C1_m;
  d["C2_m"] = r->C2_m;
  d["R1_m"] = r->R1_m;
  return d;
}

}  // namespace

PYBIND11_MODULE(_rowpilot, m) {
  m.doc() = "rowpilot: trajectory planning and tracking for 4WIS/4WID crop-row robots (the compiled module)";
  // The exceptions, one per exit code; rowpilot.Error is their base.
  static py::exception<Error> base(m, "Error");
  static py::exception<Error> bad_input(m, "BadInput", base.ptr());
  static py::exception<Error> infeasible(m, "Infeasible", base.ptr());
  static py::exception<Error> link(m, "LinkError", base.ptr());
  // The message as text even where a file name in it is not UTF-8 (those bytes become U+FFFD).
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      PyObject* type = e.kind() == ErrorKind::bad_input    ? bad_input.ptr()
                       : e.kind() == ErrorKind::infeasible ? infeasible.ptr()
                       : e.kind() == ErrorKind::link       ? link.ptr()
                                                           : base.ptr();
      const std::string_view what = e.what();
      PyObject* message = PyUnicode_DecodeUTF8(what.data(), static_cast<Py_ssize_t>(what.size()), "replace");
      PyErr_SetObject(type, message);
      Py_XDECREF(message);
    }
  });

  // The names each keyword takes, from the library's tables (core/named.hpp).
  const auto names = [](const auto& table) {
    py::list out;
    for (const auto& n : table) out.append(std::string(n.name));
    return out;
  };
  py::dict choices;
  choices["lanes"] = names(maps::kLanePlacements);
  choices["headland_mode"] = names(planner::kHeadlandModes);
  choices["transition_family"] = names(planner::kTransitionFamilies);
  choices["reverse"] = names(kReverseUses);
  choices["steering_mode"] = names(kSteeringModes);
  choices["pose_format"] = names(inputs::kPoseFormats);
  py::list controllers;
  for (const tracker::ControllerInfo* c : tracker::controllers()) controllers.append(std::string(c->name));
  choices["controller"] = controllers;
  m.attr("CHOICES") = choices;

  py::class_<VehicleProfile>(m, "Vehicle", "A vehicle profile (docs/vehicle-profile.md)")
      .def_static(
          "load", [](const py::object& path) { return load_vehicle_profile(path_of(path, "Vehicle.load: path")); }, py::arg("path"),
          "Loads and validates a vehicle profile YAML file; BadInput naming the file and field otherwise")
      .def_static(
          "from_yaml",
          [](const py::object& text, const py::object& source) {
            return parse_vehicle_profile(value_of<std::string>(text, "Vehicle.from_yaml: text"),
                                         value_of<std::string>(source, "Vehicle.from_yaml: source"));
          },
          py::arg("text"), py::arg("source") = "<string>",
          "A vehicle profile from YAML text; BadInput naming `source` and the field otherwise")
      .def_property_readonly("name", [](const VehicleProfile& v) { return v.name; })
      .def_property_readonly("wheelbase_m", [](const VehicleProfile& v) { return v.geometry.wheelbase_m; })
      .def_property_readonly("track_m", [](const VehicleProfile& v) { return v.geometry.track_m; })
      .def_property_readonly("wheel_radius_m", [](const VehicleProfile& v) { return v.geometry.wheel_radius_m; })
      .def_property_readonly("footprint_length_m", [](const VehicleProfile& v) { return v.geometry.footprint_length_m; })
      .def_property_readonly("footprint_width_m", [](const VehicleProfile& v) { return v.geometry.footprint_width_m; })
      .def_property_readonly("steer_angle_min_rad", [](const VehicleProfile& v) { return v.steering.angle_min_rad; })
      .def_property_readonly("steer_angle_max_rad", [](const VehicleProfile& v) { return v.steering.angle_max_rad; })
      .def_property_readonly("steer_rate_max_radps", [](const VehicleProfile& v) { return v.steering.rate_max_radps; })
      .def_property_readonly("obstacle_margin_m", [](const VehicleProfile& v) { return v.safety.obstacle_margin_m; })
      .def(
          "braking_distance_m",
          [](const VehicleProfile& v, double speed_mps) {
            return tracker::ObstacleGuard(v).braking_distance_m(speed_mps, v.drive.motor_time_constant_s);
          },
          py::arg("speed_mps"),
          "How far the tracker needs to stop from speed_mps, m: at 90 % of the drive's deceleration, after the motors' lag")
      .def("__repr__", [](const VehicleProfile& v) { return "<rowpilot.Vehicle '" + v.name + "'>"; });

  m.def("ik", &ik, py::arg("vehicle"), py::arg("twists"),
        "Exact inverse kinematics of n body twists (n x 3: vx m/s, vy m/s, omega rad/s): (angles n x 4 rad, speeds n x 4 m/s, ok n), "
        "wheels fl, fr, rl, rr");
  m.def("fk", &fk, py::arg("vehicle"), py::arg("angles"), py::arg("speeds"),
        "Least-squares forward kinematics of n wheel states (n x 4 angles rad, n x 4 speeds m/s): (twists n x 3, residual rms m/s n)");
  m.def("paper_eds", &paper, py::arg("vehicle"), py::arg("speed_mps"), py::arg("delta_front_rad"), py::arg("delta_rear_rad"),
        "The paper's eq. (1)-(4) for one command: wheel angles and speeds, C1, C2, R1; None where eq. (1) is undefined");
  bind_plans(m);
  bind_tracking(m);
  bind_link(m);
}
