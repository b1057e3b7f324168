#include "rowpilot/pipeline/progress.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "rowpilot/core/atomic_file.hpp"
#include "rowpilot/core/error.hpp"

namespace rowpilot::pipeline {

namespace {

using nlohmann::json;

constexpr const char* kFormat = "rowpilot-progress";
constexpr int kVersion = 1;

}  // namespace

std::vector<std::size_t> FieldProgress::lanes_left() const {
  std::vector<std::size_t> left;
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    if (std::find(done.begin(), done.end(), i) == done.end()) left.push_back(i);
  }
  return left;
}

FieldProgress progress_of(const planner::Trajectory& plan, const std::string& source) {
  if (plan.lanes.empty()) {
    throw Error(ErrorKind::bad_input, source + ": the plan has no \"lanes\" list of its field (plan it again with rowpilot plan)");
  }
  FieldProgress p;
  p.vehicle = plan.vehicle;
  p.field = plan.field;
  p.lanes = plan.lanes;
  p.pose = plan.samples.front().pose();
  p.end = plan.samples.back().pose();
  return p;
}

std::string progress_to_json(const FieldProgress& p) {
  json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["vehicle"] = p.vehicle;
  j["field"] = p.field;
  j["lanes"] = p.lanes;
  j["done"] = p.done;
  j["current"] = p.current ? json(*p.current) : json(nullptr);
  j["current_m"] = p.current_m;
  j["pose"] = {p.pose.x_m, p.pose.y_m, p.pose.yaw_rad};
  j["end"] = {p.end.x_m, p.end.y_m, p.end.yaw_rad};
  j["stream_time_s"] = p.stream_time_s;
  j["finished"] = p.finished;
  return j.dump(1) + "\n";
}

FieldProgress progress_from_json(const std::string& text, const std::string& source) {
  const auto fail = [&](const std::string& what) { return Error(ErrorKind::bad_input, source + ": " + what); };
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw fail(std::string("not valid JSON (") + e.what() + ")");
  }
  if (!j.is_object() || j.value("format", "") != kFormat)
    throw fail("not a rowpilot progress file (\"format\" is not \"rowpilot-progress\")");
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != kVersion) {
    throw fail("unsupported progress version (this rowpilot reads version 1)");
  }
  const auto need = [&](const char* key, bool ok) {
    if (!j.contains(key) || !ok) throw fail(std::string("\"") + key + "\" is missing or of the wrong type");
  };
  FieldProgress p;
  need("vehicle", j.contains("vehicle") && j["vehicle"].is_string());
  need("field", j.contains("field") && j["field"].is_string());
  need("lanes", j.contains("lanes") && j["lanes"].is_array());
  need("done", j.contains("done") && j["done"].is_array());
  need("pose", j.contains("pose") && j["pose"].is_array() && j["pose"].size() == 3);
  need("end", j.contains("end") && j["end"].is_array() && j["end"].size() == 3);
  p.vehicle = j["vehicle"].get<std::string>();
  p.field = j["field"].get<std::string>();
  for (const json& id : j["lanes"]) {
    if (!id.is_string()) throw fail("\"lanes\" must hold lane ids (strings)");
    p.lanes.push_back(id.get<std::string>());
  }
  for (const json& d : j["done"]) {
    if (!d.is_number_unsigned() || d.get<std::size_t>() >= p.lanes.size()) {
      throw fail("\"done\" must hold indices into \"lanes\" (0 to " + std::to_string(p.lanes.size()) + " - 1)");
    }
    const std::size_t lane = d.get<std::size_t>();
    if (std::find(p.done.begin(), p.done.end(), lane) != p.done.end()) throw fail("\"done\" lists lane " + std::to_string(lane) + " twice");
    p.done.push_back(lane);
  }
  if (j.contains("current") && !j["current"].is_null()) {
    if (!j["current"].is_number_unsigned() || j["current"].get<std::size_t>() >= p.lanes.size())
      throw fail("\"current\" must be null or an index into \"lanes\"");
    p.current = j["current"].get<std::size_t>();
  }
  const auto pose_at = [&](const char* key) {
    double v[3];
    for (std::size_t k = 0; k < 3; ++k) {
      if (!j[key][k].is_number() || !std::isfinite(j[key][k].get<double>()))
        throw fail(std::string("\"") + key + "\" must be three finite numbers (x_m, y_m, yaw_rad)");
      v[k] = j[key][k].get<double>();
    }
    return Pose2{v[0], v[1], v[2]};
  };
  p.pose = pose_at("pose");
  p.end = pose_at("end");
  p.current_m = j.value("current_m", 0.0);
  p.stream_time_s = j.value("stream_time_s", 0.0);
  p.finished = j.value("finished", false);
  return p;
}

FieldProgress load_progress(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorKind::bad_input, path.string() + ": cannot open the progress file");
  std::ostringstream text;
  text << in.rdbuf();
  return progress_from_json(text.str(), path.string());
}

void write_progress(const std::filesystem::path& path, const FieldProgress& progress) {
  write_file_atomically(path, progress_to_json(progress));
}

void check_progress_belongs(const FieldProgress& p, const std::string& vehicle, const std::string& field,
                            const std::vector<std::string>& lanes, const std::string& source) {
  const std::string of = source + ": the progress file is of ";
  if (p.vehicle != vehicle) throw Error(ErrorKind::bad_input, of + "vehicle '" + p.vehicle + "', not '" + vehicle + "'");
  if (p.field != field) throw Error(ErrorKind::bad_input, of + "field '" + p.field + "', not '" + field + "'");
  if (p.lanes != lanes) {
    std::string why = std::to_string(p.lanes.size()) + " lanes, the plan's field " + std::to_string(lanes.size());
    for (std::size_t i = 0; i < std::min(p.lanes.size(), lanes.size()); ++i) {
      if (p.lanes[i] != lanes[i]) {
        why = "lane " + std::to_string(i) + " '" + p.lanes[i] + "', the plan's '" + lanes[i] + "'";
        break;
      }
    }
    throw Error(ErrorKind::bad_input, of + "another layout of the field (" + why + "): plan with the same lane options");
  }
}

PlanJob rest_of_field(const PreparedField& field, const FieldProgress& progress, PlanJob job, const std::string& source) {
  std::vector<std::string> ids;
  for (const maps::Lane& lane : field.layout.lanes) ids.push_back(lane.id);
  check_progress_belongs(progress, field.vehicle.name, field.field.name, ids, source);
  const std::vector<std::size_t> left = progress.lanes_left();
  if (left.empty()) throw Error(ErrorKind::bad_input, source + ": every lane of the field is done; there is nothing left to plan");
  job.plan.lanes = left;
  if (!job.plan.start) job.plan.start = progress.pose;
  if (!job.plan.end) job.plan.end = progress.end;
  return job;
}

}  // namespace rowpilot::pipeline
