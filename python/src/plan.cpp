// rowpilot._rowpilot, fields and plans: Field.load, plan, smooth, Trajectory.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <string>

#include "module.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/maps/geometry.hpp"
#include "rowpilot/pipeline/field_plan.hpp"
#include "rowpilot/planner/route.hpp"
#include "rowpilot/planner/trajectory_io.hpp"

namespace py = pybind11;
using namespace rowpilot;

namespace {

py::list coordinates(const maps::Polyline& line) {
  py::list out;
  for (const auto& p : line) out.append(py::make_tuple(p.x(), p.y()));
  return out;
}

py::list rings(const maps::Polygon& polygon) {
  py::list out;
  maps::Polyline outer(polygon.outer().begin(), polygon.outer().end());
  out.append(coordinates(outer));
  for (const auto& inner : polygon.inners()) out.append(coordinates(maps::Polyline(inner.begin(), inner.end())));
  return out;
}

py::dict feature(const std::string& kind, const std::string& id, py::dict geometry) {
  py::dict props;
  props["kind"] = kind;
  props["id"] = id;
  py::dict f;
  f["type"] = "Feature";
  f["properties"] = props;
  f["geometry"] = geometry;
  return f;
}

py::dict line_geometry(const maps::Polyline& line) {
  py::dict g;
  g["type"] = "LineString";
  g["coordinates"] = coordinates(line);
  return g;
}

// The field as a GeoJSON FeatureCollection in its local frame (metres east,
// north): boundary, rows, lanes, headland (__geo_interface__).
py::dict geo_interface(const pipeline::PreparedField& f) {
  py::list features;
  py::dict boundary;
  boundary["type"] = "Polygon";
  boundary["coordinates"] = rings(f.field.boundary);
  features.append(feature("boundary", f.field.name, boundary));
  for (const maps::Row& r : f.field.rows) features.append(feature("row", r.id, line_geometry(r.line)));
  for (const maps::Lane& l : f.layout.lanes) features.append(feature("lane", l.id, line_geometry(l.centre)));
  py::list headland;
  for (const maps::Polygon& p : f.layout.headland) headland.append(rings(p));
  py::dict mp;
  mp["type"] = "MultiPolygon";
  mp["coordinates"] = headland;
  features.append(feature("headland", "headland", mp));
  py::dict out;
  out["type"] = "FeatureCollection";
  out["features"] = features;
  return out;
}

planner::PlanOptions plan_options(const py::kwargs& kw) {
  planner::PlanOptions o;
  for (const auto& [key_handle, value] : kw) {
    const std::string key = py::str(key_handle);
    if (key == "pattern") {
      const auto p = planner::parse_pattern(value.cast<std::string>());
      if (!p) throw Error(ErrorKind::bad_input, "pattern: '" + value.cast<std::string>() + "' is not snake, skip:K or optimal");
      o.pattern = *p;
    } else if (key == "headland_mode") {
      const auto m = planner::parse_headland_mode(value.cast<std::string>());
      if (!m) throw Error(ErrorKind::bad_input, "headland_mode: '" + value.cast<std::string>() + "' is not auto, uturn, crab or pivot");
      o.transition.mode = *m;
    } else if (key == "reverse") {
      const auto r = parse_reverse_use(value.cast<std::string>());
      if (!r) throw Error(ErrorKind::bad_input, "reverse: '" + value.cast<std::string>() + "' is not anywhere, transitions or never");
      DrivingPolicy d = o.driving.value_or(DrivingPolicy{});
      d.reverse = *r;
      o.driving = d;
    } else if (key == "max_reverse_m") {
      // Alone it means reversing in transitions only, as --max-reverse-m does.
      DrivingPolicy d = o.driving.value_or(DrivingPolicy{ReverseUse::transitions, 3.0});
      d.max_reverse_m = value.cast<double>();
      o.driving = d;
    } else if (key == "seed") {
      o.seed = value.cast<std::uint64_t>();
    } else if (key == "lane_speed_mps") {
      o.lane_speed_mps = value.cast<double>();
    } else if (key == "transition_speed_mps") {
      o.limits.transition_speed_mps = value.cast<double>();
    } else if (key == "ompl_budget") {
      o.transition.ompl_collision_checks = value.cast<std::size_t>();
    } else if (key == "transit_budget") {
      o.transit_collision_checks = value.cast<std::size_t>();
    } else if (key == "allow_partial") {
      o.allow_partial = value.cast<bool>();
    } else if (key != "smooth") {
      throw Error(ErrorKind::bad_input, "plan: unknown option '" + key + "'");
    }
  }
  return o;
}

}  // namespace

void bind_plans(py::module_& m) {
  py::class_<pipeline::PreparedField>(m, "Field", "A field and its layout for one vehicle (docs/formats.md)")
      .def_static(
          "load",
          [](const std::filesystem::path& path, const VehicleProfile& vehicle) {
            py::gil_scoped_release release;
            return pipeline::prepare_field(path, vehicle);
          },
          py::arg("path"), py::arg("vehicle"), "Loads a field file (every format the CLI reads) and derives its lanes and headland for the vehicle")
      .def_property_readonly("name", [](const pipeline::PreparedField& f) { return f.field.name; })
      .def_property_readonly("lane_ids", [](const pipeline::PreparedField& f) {
        std::vector<std::string> ids;
        for (const maps::Lane& l : f.layout.lanes) ids.push_back(l.id);
        return ids;
      })
      .def_property_readonly("row_ids", [](const pipeline::PreparedField& f) {
        std::vector<std::string> ids;
        for (const maps::Row& r : f.field.rows) ids.push_back(r.id);
        return ids;
      })
      .def_property_readonly("__geo_interface__", &geo_interface);

  py::class_<planner::Trajectory>(m, "Trajectory", "A planned trajectory (docs/formats.md, \"Trajectory\")")
      .def_static("from_json", [](const std::string& text, const std::string& source) { return planner::trajectory_from_json(text, source); },
                  py::arg("text"), py::arg("source") = "<string>")
      .def_static("load", [](const std::filesystem::path& path) { return planner::load_trajectory(path); }, py::arg("path"))
      .def("to_json", [](const planner::Trajectory& t) { return planner::trajectory_to_json(t); })
      .def_property_readonly("duration_s", &planner::Trajectory::duration_s)
      .def_property_readonly("length_m", &planner::Trajectory::length_m)
      .def("__len__", [](const planner::Trajectory& t) { return t.samples.size(); });

  m.def(
      "_plan",
      [](const pipeline::PreparedField& field, const py::kwargs& kw) {
        pipeline::PlanJob job;
        job.plan = plan_options(kw);
        if (kw.contains("smooth") && !kw["smooth"].cast<bool>()) job.smooth.reset();
        py::gil_scoped_release release;
        return pipeline::plan_field(field, job).plan.trajectory;
      },
      py::arg("field"));
}
