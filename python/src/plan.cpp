// rowpilot._rowpilot, fields and plans: Field.load and its features, plan,
// smooth, Trajectory and the plan's report.

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>

#include "module.hpp"
#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/maps/geometry.hpp"
#include "rowpilot/maps/projection.hpp"
#include "rowpilot/pipeline/field_plan.hpp"
#include "rowpilot/pipeline/plan_report.hpp"
#include "rowpilot/pipeline/progress.hpp"
#include "rowpilot/planner/route.hpp"
#include "rowpilot/planner/trajectory_io.hpp"

namespace py = pybind11;
using namespace rowpilot;

namespace {

// A field prepared for one vehicle, and the lane options it was derived with
// (Field.for_vehicle derives it again for another).
// Points as GeoJSON positions: local metres (east, north), or WGS84
// longitude and latitude through the field's origin.
class Positions {
 public:
  Positions(const maps::Field& field, const std::string& frame) {
    if (frame == "wgs84") {
      if (!field.origin) {
        throw Error(ErrorKind::bad_input, "field '" + field.name + "': it came in local metres and has no WGS84 origin (frame='local')");
      }
      projection_.emplace(*field.origin);
    } else if (frame != "local") {
      throw Error(ErrorKind::bad_input, "frame: '" + frame + "' is not local or wgs84");
    }
  }
  [[nodiscard]] py::tuple operator()(const Vec2& p) const {
    if (!projection_) return py::make_tuple(p.x, p.y);
    const maps::GeoOrigin g = projection_->to_wgs84(p);
    return py::make_tuple(g.lon_deg, g.lat_deg);
  }
  [[nodiscard]] py::list line(const maps::Polyline& line) const {
    py::list out;
    for (const auto& p : line) out.append((*this)(Vec2{p.x(), p.y()}));
    return out;
  }
  [[nodiscard]] py::list rings(const maps::Polygon& polygon) const {
    py::list out;
    out.append(line(maps::Polyline(polygon.outer().begin(), polygon.outer().end())));
    for (const auto& inner : polygon.inners()) out.append(line(maps::Polyline(inner.begin(), inner.end())));
    return out;
  }

