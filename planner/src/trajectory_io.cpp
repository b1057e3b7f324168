#include "rowpilot/planner/trajectory_io.hpp"

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot::planner {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "rowpilot-trajectory";
constexpr int kVersion = 1;
// Column order of "samples" rows and of the CSV.
constexpr const char* kColumns[] = {
    "t_s",       "s_m",  "x_m",  "y_m", "heading_rad", "curvature_1pm", "crab_rad", "speed_mps", "yaw_rate_radps",
    "direction", "mode", "kind", "lane"};
constexpr std::size_t kNumeric = 9;

std::optional<SegmentKind> parse_kind(std::string_view s) {
  if (s == "lane") return SegmentKind::lane;
  if (s == "transition") return SegmentKind::transition;
  if (s == "transit") return SegmentKind::transit;
  return std::nullopt;
}
std::optional<DrivingDirection> parse_direction(std::string_view s) {
  if (s == "forward") return DrivingDirection::forward;
  if (s == "reverse") return DrivingDirection::reverse;
  return std::nullopt;
}

double* numeric_field(TrajectorySample& s, std::size_t i) {
  double* const fields[kNumeric] = {&s.t_s,           &s.s_m,      &s.x_m,       &s.y_m,           &s.heading_rad,
                                    &s.curvature_1pm, &s.crab_rad, &s.speed_mps, &s.yaw_rate_radps};
  return fields[i];
}

}  // namespace

std::string trajectory_to_json(const Trajectory& t) {
  json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["vehicle"] = t.vehicle;
  if (t.origin_lat_deg && t.origin_lon_deg) j["origin_wgs84"] = {*t.origin_lat_deg, *t.origin_lon_deg};
  if (!t.field.empty()) j["field"] = t.field;
  if (!t.lanes.empty()) j["lanes"] = t.lanes;
  j["columns"] = kColumns;
  json rows = json::array();
  for (const TrajectorySample& s0 : t.samples) {
    TrajectorySample s = s0;
    json row = json::array();
    for (std::size_t i = 0; i < kNumeric; ++i) row.push_back(*numeric_field(s, i));
    row.push_back(to_string(s.direction));
    row.push_back(to_string(s.mode));
    row.push_back(to_string(s.kind));
    row.push_back(s.lane_id);
    rows.push_back(std::move(row));
  }
  j["samples"] = std::move(rows);
  if (!t.skipped_lanes.empty()) {
    json skipped = json::array();
    for (const SkippedLane& k : t.skipped_lanes) skipped.push_back({{"lane", k.lane}, {"reason", k.reason}});
    j["skipped_lanes"] = std::move(skipped);
  }
  return j.dump() + "\n";
}

