// rowpilot map: field maps (info, generate, render).

#include <algorithm>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "commands.hpp"
#include "field_input.hpp"
#include "output.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"

namespace rowpilot::cli {
namespace {

using namespace rowpilot::maps;

struct InfoOptions {
  std::string field_path;
  std::string vehicle_path;
  std::string format = "table";
  std::string placement = "auto";
  std::string out_path;
};

LanePlacement placement_of(const std::string& s) {
  if (s == "between") return LanePlacement::between;
  if (s == "straddle") return LanePlacement::straddle;
  return LanePlacement::automatic;
}

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int run_info(const InfoOptions& o) {
  const Field field = load_field(o.field_path);
  const Box box = bg::return_envelope<Box>(field.boundary);
  std::vector<double> row_lengths;
  for (const Row& r : field.rows) row_lengths.push_back(length_m(r.line));
  std::optional<FieldLayout> layout;
  if (!o.vehicle_path.empty()) {
    const VehicleProfile vehicle = load_vehicle_profile(o.vehicle_path);
    LaneOptions lo;
    lo.placement = placement_of(o.placement);
    layout = derive_layout(field, vehicle, lo);
  }

  nlohmann::json j;
  j["file"] = o.field_path;
  j["name"] = field.name;
  j["area_m2"] = bg::area(field.boundary);
  j["boundary_vertices"] = field.boundary.outer().size() - 1;
  j["boundary_holes"] = field.boundary.inners().size();
  j["boundary_derived"] = field.boundary_derived;
  j["bbox_m"] = {box.min_corner().x(), box.min_corner().y(), box.max_corner().x(), box.max_corner().y()};
  if (field.origin) j["origin"] = {{"lat", field.origin->lat_deg}, {"lon", field.origin->lon_deg}};
  j["rows"] = field.rows.size();
  j["row_length_m"] = {{"min", row_lengths.empty() ? 0.0 : *std::min_element(row_lengths.begin(), row_lengths.end())},
                       {"median", median_of(row_lengths)},
                       {"max", row_lengths.empty() ? 0.0 : *std::max_element(row_lengths.begin(), row_lengths.end())}};
  j["obstacles"] = field.obstacles.size();
  j["no_go_zones"] = field.no_go.size();
  j["entrances"] = field.entrances.size();
  j["notes"] = field.notes;
  if (layout) {
    j["median_row_spacing_m"] = layout->median_spacing_m;
    j["headland_area_m2"] = bg::area(layout->headland);
    nlohmann::json lanes = nlohmann::json::array();
    for (const Lane& l : layout->lanes) {
      lanes.push_back({{"id", l.id},
                       {"kind", to_string(l.kind)},
                       {"length_m", length_m(l.centre)},
                       {"corridor_half_width_m", l.corridor_half_width_m},
                       {"spacing_m", l.spacing_m},
                       {"left_row", l.left_row},
                       {"right_row", l.right_row},
                       {"headland_depth_start_m", l.headland_depth_start_m},
                       {"headland_depth_end_m", l.headland_depth_end_m}});
    }
    j["lanes"] = lanes;
  }
  if (o.format == "json") {
    emit(o.out_path, j.dump(2) + "\n");
    return 0;
  }

  std::string out = o.field_path + ": field '" + field.name + "'\n";
  out += "  area            " + fixed(bg::area(field.boundary) / 1e4, 4) + " ha, boundary of " +
         std::to_string(field.boundary.outer().size() - 1) + " vertices" +
         (field.boundary.inners().empty() ? "" : ", " + std::to_string(field.boundary.inners().size()) + " holes") +
         (field.boundary_derived ? " (derived)" : "") + "\n";
  out += "  extent          " + fixed(box.max_corner().x() - box.min_corner().x(), 1) + " m east x " +
         fixed(box.max_corner().y() - box.min_corner().y(), 1) + " m north";
  if (field.origin) out += ", origin " + fixed(field.origin->lat_deg, 7) + " N, " + fixed(field.origin->lon_deg, 7) + " E";
  out += "\n";
  out += "  rows            " + std::to_string(field.rows.size());
  if (!row_lengths.empty()) {
    out += ", length " + fixed(j["row_length_m"]["min"].get<double>(), 1) + " / " + fixed(median_of(row_lengths), 1) +
           " / " + fixed(j["row_length_m"]["max"].get<double>(), 1) + " m (min / median / max)";
  }
  out += "\n  obstacles       " + std::to_string(field.obstacles.size()) + ", no-go zones " + std::to_string(field.no_go.size()) +
         ", entrances " + std::to_string(field.entrances.size()) + "\n";
  if (layout) {
    std::size_t between = 0, edge = 0, straddle = 0;
    for (const Lane& l : layout->lanes) {
      (l.kind == LaneKind::between_rows ? between : l.kind == LaneKind::edge ? edge : straddle) += 1;
    }
    out += "  row spacing     " + fixed(layout->median_spacing_m, 2) + " m (median)\n";
    out += "  lanes           " + std::to_string(layout->lanes.size()) + " (" + std::to_string(between) + " between rows, " +
           std::to_string(edge) + " edge, " + std::to_string(straddle) + " straddling)\n";
    out += "  headland        " + fixed(bg::area(layout->headland), 0) + " m2\n";
    out += "\n  lane       kind      length_m  corridor_m  spacing_m  headland_start_m  headland_end_m\n";
    for (const Lane& l : layout->lanes) {
      out += "  " + l.id + pad(to_string(l.kind), 10) + pad(fixed(length_m(l.centre), 1), 10) +
             pad(fixed(l.corridor_half_width_m, 2), 12) + pad(fixed(l.spacing_m, 2), 11) +
             pad(fixed(l.headland_depth_start_m, 1), 18) + pad(fixed(l.headland_depth_end_m, 1), 16) + "\n";
    }
  } else {
    out += "  (give --vehicle to derive the lanes and the headland)\n";
  }
  for (const std::string& n : field.notes) out += "  note: " + n + "\n";
  emit(o.out_path, out);
  return 0;
}

}  // namespace

Run add_map_command(CLI::App& app) {
  CLI::App* map = app.add_subcommand("map", "Field maps: inspect, generate and draw fields");
  map->require_subcommand(1);

  auto info = std::make_shared<InfoOptions>();
  CLI::App* cmd = map->add_subcommand("info", "Area, rows, lanes with their lengths, headland depth at each end, bounding box");
  cmd->add_option("field", info->field_path, "Field file (GeoJSON, WKT, fiboa, ISO 11783 TASKDATA.XML)")->required();
  cmd->add_option("--vehicle", info->vehicle_path, "Vehicle profile: derive lanes and headland for it");
  cmd->add_option("--lanes", info->placement, "Lane placement")->check(CLI::IsMember({"auto", "between", "straddle"}))->capture_default_str();
  cmd->add_option("--format", info->format, "Output format")->check(CLI::IsMember({"table", "json"}))->capture_default_str();
  cmd->add_option("--out", info->out_path, "Write to this file (atomically) instead of stdout");
  cmd->footer("Exit codes: 0 ok, 2 bad input (the message names the file and the feature), 3 no lane fits the vehicle.");

  return [map, cmd, info] {
    if (cmd->parsed()) return run_info(*info);
    (void)map;
    return 2;
  };
}

}  // namespace rowpilot::cli