 private:
  std::optional<maps::LocalProjection> projection_;
};

py::dict geometry(const char* type, py::list coordinates) {
  py::dict g;
  g["type"] = type;
  g["coordinates"] = std::move(coordinates);
  return g;
}

py::dict feature(const std::string& kind, const std::string& id, py::dict geom, py::dict props = {}) {
  props["kind"] = kind;
  props["id"] = id;
  py::dict f;
  f["type"] = "Feature";
  f["properties"] = props;
  f["geometry"] = std::move(geom);
  return f;
}

py::list rows_of(const maps::Field& field, const Positions& at) {
  py::list out;
  for (const maps::Row& r : field.rows) {
    py::dict p;
    p["width_m"] = r.width_m;
    p["height_m"] = r.height_m;
    p["block"] = r.block;
    p["length_m"] = maps::length_m(r.line);
    out.append(feature("row", r.id, geometry("LineString", at.line(r.line)), p));
  }
  return out;
}

py::list lanes_of(const maps::FieldLayout& layout, const Positions& at) {
  py::list out;
  for (const maps::Lane& l : layout.lanes) {
    // map info's lane, its kind as lane_kind (the feature's kind is "lane").
    nlohmann::json j = pipeline::lane_json(l);
    j["lane_kind"] = j["kind"];
    j.erase("kind");
    j.erase("id");
    const py::dict p = json_value(j);
    out.append(feature("lane", l.id, geometry("LineString", at.line(l.centre)), p));
  }
  return out;
}

py::dict headland_of(const maps::FieldLayout& layout, const Positions& at) {
  py::list polygons;
  for (const maps::Polygon& p : layout.headland) polygons.append(at.rings(p));
  py::dict props;
  props["area_m2"] = boost::geometry::area(layout.headland);
  return feature("headland", "headland", geometry("MultiPolygon", polygons), props);
}

py::list obstacles_of(const maps::Field& field, const Positions& at) {
  py::list out;
  for (const maps::Obstacle& o : field.obstacles) {
    py::dict p;
    p["height_m"] = o.height_m;
    p["obstacle_kind"] = o.kind;
    p["row"] = o.row;
    out.append(feature("obstacle", o.id, geometry("Polygon", at.rings(o.shape)), p));
  }
  for (const maps::NoGoZone& z : field.no_go) out.append(feature("no_go", z.id, geometry("Polygon", at.rings(z.shape))));
  return out;
}

py::dict boundary_of(const maps::Field& field, const Positions& at) {
  py::dict p;
  p["derived"] = field.boundary_derived;
  p["area_m2"] = boost::geometry::area(field.boundary);
  return feature("boundary", field.name, geometry("Polygon", at.rings(field.boundary)), p);
}

// Every feature as one GeoJSON FeatureCollection (__geo_interface__).
py::dict collection(const PyField& f, const std::string& frame) {
  const Positions at(f.prepared.field, frame);
  py::list features;
  features.append(boundary_of(f.prepared.field, at));
  for (auto list : {rows_of(f.prepared.field, at), lanes_of(f.prepared.layout, at), obstacles_of(f.prepared.field, at)}) {
    for (auto item : list) features.append(item);
  }
  features.append(headland_of(f.prepared.layout, at));
  py::dict out;
  out["type"] = "FeatureCollection";
  out["features"] = features;
  return out;
}

// The keyword that sets a library option, by the option's key
// (Error::options), as `call` ("plan", "smooth", "Field.load") names it.
OptionSpelling keywords_of(std::string call) {
  return [call = std::move(call)](std::string_view key) {
    static const std::map<std::string_view, std::string_view> renamed = {
        {"max_lateral_accel_mps2", "lateral_accel_mps2"}, {"sample_spacing_m", "spacing_m"},
        {"ompl_collision_checks", "ompl_budget"},         {"ompl_retry_collision_checks", "ompl_retry_budget"},
        {"transit_collision_checks", "transit_budget"},   {"allow_partial", "allow_partial=True"},
    };
    const std::string_view member = option_member(key);
    const auto it = renamed.find(member);
    return call + ": " + std::string(it == renamed.end() ? member : it->second);
  };
}

// Runs `f` with the library's option keys in its errors named as `call`'s keywords.
template <class F>
auto naming_keywords(const std::string& call, F&& f) {
  try {
    return f();
  } catch (const Error& e) {
    throw e.respelled(keywords_of(call));
  }
}

std::shared_ptr<PyField> load_field(const py::object& path, const VehicleProfile& vehicle, const py::object& lanes, const py::object& grid,
                                    const py::object& role_attribute, const py::object& role_map) {
  auto out = std::make_shared<PyField>();
  const std::string placement_name = value_of<std::string>(lanes, "Field.load: lanes");
  out->lanes.placement = maps::lane_placement_named(placement_name, "Field.load: lanes");
  out->lanes.grid_resolution_m = value_of<double>(grid, "Field.load: grid_resolution_m");
  naming_keywords("Field.load", [&] { out->lanes.validate(); });
  maps::FieldLoadOptions load;
  load.role_attribute = value_of<std::string>(role_attribute, "Field.load: role_attribute");
  load.role_map = value_of<std::map<std::string, std::string>>(role_map, "Field.load: role_map");
  const std::filesystem::path file = path_of(path, "Field.load: path");
  py::gil_scoped_release release;
  out->prepared = pipeline::prepare_field(file, vehicle, out->lanes, load);
  return out;
}

// A number of collision checks (its range is PlanOptions::validate's).
std::size_t budget(const py::handle& value, const std::string& name) {
  return static_cast<std::size_t>(integer_of(value, name + " (collision checks)", 0, std::numeric_limits<long long>::max()));
}

Pose2 pose_of(const py::handle& value, const std::string& name) {
  const auto v = value_of<std::vector<double>>(value, name);
  if (v.size() != 3 || !std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) {
    throw Error(ErrorKind::bad_input, name + " must be (x_m, y_m, yaw_rad), finite, in the field frame");
  }
  return {v[0], v[1], wrap_to_pi(v[2])};
}

// The speeds and accelerations plan and smooth share, as MotionLimits (their
// ranges are the library's: MotionLimits::validate).
bool motion_option(const std::string& name, const std::string& key, const py::handle& value, planner::MotionLimits& limits,
                   double& lane_speed_mps) {
  if (name == "lane_speed_mps") {
    lane_speed_mps = value_of<double>(value, key);
  } else if (name == "transition_speed_mps") {
    limits.transition_speed_mps = value_of<double>(value, key);
  } else if (name == "transit_speed_mps") {
    // None: the mode limits, the lateral acceleration and the steering alone.
    limits.transit_speed_mps = value.is_none() ? std::nullopt : std::optional<double>(value_of<double>(value, key));
  } else if (name == "lateral_accel_mps2") {
    limits.max_lateral_accel_mps2 = value_of<double>(value, key);
  } else {
    return false;
  }
  return true;
}

struct PyPlanJob {
  pipeline::PlanJob job;
  py::object progress = py::none();
  std::optional<std::filesystem::path> resume;  // a progress file: plan the lanes it has not done
};

// plan()'s keyword arguments as `rowpilot plan`'s flags set them, checked
// the same way; the names are the flags' with '_' for '-' and the unit.
PyPlanJob plan_job(const VehicleProfile& vehicle, const py::kwargs& kw) {
  PyPlanJob out;
  planner::PlanOptions& o = out.job.plan;
  std::optional<std::string> reverse;
  std::optional<double> max_reverse_m;
  for (const auto& [key_handle, value] : kw) {
    const std::string name = py::str(key_handle), key = "plan: " + name;  // `key` names it in messages
    if (motion_option(name, key, value, o.limits, o.lane_speed_mps)) continue;
    if (name == "pattern") {
      o.pattern = planner::pattern_named(value_of<std::string>(value, key), key);
    } else if (name == "headland_mode") {
      o.transition.mode = planner::headland_mode_named(value_of<std::string>(value, key), key);
    } else if (name == "reverse") {
      if (!value.is_none()) reverse = value_of<std::string>(value, key);
    } else if (name == "max_reverse_m") {
      if (!value.is_none()) max_reverse_m = number_in(value, key, 0.0, 1000.0, "m");
    } else if (name == "seed") {
      o.seed = static_cast<std::uint64_t>(integer_of(value, key, 0, std::numeric_limits<long long>::max()));
    } else if (name == "spacing_m") {
      o.sample_spacing_m = value_of<double>(value, key);
    } else if (name == "ompl_budget") {
      o.transition.ompl_collision_checks = budget(value, key);
    } else if (name == "ompl_retry_budget") {
      o.ompl_retry_collision_checks = budget(value, key);
    } else if (name == "transit_budget") {
      o.transit_collision_checks = budget(value, key);
    } else if (name == "time_limit_s") {
      o.time_limit_s = value_of<double>(value, key);
    } else if (name == "allow_partial") {
      o.allow_partial = flag_of(value, key);
    } else if (name == "start") {
      if (!value.is_none()) o.start = pose_of(value, key);
    } else if (name == "end") {
      if (!value.is_none()) o.end = pose_of(value, key);
    } else if (name == "smooth") {
      if (!flag_of(value, key)) out.job.smooth.reset();
    } else if (name == "resume") {
      if (!value.is_none()) out.resume = path_of(value, key);
    } else if (name == "progress") {
      if (!value.is_none() && !PyCallable_Check(value.ptr()))
        throw Error(ErrorKind::bad_input, key + " must be callable(done, total) or None");
      out.progress = py::reinterpret_borrow<py::object>(value);
    } else {
      throw Error(ErrorKind::bad_input, "plan: unknown option '" + name + "'");
    }
  }
  // The reverse policy: the profile's, with reverse and max_reverse_m over it, as the CLI merges them.
  o.driving =
      with_reverse_options(vehicle.driving, reverse, max_reverse_m, {"plan: reverse", "plan: max_reverse_m", "reverse='transitions'"});
  naming_keywords("plan", [&] { o.validate(); });  // before any planning
  return out;
}

py::dict stats_dict(const planner::PathStats& s) {
  py::dict d;
  d["max_curvature_1pm"] = s.max_curvature_1pm;
  d["max_curvature_rate_1pm2"] = s.max_curvature_rate_1pm2;
  d["min_clearance_m"] = s.min_clearance_m;
  d["length_m"] = s.length_m;
  d["duration_s"] = s.duration_s;
  d["stops"] = s.stops;
  d["peak_steer_rate_radps"] = s.peak_steer_rate_radps;
  d["steer_rate_limit_radps"] = s.steer_rate_limit_radps;
  d["peak_steer_accel_radps2"] = s.peak_steer_accel_radps2;
  d["steer_accel_limit_radps2"] = s.steer_accel_limit_radps2;
  return d;
}

py::dict smoothing_dict(const planner::SmoothResult& r) {
  py::dict d;
  d["before"] = stats_dict(r.before);
  d["after"] = stats_dict(r.after);
  d["runs_smoothed"] = r.runs_smoothed;
  d["runs_needing_none"] = r.runs_needing_none;
  d["runs_refused"] = r.runs_refused;
  d["refused_because"] = r.refused_because;
  d["text"] = pipeline::smoothing_report(r, true);
  return d;
}

py::dict candidate_dict(const planner::Candidate& c) {
  py::dict d;
  d["family"] = std::string(to_string(c.family));
  d["variant"] = c.variant;
  d["time_s"] = c.time_s;
  d["length_m"] = c.length_m;
  d["depth_m"] = c.depth_m;
  d["stops"] = c.stops;
  d["feasible"] = c.feasible;
  d["why_not"] = c.why_not;
  d["breaks_reverse_policy"] = c.breaks_reverse_policy;
  // The steering modes its primitives drive in, in order, each once.
  py::list modes;
  std::set<std::string> seen;
  for (const planner::Primitive& p : c.maneuver.primitives) {
    const std::string m(to_string(p.mode()));
    if (seen.insert(m).second) modes.append(m);
  }
  d["modes"] = modes;
  return d;
}

// Timings' totals against their kinematic lower bounds.
py::dict totals_dict(const pipeline::TimingTotals& t) {
  py::dict d;
  d["count"] = t.count;
  d["planned_s"] = t.time_s;
  d["driven_s"] = t.driven_s;
  d["lower_bound_s"] = t.bound_s;
  d["ratio"] = t.ratio();
  d["worst_ratio"] = t.worst_ratio;
  return d;
}

// The plan's report: the CLI's texts and the same facts as values.
py::dict report_dict(const pipeline::PreparedField& field, const pipeline::FieldPlan& r, const planner::MotionLimits& limits,
                     double planning_s) {
  const planner::Plan& plan = r.plan;
  const planner::MotionModel model(field.vehicle, limits);
  const std::vector<pipeline::TransitionTiming> timings = pipeline::lane_transition_timings(plan, model);
  const std::vector<pipeline::TransitionTiming> transits = pipeline::transit_timings(plan, model);
  py::dict d;
  py::list transitions;
  for (std::size_t i = 0; i < plan.transitions.size(); ++i) {
    const planner::PlannedTransition& pt = plan.transitions[i];
    py::dict t;
    // As driven, against the kinematic lower bound (lane-to-lane transitions and direct transits).
    const std::vector<pipeline::TransitionTiming>& of = pt.transit ? transits : timings;
    const auto timing = std::find_if(of.begin(), of.end(), [&](const pipeline::TransitionTiming& x) { return x.index == i; });
    t["driven_s"] = timing != of.end() ? py::object(py::float_(timing->driven_s)) : py::object(py::none());
    t["lower_bound_s"] = timing != of.end() ? py::object(py::float_(timing->bound.time_s)) : py::object(py::none());
    t["from"] = pt.from;
    t["to"] = pt.to;
    t["into_corridor"] = pt.into_corridor;
    t["transit"] = pt.transit;
    t["retraces_lane"] = pt.retrace_lane.has_value();
    t["used_ompl"] = pt.plan.used_ompl;
    t["reason"] = pt.plan.reason;
    py::list candidates;
    for (const planner::Candidate& c : pt.plan.candidates) candidates.append(candidate_dict(c));
    t["candidates"] = candidates;
    t["chosen"] = pt.plan.chosen ? py::object(py::int_(*pt.plan.chosen)) : py::object(py::none());
    if (pt.plan.chosen) {
      const py::dict won = candidates[*pt.plan.chosen].cast<py::dict>();
      for (const char* k : {"family", "variant", "time_s", "length_m", "stops", "modes"}) t[k] = won[k];
    }
    transitions.append(t);
  }
  d["transitions"] = transitions;
  py::list route;
  for (const planner::LaneVisit& v : plan.route) route.append(field.layout.lanes[v.lane].id);
  d["route"] = route;
  d["lanes_planned"] = plan.route.size();
  d["lanes_total"] = field.layout.lanes.size();
  py::list skipped;
  for (const planner::SkippedLane& k : plan.trajectory.skipped_lanes) skipped.append(py::make_tuple(k.lane, k.reason));
  d["skipped"] = skipped;
  d["notes"] = plan.notes;
  d["duration_s"] = plan.trajectory.duration_s();
  d["length_m"] = plan.trajectory.length_m();
  const planner::ReverseStats back = planner::reverse_stats(plan.trajectory);
  py::dict rev;
  rev["lanes_m"] = back.lanes_m;
  rev["transitions_m"] = back.transitions_m;
  rev["longest_m"] = back.longest_m;
  rev["longest_from_s"] = back.longest_from_s;
  rev["allowed"] = describe(plan.driving);
  rev["policy"] = describe_with_origin(plan.driving);
  rev["cost_s_per_m"] = plan.driving.reverse_cost_s_per_m;
  d["reversing"] = rev;
  d["lane_transitions"] = totals_dict(pipeline::totals(timings));
  d["transits"] = totals_dict(pipeline::totals(transits));
  d["ompl_collision_checks"] = plan.ompl_collision_checks;
  d["planning_s"] = planning_s;
  d["smoothing"] = r.smoothing ? py::object(smoothing_dict(*r.smoothing)) : py::object(py::none());
  // What the final trajectory demands: the smoother's "after" when it ran (the same figures), else computed.
  d["path"] = stats_dict(r.smoothing ? r.smoothing->after : pipeline::path_stats(field, plan.trajectory, limits));
  d["explanation"] = pipeline::explain(plan);
  d["summary"] = (r.smoothing ? pipeline::smoothing_report(*r.smoothing, false) : std::string()) +
                 pipeline::summary(plan, field.layout, model, planning_s);
  return d;
}

// The trajectory's columns as numpy arrays (the Python layer makes them one structured array).
py::dict columns(const planner::Trajectory& t) {
  const auto n = static_cast<py::ssize_t>(t.samples.size());
  py::array_t<double> values({n, py::ssize_t{9}});
  py::array_t<std::int32_t> lane(n);
  py::list direction, mode, kind;
  auto v = values.mutable_unchecked<2>();
  auto l = lane.mutable_unchecked<1>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const planner::TrajectorySample& s = t.samples[static_cast<std::size_t>(i)];
    const double row[9] = {s.t_s, s.s_m, s.x_m, s.y_m, s.heading_rad, s.curvature_1pm, s.crab_rad, s.speed_mps, s.yaw_rate_radps};
    for (py::ssize_t k = 0; k < 9; ++k) v(i, k) = row[k];
    l(i) = s.lane_id;
  }
  // The strings, as codes into small tables (numpy builds the string columns from them).
  py::array_t<std::uint8_t> codes({n, py::ssize_t{3}});
  auto c = codes.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const planner::TrajectorySample& s = t.samples[static_cast<std::size_t>(i)];
    c(i, 0) = static_cast<std::uint8_t>(s.direction);
    c(i, 1) = static_cast<std::uint8_t>(s.mode);
    c(i, 2) = static_cast<std::uint8_t>(s.kind);
  }
  py::list directions, modes, kinds;
  for (auto d : {planner::DrivingDirection::forward, planner::DrivingDirection::reverse}) directions.append(std::string(to_string(d)));
  for (int m = 0; m <= static_cast<int>(SteeringMode::twist); ++m) modes.append(std::string(to_string(static_cast<SteeringMode>(m))));
  for (auto k : {planner::SegmentKind::lane, planner::SegmentKind::transition, planner::SegmentKind::transit})
    kinds.append(std::string(to_string(k)));
  py::dict out;
  out["values"] = values;
  out["lane"] = lane;
  out["codes"] = codes;
  out["tables"] = py::make_tuple(directions, modes, kinds);
  return out;
}

