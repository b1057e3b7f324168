#pragma once
// The pieces of rowpilot._rowpilot, each binding its own part of the library,
// and what they share.

#include <pybind11/pybind11.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <type_traits>

#include <nlohmann/json.hpp>

#include "rowpilot/core/error.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/pipeline/field_plan.hpp"

// rowpilot.Field: a field and its layout for one vehicle (plan.cpp binds
// it; track(field=...) dodges on it).
struct PyField {
  rowpilot::pipeline::PreparedField prepared;
  rowpilot::maps::LaneOptions lanes;
};

void bind_plans(pybind11::module_& m);     // plan.cpp: Field, Trajectory, plan, smooth
void bind_tracking(pybind11::module_& m);  // track.cpp: track, bench
void bind_link(pybind11::module_& m);      // link.cpp: protocol, Emulator, emulate

// `value`, given for `what` (a keyword, a field), as a T; BadInput naming
// both otherwise ("plan: lane_speed_mps: a str is not what it takes").
// A Python type (py::dict, py::sequence) must be one: no conversion, as
// dict() would make of a list of pairs.
template <class T>
T value_of(const pybind11::handle& value, const std::string& what) {
  const auto wrong = [&] {
    return rowpilot::Error(rowpilot::ErrorKind::bad_input,
                           what + ": a " + pybind11::str(value.get_type().attr("__name__")).cast<std::string>() + " is not what it takes");
  };
  if constexpr (std::is_base_of_v<pybind11::object, T>) {
    if (!pybind11::isinstance<T>(value)) throw wrong();
    return pybind11::reinterpret_borrow<T>(value);
  } else {
    try {
      return value.cast<T>();
    } catch (const pybind11::cast_error&) {
      throw wrong();
    }
  }
}

// A whole number (a Python int, a numpy integer: anything with __index__,
// not a float) within [lo, hi], for `what`; BadInput otherwise.
inline long long integer_of(const pybind11::handle& value, const std::string& what, long long lo, long long hi) {
  if (!PyIndex_Check(value.ptr())) {
    throw rowpilot::Error(rowpilot::ErrorKind::bad_input,
                          what + " must be an integer, not a " + pybind11::str(value.get_type().attr("__name__")).cast<std::string>());
  }
  PyObject* raw = PyNumber_Index(value.ptr());
  if (raw == nullptr) throw pybind11::error_already_set();  // its __index__ raised: that exception
  const pybind11::object index = pybind11::reinterpret_steal<pybind11::object>(raw);
  int overflow = 0;
  const long long x = PyLong_AsLongLongAndOverflow(index.ptr(), &overflow);
  if (x == -1 && PyErr_Occurred() != nullptr) throw pybind11::error_already_set();
  if (overflow != 0 || x < lo || x > hi) {
    throw rowpilot::Error(rowpilot::ErrorKind::bad_input, what + " = " + pybind11::str(index).cast<std::string>() + " is outside " +
                                                              std::to_string(lo) + " .. " + std::to_string(hi));
  }
  return x;
}

// A path (str, bytes or os.PathLike) for `what`; BadInput otherwise.
inline std::filesystem::path path_of(const pybind11::handle& value, const std::string& what) {
  const pybind11::object fspath = pybind11::module_::import("os").attr("fspath");
  try {
    // bytes as they are; a str through the file system's encoding (surrogate escapes included).
    const pybind11::object p = pybind11::module_::import("os").attr("fsencode")(fspath(value));
    return std::filesystem::path(p.cast<std::string>());
  } catch (const pybind11::error_already_set&) {
    throw rowpilot::Error(rowpilot::ErrorKind::bad_input,
                          what + ": a " + pybind11::str(value.get_type().attr("__name__")).cast<std::string>() + " is not a path");
  }
}

// A number within [lo, hi] for `what`, or BadInput: "track: latency must be in [0, 2] s".
inline double number_in(const pybind11::handle& value, const std::string& what, double lo, double hi, const std::string& unit = "") {
  const double v = value_of<double>(value, what);
  if (!(v >= lo && v <= hi)) {
    const auto g = [](double x) {
      char b[32];
      std::snprintf(b, sizeof b, "%g", x);
      return std::string(b);
    };
    throw rowpilot::Error(rowpilot::ErrorKind::bad_input,
                          what + " must be in [" + g(lo) + ", " + g(hi) + "]" + (unit.empty() ? "" : " " + unit));
  }
  return v;
}

// A JSON value as the Python value json.loads makes of it.
inline pybind11::object json_value(const nlohmann::json& j) { return pybind11::module_::import("json").attr("loads")(j.dump()); }

// A flag: True or False (a numpy bool too), nothing else; BadInput otherwise.
inline bool flag_of(const pybind11::handle& value, const std::string& what) {
  if (value.ptr() == Py_True) return true;
  if (value.ptr() == Py_False) return false;
  if (pybind11::isinstance(value, pybind11::module_::import("numpy").attr("bool_"))) return value.cast<bool>();
  throw rowpilot::Error(rowpilot::ErrorKind::bad_input,
                        what + " must be True or False, not a " + pybind11::str(value.get_type().attr("__name__")).cast<std::string>());
}
