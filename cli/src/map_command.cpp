// rowpilot map: field maps (info, generate, render).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "commands.hpp"
#include "field_plot.hpp"
#include "output.hpp"
#include "plot.hpp"
#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/maps/field_io.hpp"
#include "rowpilot/maps/field_summary.hpp"
#include "rowpilot/maps/generator.hpp"
#include "rowpilot/maps/geojson.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/maps/octomap_grid.hpp"
#include "rowpilot/maps/projection.hpp"
#include "rowpilot/pipeline/field_plan.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"

namespace rowpilot::cli {

void FieldLoadFlags::add(CLI::App& app) {
  app.add_option("--role-attribute", role_attribute,
                 "Shapefile, KML, GeoPackage, GML: the attribute that gives each feature's role (docs/formats.md)")
      ->capture_default_str();
  app.add_option("--role-map", role_map, "VALUE=ROLE,...: role attribute values that mean rowpilot roles, e.g. Parcel=boundary,Vine=row");
}

maps::FieldLoadOptions FieldLoadFlags::options() const {
  maps::FieldLoadOptions o;
  o.role_attribute = role_attribute;
  o.role_map = maps::parse_role_map(role_map);
  return o;
}

namespace {

using namespace rowpilot::maps;

struct InfoOptions {
  maps::FieldLoadOptions load;
  std::string field_path;
  std::string vehicle_path;
  std::string format = "table";
  std::string placement = "auto";
  std::string out_path;
};

nlohmann::json info_json(const InfoOptions& o, const Field& field, const FieldLayout* layout, const FieldSummary& sum) {
  nlohmann::json j;
  j["file"] = o.field_path;
  j["name"] = field.name;
  j["area_m2"] = sum.area_m2;
  j["boundary_vertices"] = sum.boundary_vertices;
  j["boundary_holes"] = sum.boundary_holes;
  j["boundary_derived"] = field.boundary_derived;
  j["bbox_m"] = {sum.bbox.min_corner().x(), sum.bbox.min_corner().y(), sum.bbox.max_corner().x(), sum.bbox.max_corner().y()};
  if (field.origin) j["origin"] = {{"lat", field.origin->lat_deg}, {"lon", field.origin->lon_deg}};
  j["rows"] = sum.rows;
  j["row_length_m"] = {{"min", sum.row_length_m.min}, {"median", sum.row_length_m.median}, {"max", sum.row_length_m.max}};
  j["obstacles"] = sum.obstacles;
  j["no_go_zones"] = sum.no_go_zones;
  j["entrances"] = sum.entrances;
  j["notes"] = sum.notes;
  if (layout == nullptr) return j;
  j["median_row_spacing_m"] = sum.layout->median_row_spacing_m;
  j["headland_area_m2"] = sum.layout->headland_area_m2;
  nlohmann::json lanes = nlohmann::json::array();
  for (const Lane& l : layout->lanes) {
    lanes.push_back(pipeline::lane_json(l));
  }
  j["lanes"] = lanes;
  if (sum.layout->mid_row) {
    nlohmann::json mid = nlohmann::json::array();
    for (const MidRowCheck& m : sum.layout->mid_row->lines) {
      mid.push_back({{"id", m.id},
                     {"lanes", m.lanes},
                     {"length_m", m.length_m},
                     {"covered_m", m.covered_m},
                     {"deviation_m", m.deviation_m},
                     {"nearest_lane", m.nearest_lane},
                     {"nearest_m", m.nearest_m}});
    }
    j["mid_row_lines"] = mid;
  }
  if (layout->octomap) {
    j["octomap"] = {{"path", *field.octomap_path},
                    {"occupied_voxels", layout->octomap->occupied_voxels},
                    {"blocked_cells", layout->octomap->tall_cells},
                    {"low_crop_cells", layout->octomap->low_cells},
                    {"cell_m", layout->octomap->cell_m}};
  }
  return j;
}

std::string layout_table(const Field& field, const FieldLayout& layout, const LayoutSummary& sum) {
  std::string out = "  row spacing     " + fixed(sum.median_row_spacing_m, 2) + " m (median)\n";
  out += "  lanes           " + std::to_string(layout.lanes.size()) + " (" + std::to_string(sum.between_lanes) + " between rows, " +
         std::to_string(sum.edge_lanes) + " edge, " + std::to_string(sum.straddle_lanes) + " straddling)\n";
  out += "  headland        " + fixed(sum.headland_area_m2, 0) + " m2\n";
  if (sum.mid_row) {
    out += "  mid-row lines   " + std::to_string(sum.mid_row->lines.size()) + ": lanes beside " + fixed(sum.mid_row->covered_pct, 0) +
           " % of their length, at most " + fixed(sum.mid_row->worst_m, 3) + " m from them ('" + sum.mid_row->worst_id + "')\n";
  }
  out += "\n  lane       kind      length_m  corridor_m  spacing_m  headland_start_m  headland_end_m  ends\n";
  for (const Lane& l : layout.lanes) {
    const auto end = [](LaneEnd e) { return e == LaneEnd::blocked ? std::string("blocked") : std::string("rows"); };
    out += "  " + l.id + pad(to_string(l.kind), 10) + pad(fixed(length_m(l.centre), 1), 10) + pad(fixed(l.corridor_half_width_m, 2), 12) +
           pad(fixed(l.spacing_m, 2), 11) + pad(fixed(l.headland_depth_start_m, 1), 18) + pad(fixed(l.headland_depth_end_m, 1), 16) + "  " +
           end(l.start) + "/" + end(l.end) + "\n";
  }
  if (layout.octomap) {
    out += "  octomap         " + *field.octomap_path + ": " + std::to_string(layout.octomap->occupied_voxels) + " occupied voxels, " +
           std::to_string(layout.octomap->tall_cells) + " cells of " + fixed(layout.octomap->cell_m, 1) +
           " m blocked above the clearance\n";
  }
  return out;
}

std::string info_table(const InfoOptions& o, const Field& field, const FieldLayout* layout, const FieldSummary& sum) {
  std::string out = o.field_path + ": field '" + field.name + "'\n";
  out += "  area            " + fixed(sum.area_m2 / 1e4, 4) + " ha, boundary of " + std::to_string(sum.boundary_vertices) + " vertices" +
         (sum.boundary_holes == 0 ? "" : ", " + std::to_string(sum.boundary_holes) + " holes") +
         (field.boundary_derived ? " (derived)" : "") + "\n";
  out += "  extent          " + fixed(sum.bbox.max_corner().x() - sum.bbox.min_corner().x(), 1) + " m east x " +
         fixed(sum.bbox.max_corner().y() - sum.bbox.min_corner().y(), 1) + " m north";
  if (field.origin) out += ", origin " + fixed(field.origin->lat_deg, 7) + " N, " + fixed(field.origin->lon_deg, 7) + " E";
  out += "\n";
  out += "  rows            " + std::to_string(sum.rows);
  if (sum.rows > 0) {
    out += ", length " + fixed(sum.row_length_m.min, 1) + " / " + fixed(sum.row_length_m.median, 1) + " / " +
           fixed(sum.row_length_m.max, 1) + " m (min / median / max)";
  }
  out += "\n  obstacles       " + std::to_string(sum.obstacles) + ", no-go zones " + std::to_string(sum.no_go_zones) + ", entrances " +
         std::to_string(sum.entrances) + "\n";
  if (layout != nullptr) {
    out += layout_table(field, *layout, *sum.layout);
  } else {
    out += "  (give --vehicle to derive the lanes and the headland)\n";
    if (field.octomap_path) out += "  octomap         " + *field.octomap_path + "\n";
  }
  for (const std::string& n : sum.notes) out += "  note: " + n + "\n";
  return out;
}

// The field's layout for the vehicle, when a profile is given (map info, map render).
std::optional<FieldLayout> layout_for(const Field& field, const std::string& vehicle_path, const std::string& placement) {
  if (vehicle_path.empty()) return std::nullopt;
  LaneOptions lo;
  lo.placement = parse_lane_placement(placement).value_or(LanePlacement::automatic);
  return derive_layout(field, load_vehicle_profile(vehicle_path), lo);
}

int run_info(const InfoOptions& o) {
  const Field field = load_field(o.field_path, o.load);
  const std::optional<FieldLayout> layout = layout_for(field, o.vehicle_path, o.placement);
  const FieldLayout* l = layout ? &*layout : nullptr;
  const FieldSummary sum = summarize(field, l);
  emit(o.out_path, o.format == "json" ? info_json(o, field, l, sum).dump(2) + "\n" : info_table(o, field, l, sum));
  return 0;
}

struct RenderOptions {
  maps::FieldLoadOptions load;
  std::string field_path;
  std::string vehicle_path;
  std::string placement = "auto";
  std::string out_path;
  double width_px = 1200;
};

int run_render(const RenderOptions& o) {
  const Field field = load_field(o.field_path, o.load);
  const std::optional<FieldLayout> layout = layout_for(field, o.vehicle_path, o.placement);
  const Box box = bg::return_envelope<Box>(field.boundary);
  if (!(o.width_px >= 100 && o.width_px <= 10000)) throw_bad_input("--width must be in [100, 10000] px");
  Canvas c(o.out_path, to_vec(box.min_corner()), to_vec(box.max_corner()), o.width_px);
  draw_field(c, field, layout ? &*layout : nullptr);
  c.decorations();
  std::string title = field.name + ": " + std::to_string(field.rows.size()) + " rows";
  if (layout) title += ", " + std::to_string(layout->lanes.size()) + " lanes (dashed), headland shaded";
  c.text_px(40, 24, title, 14, {0, 0, 0});
  c.finish();
  return 0;
}

struct FromOctomapOptions {
  std::string octomap_path;
  std::string vehicle_path;
  double resolution_m = 0.1;
  std::optional<double> ground_z;
  std::string out_path;
};

int run_from_octomap(const FromOctomapOptions& o) {
  const VehicleProfile vehicle = load_vehicle_profile(o.vehicle_path);
  const OctomapProjection p = project_octomap(o.octomap_path, vehicle.geometry.ground_clearance_m, o.resolution_m, o.ground_z);
  Field f;
  f.name = std::filesystem::path(o.octomap_path).stem().string();
  const Vec2 lo = to_vec(p.extent.min_corner()), hi = to_vec(p.extent.max_corner());
  f.boundary.outer() = {{lo.x, lo.y}, {hi.x, lo.y}, {hi.x, hi.y}, {lo.x, hi.y}, {lo.x, lo.y}};
  // The field names the OctoMap relative to where it is written.
  const auto out_dir = std::filesystem::absolute(o.out_path).parent_path();
  f.octomap_path = std::filesystem::relative(std::filesystem::absolute(o.octomap_path), out_dir).string();
  emit(o.out_path, to_geojson(f));
  const auto tall = static_cast<std::size_t>(std::count(p.tall.begin(), p.tall.end(), 1));
  const auto low = static_cast<std::size_t>(std::count(p.low.begin(), p.low.end(), 1));
  std::cerr << o.octomap_path << ": " << p.occupied_leaves << " occupied voxels at " << fixed(p.octree_resolution_m, 3)
            << " m; ground at z = " << fixed(p.ground_z_m, 3) << " m; " << tall << " of " << p.spec.size() << " cells ("
            << fixed(o.resolution_m, 2) << " m) blocked above the " << fixed(vehicle.geometry.ground_clearance_m, 2) << " m clearance, "
            << low << " with low crop only\n";
  return 0;
}

struct GenerateOptions {
  maps::FieldLoadOptions load;
  maps::SyntheticFieldSpec synthetic;
  std::string wgs84;
  std::string boundary_path;
  std::string heading = "auto";
  std::vector<double> ab_line;
  std::string guidance;
  std::string out_path;
  CLI::Option* headland = nullptr;
  CLI::Option* spacing = nullptr;
};

int run_generate(const GenerateOptions& o) {
  if (!o.wgs84.empty() && !o.boundary_path.empty()) throw_bad_input("--wgs84: a --boundary file already has its position");
  Field field;
  if (!o.boundary_path.empty()) {
    const Field input = load_field(o.boundary_path, o.load);
    FillSpec fill;
    fill.spacing_m = o.synthetic.spacing_m;
    fill.headland_m = o.synthetic.headland_m;
    fill.row_width_m = o.synthetic.row_width_m;
    fill.row_height_m = o.synthetic.row_height_m;
    if (!o.ab_line.empty()) {
      if (o.ab_line.size() != 4) throw_bad_input("--ab-line: give X1,Y1,X2,Y2 (local metres) or LAT1,LON1,LAT2,LON2 for a WGS84 field");
      fill.heading = RowHeading::reference;
      Vec2 a{o.ab_line[0], o.ab_line[1]}, b{o.ab_line[2], o.ab_line[3]};
      for (double v : o.ab_line) {
        if (!std::isfinite(v)) throw_bad_input("--ab-line: every coordinate must be finite");
      }
      if (input.origin) {
        if (std::abs(o.ab_line[0]) > 90.0 || std::abs(o.ab_line[2]) > 90.0 || std::abs(o.ab_line[1]) > 180.0 ||
            std::abs(o.ab_line[3]) > 180.0) {
          throw_bad_input("--ab-line: " + o.boundary_path + " is in WGS84: give LAT1,LON1,LAT2,LON2 in degrees");
        }
        const LocalProjection proj(*input.origin);
        a = proj.to_local(o.ab_line[0], o.ab_line[1]);
        b = proj.to_local(o.ab_line[2], o.ab_line[3]);
      }
      fill.reference_line = Polyline{to_point(a), to_point(b)};
    } else if (!o.guidance.empty()) {
      const GuidanceLine* g = nullptr;
      for (const GuidanceLine& candidate : input.guidance) {
        const bool usable = candidate.pattern == "AB" || candidate.pattern == "A+" || candidate.pattern == "curve";
        if (usable && (o.guidance == "first" || candidate.name == o.guidance)) {
          g = &candidate;
          break;
        }
      }
      if (g == nullptr) {
        std::string names;
        for (const GuidanceLine& c : input.guidance) names += (names.empty() ? "" : ", ") + c.name + " (" + c.pattern + ")";
        throw_bad_input("--guidance: no AB, A+ or curve pattern '" + o.guidance + "' in " + o.boundary_path +
                        (names.empty() ? " (it has none)" : " (it has: " + names + ")"));
      }
      fill.heading = RowHeading::reference;
      fill.reference_line = g->line;
    } else if (o.heading == "auto") {
      fill.heading = RowHeading::min_rows;
    } else if (o.heading == "longest-edge") {
      fill.heading = RowHeading::longest_edge;
    } else {
      fill.heading = RowHeading::given;
      try {
        std::size_t used = 0;
        const double deg = std::stod(o.heading, &used);
        if (used != o.heading.size() || !std::isfinite(deg)) throw std::invalid_argument(o.heading);
        fill.heading_rad = deg_to_rad(deg);
      } catch (const std::exception&) {
        throw_bad_input("--heading: '" + o.heading + "' must be degrees, auto or longest-edge");
      }
    }
    field = fill_with_rows(input, fill);
  } else {
    SyntheticFieldSpec spec = o.synthetic;
    if (!o.wgs84.empty()) {
      double lat = NAN, lon = NAN;
      if (std::sscanf(o.wgs84.c_str(), "%lf,%lf", &lat, &lon) != 2 || !std::isfinite(lat) || !std::isfinite(lon) || std::abs(lat) > 90.0 ||
          std::abs(lon) > 180.0) {
        throw_bad_input("--wgs84: '" + o.wgs84 + "' must be LAT,LON in degrees");
      }
      spec.wgs84_origin = GeoOrigin{lat, lon, 0.0};
    }
    field = generate_field(spec);
  }
  emit(o.out_path, to_geojson(field));
  return 0;
}

}  // namespace

Run add_map_command(CLI::App& app, const FieldLoadFlags& load) {
  CLI::App* map = app.add_subcommand("map", "Field maps: inspect, generate and draw fields");
  map->require_subcommand(1);

  auto info = std::make_shared<InfoOptions>();
  CLI::App* cmd = map->add_subcommand("info", "Area, rows, lanes with their lengths, headland depth at each end, bounding box");
  cmd->add_option("field", info->field_path, "Field file (GeoJSON, WKT, fiboa, ISO 11783 TASKDATA.XML)")->required();
  cmd->add_option("--vehicle", info->vehicle_path, "Vehicle profile: derive lanes and headland for it");
  cmd->add_option("--lanes", info->placement, "Lane placement: " + described(maps::kLanePlacements))
      ->check(CLI::IsMember(choices(maps::kLanePlacements)))
      ->capture_default_str();
  cmd->add_option("--format", info->format, "Output format")->check(CLI::IsMember({"table", "json"}))->capture_default_str();
  cmd->add_option("--out", info->out_path, "Write to this file (atomically) instead of stdout");
  cmd->footer("Exit codes: 0 ok, 2 bad input (the message names the file and the feature), 3 no lane fits the vehicle.");

  auto render = std::make_shared<RenderOptions>();
  CLI::App* rcmd = map->add_subcommand("render", "Draw a field: boundary, rows, lanes, headland, obstacles, scale bar, north arrow");
  rcmd->add_option("field", render->field_path, "Field file")->required();
  rcmd->add_option("--vehicle", render->vehicle_path, "Vehicle profile: also draw its lanes and the headland");
  rcmd->add_option("--lanes", render->placement, "Lane placement: " + described(maps::kLanePlacements))
      ->check(CLI::IsMember(choices(maps::kLanePlacements)))
      ->capture_default_str();
  rcmd->add_option("--width", render->width_px, "Drawing width in pixels")->capture_default_str();
  rcmd->add_option("--out", render->out_path, "field.svg or field.png")->required();

  auto gen = std::make_shared<GenerateOptions>();
  CLI::App* gcmd = map->add_subcommand("generate", "Make a field: synthetic rows, or rows filling a real boundary");
  gcmd->add_option("--rows", gen->synthetic.rows, "Synthetic: number of rows")->capture_default_str();
  gen->spacing = gcmd->add_option("--spacing", gen->synthetic.spacing_m, "Row spacing, m")->capture_default_str();
  gcmd->add_option("--length", gen->synthetic.length_m, "Synthetic: row length, m")->capture_default_str();
  gcmd->add_option("--curvature", gen->synthetic.curvature_per_m, "Synthetic: curvature of the first row, 1/m (left is +)")
      ->capture_default_str();
  gen->headland = gcmd->add_option("--headland", gen->synthetic.headland_m, "Headland depth, m")->capture_default_str();
  gcmd->add_option("--gaps", gen->synthetic.gap_fraction, "Synthetic: share of each row with missing plants, 0..0.9")
      ->capture_default_str();
  gcmd->add_option("--obstacles", gen->synthetic.obstacles, "Synthetic: obstacles, in turn on rows, in lanes and in headlands")
      ->capture_default_str();
  gcmd->add_option("--holes", gen->synthetic.holes, "Synthetic: holes in the boundary inside the planted area, rows cut around them")
      ->capture_default_str();
  gcmd->add_option("--stagger", gen->synthetic.stagger_m, "Synthetic: move each row end inwards by a random amount up to this, m")
      ->capture_default_str();
  gcmd->add_option("--seed", gen->synthetic.seed, "Synthetic: random seed")->capture_default_str();
  gcmd->add_option("--row-width", gen->synthetic.row_width_m, "Canopy width of the rows, m")->capture_default_str();
  gcmd->add_option("--row-height", gen->synthetic.row_height_m,
                   "Canopy height of the rows, m (0: unknown); rows lower than the vehicle's ground clearance are straddled")
      ->capture_default_str();
  gcmd->add_option("--wgs84", gen->wgs84, "Synthetic: anchor at LAT,LON and write WGS84");
  gcmd->add_option("--boundary", gen->boundary_path, "Fill this field's boundary with rows instead");
  gcmd->add_option("--heading", gen->heading,
                   "With --boundary: row direction in degrees counter-clockwise from east, auto (fewest rows) or longest-edge")
      ->capture_default_str();
  gcmd->add_option("--ab-line", gen->ab_line, "With --boundary: rows parallel to A->B, one through it: X1,Y1,X2,Y2 (or LAT,LON pairs)")
      ->delimiter(',')
      ->expected(4);
  gcmd->add_option("--guidance", gen->guidance,
                   "With --boundary: rows along the field's guidance pattern NAME (or 'first'), e.g. from TASKDATA.XML");
  gcmd->add_option("--out", gen->out_path, "Write the field (GeoJSON) here, atomically")->required();
  gcmd->footer(
      "Synthetic rows run east, row k at k * spacing to the north; curved rows are concentric arcs.\n"
      "Bounds: --rows [1, 500], --spacing (0.3, 20] m, --length [2, 1000] m, --headland [0, 50] m, --gaps [0, 0.9),\n"
      "--obstacles [0, 200], --holes [0, 10], --stagger [0, 0.45 * length] m, --row-width [0, spacing) and at most 20 m, --row-height [0, "
      "100] m,\n"
      "|--curvature| * ((rows - 0.5) * spacing + headland) < 0.9 and the rows turning through less than 160 degrees,\n"
      "and at most 1 km2 in all. Deterministic per --seed. Examples:\n"
      "  rowpilot map generate --rows 20 --spacing 2.5 --length 80 --curvature 0.005 --obstacles 4 --out field.geojson\n"
      "  rowpilot map generate --boundary boundary.geojson --spacing 3 --heading auto --headland 10 --out field.geojson");

  auto oct = std::make_shared<FromOctomapOptions>();
  CLI::App* ocmd = map->add_subcommand("from-octomap", "Turn an OctoMap (.bt/.ot) into a field that names it");
  ocmd->add_option("octomap", oct->octomap_path, "OctoMap file (.bt binary or .ot)")->required();
  ocmd->add_option("--vehicle", oct->vehicle_path, "Vehicle profile (its ground clearance splits low crop from obstacles)")->required();
  ocmd->add_option("--resolution", oct->resolution_m, "2-D grid resolution, m")->capture_default_str();
  ocmd->add_option("--ground-z", oct->ground_z, "Ground height, m (default: the lowest occupied voxel)");
  ocmd->add_option("--out", oct->out_path, "Field (GeoJSON, local frame) to write")->required();
  ocmd->footer(
      "The field's boundary is the octree's occupied xy extent; its rowpilot.octomap names the file, so\n"
      "distance fields built from the field block every cell whose voxels rise above the clearance.");

  return [&load, cmd, info, rcmd, render, gcmd, gen, ocmd, oct] {
    info->load = render->load = gen->load = load.options();
    if (ocmd->parsed()) return run_from_octomap(*oct);
    if (cmd->parsed()) return run_info(*info);
    if (rcmd->parsed()) return run_render(*render);
    if (gcmd->parsed()) return run_generate(*gen);
    return 2;
  };
}

}  // namespace rowpilot::cli