template <class F>
auto with_progress(const py::object& progress, F run) {
  // Called from this thread with the GIL released: the callback takes it
  // while it runs. It holds the callable by a bare pointer (the caller's
  // keyword arguments keep it alive), so that copying the hook needs no GIL;
  // an exception the callable raises ends the plan and reaches the caller.
  std::function<void(std::size_t, std::size_t)> hook;
  if (!progress.is_none()) {
    hook = [callable = progress.ptr()](std::size_t done, std::size_t total) {
      py::gil_scoped_acquire gil;
      py::handle{callable}(done, total);
    };
  }
  py::gil_scoped_release release;
  return run(hook);
}

}  // namespace

void bind_plans(py::module_& m) {
  py::class_<PyField, std::shared_ptr<PyField>>(m, "Field", py::dynamic_attr(), "A field and its layout for one vehicle (docs/formats.md)")
      .def_static("load", &load_field, py::arg("path"), py::arg("vehicle"), py::arg("lanes") = "auto", py::arg("grid_resolution_m") = 0.1,
                  py::arg("role_attribute") = "role", py::arg("role_map") = std::map<std::string, std::string>{},
                  "Loads a field file (every format the CLI reads) and derives its lanes and headland for the vehicle")
      .def(
          "for_vehicle",
          [](const PyField& f, const VehicleProfile& vehicle) {
            auto out = std::make_shared<PyField>();
            out->lanes = f.lanes;
            py::gil_scoped_release release;
            out->prepared = pipeline::prepare_field(f.prepared.field, vehicle, f.lanes);
            return out;
          },
          py::arg("vehicle"), "The same field with its lanes and headland derived for another vehicle")
      .def_property_readonly("name", [](const PyField& f) { return f.prepared.field.name; })
      .def_property_readonly("vehicle", [](const PyField& f) { return f.prepared.vehicle; })
      .def_property_readonly("origin",
                             [](const PyField& f) -> py::object {
                               if (!f.prepared.field.origin) return py::none();
                               const maps::GeoOrigin& g = *f.prepared.field.origin;
                               return py::make_tuple(g.lat_deg, g.lon_deg, g.alt_m);
                             })
      .def_property_readonly("notes",
                             [](const PyField& f) {
                               std::vector<std::string> out = f.prepared.field.notes;
                               out.insert(out.end(), f.prepared.layout.notes.begin(), f.prepared.layout.notes.end());
                               return out;
                             })
      .def_property_readonly("lane_ids",
                             [](const PyField& f) {
                               std::vector<std::string> ids;
                               for (const maps::Lane& l : f.prepared.layout.lanes) ids.push_back(l.id);
                               return ids;
                             })
      .def_property_readonly("row_ids",
                             [](const PyField& f) {
                               std::vector<std::string> ids;
                               for (const maps::Row& r : f.prepared.field.rows) ids.push_back(r.id);
                               return ids;
                             })
      .def("_rows",
           [](const PyField& f, const std::string& frame) { return rows_of(f.prepared.field, Positions(f.prepared.field, frame)); })
      .def("_lanes",
           [](const PyField& f, const std::string& frame) { return lanes_of(f.prepared.layout, Positions(f.prepared.field, frame)); })
      .def("_headland",
           [](const PyField& f, const std::string& frame) { return headland_of(f.prepared.layout, Positions(f.prepared.field, frame)); })
      .def("_obstacles",
           [](const PyField& f, const std::string& frame) { return obstacles_of(f.prepared.field, Positions(f.prepared.field, frame)); })
      .def("_boundary",
           [](const PyField& f, const std::string& frame) { return boundary_of(f.prepared.field, Positions(f.prepared.field, frame)); })
      .def("features", &collection, py::arg("frame") = "local",
           "Every feature as a GeoJSON FeatureCollection: frame 'local' (metres east, north) or 'wgs84' (longitude, latitude)")
      .def_property_readonly("__geo_interface__", [](const PyField& f) { return collection(f, "local"); })
      .def("__repr__", [](const PyField& f) {
        return "<rowpilot.Field '" + f.prepared.field.name + "': " + std::to_string(f.prepared.field.rows.size()) + " rows, " +
               std::to_string(f.prepared.layout.lanes.size()) + " lanes for '" + f.prepared.vehicle.name + "'>";
      });

  py::class_<planner::Trajectory>(m, "Trajectory", py::dynamic_attr(), "A planned trajectory (docs/formats.md, \"Trajectory\")")
      .def_static(
          "from_json", [](const std::string& text, const std::string& source) { return planner::trajectory_from_json(text, source); },
          py::arg("text"), py::arg("source") = "<string>")
      .def_static(
          "load", [](const std::filesystem::path& path) { return planner::load_trajectory(path); }, py::arg("path"))
      .def("to_json", [](const planner::Trajectory& t) { return planner::trajectory_to_json(t); })
      .def("to_csv", [](const planner::Trajectory& t) { return planner::trajectory_to_csv(t); })
      .def("_columns", &columns)
      .def_property_readonly("vehicle", [](const planner::Trajectory& t) { return t.vehicle; })
      .def_property_readonly("field", [](const planner::Trajectory& t) { return t.field; })
      .def_property_readonly("lane_ids", [](const planner::Trajectory& t) { return t.lanes; })
      .def_property_readonly("duration_s", &planner::Trajectory::duration_s)
      .def_property_readonly("length_m", &planner::Trajectory::length_m)
      .def_property_readonly("skipped_lanes",
                             [](const planner::Trajectory& t) {
                               py::list out;
                               for (const planner::SkippedLane& k : t.skipped_lanes) out.append(py::make_tuple(k.lane, k.reason));
                               return out;
                             })
      .def("__len__", [](const planner::Trajectory& t) { return t.samples.size(); })
      .def("__repr__", [](const planner::Trajectory& t) {
        return "<rowpilot.Trajectory: " + std::to_string(t.samples.size()) + " samples, " + std::to_string(t.length_m()) + " m, " +
               std::to_string(t.duration_s()) + " s>";
      });

  m.def(
      "_plan",
      [](const PyField& field, const py::kwargs& kw) {
        const auto t0 = std::chrono::steady_clock::now();
        PyPlanJob job = plan_job(field.prepared.vehicle, kw);
        if (job.resume) {
          job.job = pipeline::rest_of_field(field.prepared, pipeline::load_progress(*job.resume), std::move(job.job), job.resume->string());
        }
        const pipeline::FieldPlan r = with_progress(job.progress, [&](std::function<void(std::size_t, std::size_t)> hook) {
          job.job.plan.progress = std::move(hook);
          return naming_keywords("plan", [&] { return pipeline::plan_field(field.prepared, job.job); });
        });
        const double planning_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return py::make_tuple(r.plan.trajectory, report_dict(field.prepared, r, job.job.plan.limits, planning_s));
      },
      py::arg("field"));

  m.def(
      "_smooth",
      [](const PyField& field, const planner::Trajectory& planned, const py::kwargs& kw) {
        planner::MotionLimits limits;
        planner::SmootherOptions so;
        for (const auto& [key_handle, value] : kw) {
          const std::string name = py::str(key_handle);
          if (!motion_option(name, "smooth: " + name, value, limits, so.lane_speed_mps)) {
            throw Error(ErrorKind::bad_input, "smooth: unknown option '" + name + "'");
          }
        }
        if (planned.samples.size() < 2) throw Error(ErrorKind::bad_input, "smooth: the trajectory has fewer than 2 samples");
        planner::SmoothResult r;
        {
          py::gil_scoped_release release;
          r = naming_keywords("smooth", [&] { return pipeline::smooth(field.prepared, planned, limits, so); });
        }
        planner::Trajectory t = std::move(r.trajectory);
        r.trajectory = {};
        return py::make_tuple(t, smoothing_dict(r));
      },
      py::arg("field"), py::arg("trajectory"));
}