Trajectory trajectory_from_json(const std::string& text, const std::string& source) {
  const auto fail = [&](const std::string& what) -> Error { return Error(ErrorKind::bad_input, source + ": " + what); };
  json j;
  try {
    // Depth is bounded: a trajectory nests three levels.
    int depth_limit_hit = 0;
    j = json::parse(text, [&](int depth, json::parse_event_t, json&) {
      if (depth > 8) ++depth_limit_hit;
      return depth <= 8;
    });
    if (depth_limit_hit != 0) throw fail("nested deeper than a trajectory file");
  } catch (const json::exception& e) {
    throw fail(std::string("not valid JSON (") + e.what() + ")");
  }
  if (!j.is_object() || j.value("format", "") != kFormat)
    throw fail("not a rowpilot trajectory (\"format\" is not \"" + std::string(kFormat) + "\")");
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != kVersion) {
    throw fail("unsupported trajectory version (this rowpilot reads version " + std::to_string(kVersion) + ")");
  }
  Trajectory t;
  try {
    t.vehicle = j.value("vehicle", "");
    if (j.contains("origin_wgs84")) {
      const json& o = j["origin_wgs84"];
      if (!o.is_array() || o.size() != 2 || !o[0].is_number() || !o[1].is_number()) throw fail("origin_wgs84 must be [lat, lon]");
      t.origin_lat_deg = o[0].get<double>();
      t.origin_lon_deg = o[1].get<double>();
    }
    if (j.contains("field")) {
      if (!j["field"].is_string()) throw fail("\"field\" must be a string");
      t.field = j["field"].get<std::string>();
    }
    if (j.contains("lanes")) {
      const json& lanes = j["lanes"];
      if (!lanes.is_array()) throw fail("\"lanes\" must be an array of lane ids");
      for (std::size_t k = 0; k < lanes.size(); ++k) {
        if (!lanes[k].is_string()) throw fail("lanes[" + std::to_string(k) + "] must be a string (a lane id)");
        t.lanes.push_back(lanes[k].get<std::string>());
      }
    }
    if (!j.contains("columns") || j["columns"] != json(kColumns)) throw fail("\"columns\" must be exactly those of version 1");
    if (!j.contains("samples") || !j["samples"].is_array()) throw fail("\"samples\" is missing or not an array");
    const json& rows = j["samples"];
    t.samples.reserve(rows.size());
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const json& row = rows[r];
      const std::string where = "sample " + std::to_string(r) + ": ";
      if (!row.is_array() || row.size() != std::size(kColumns))
        throw fail(where + "must be an array of " + std::to_string(std::size(kColumns)) + " values");
      TrajectorySample s;
      for (std::size_t i = 0; i < kNumeric; ++i) {
        if (!row[i].is_number()) throw fail(where + kColumns[i] + " is not a number");
        *numeric_field(s, i) = row[i].get<double>();
      }
      const auto text_at = [&](std::size_t i) -> std::string {
        if (!row[i].is_string()) throw fail(where + kColumns[i] + " is not a string");
        return row[i].get<std::string>();
      };
      const auto direction = parse_direction(text_at(9));
      const auto mode = parse_steering_mode(text_at(10));
      const auto kind = parse_kind(text_at(11));
      if (!direction) throw fail(where + "direction must be forward or reverse");
      if (!mode) throw fail(where + "mode '" + text_at(10) + "' is not a steering mode");
      if (!kind) throw fail(where + "kind must be lane, transition or transit");
      if (!row[12].is_number_integer()) throw fail(where + "lane is not an integer");
      s.direction = *direction;
      s.mode = *mode;
      s.kind = *kind;
      s.lane_id = row[12].get<int>();
      t.samples.push_back(s);
    }
    if (j.contains("skipped_lanes")) {
      const json& skipped = j["skipped_lanes"];
      if (!skipped.is_array()) throw fail("\"skipped_lanes\" must be an array");
      for (std::size_t k = 0; k < skipped.size(); ++k) {
        const json& e = skipped[k];
        if (!e.is_object() || !e.contains("lane") || !e["lane"].is_string() || !e.contains("reason") || !e["reason"].is_string()) {
          throw fail("skipped_lanes[" + std::to_string(k) + "] must be {\"lane\": string, \"reason\": string}");
        }
        t.skipped_lanes.push_back({e["lane"].get<std::string>(), e["reason"].get<std::string>()});
      }
    }
    validate(t);
  } catch (const Error& e) {
    if (std::string_view(e.what()).starts_with(source)) throw;
    throw e.with_context(source);
  } catch (const json::exception& e) {
    throw fail(e.what());
  }
  return t;
}

Trajectory load_trajectory(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorKind::bad_input, path.string() + ": cannot open the trajectory file");
  std::ostringstream text;
  text << in.rdbuf();
  return trajectory_from_json(text.str(), path.string());
}

std::string trajectory_to_csv(const Trajectory& t) {
  std::string out;
  for (std::size_t i = 0; i < std::size(kColumns); ++i) out += std::string(i ? "," : "") + kColumns[i];
  out += "\n";
  for (const TrajectorySample& s0 : t.samples) {
    TrajectorySample s = s0;
    for (std::size_t i = 0; i < kNumeric; ++i) out += fixed(*numeric_field(s, i), i == 0 ? 3 : 6) + ",";
    out += std::string(to_string(s.direction)) + "," + std::string(to_string(s.mode)) + "," + std::string(to_string(s.kind)) + "," +
           std::to_string(s.lane_id) + "\n";
  }
  return out;
}

}  // namespace rowpilot::planner
