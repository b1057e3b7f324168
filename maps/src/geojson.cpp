#include "rowpilot/maps/geojson.hpp"

#include <boost/numeric/conversion/converter_policies.hpp>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/maps/projection.hpp"

namespace rowpilot::maps {
namespace {

using nlohmann::json;

enum class Frame { wgs84, local };

// A coordinate reader that knows the frame and names the feature on error.
class Coordinates {
 public:
  Coordinates(Frame frame, std::string where) : frame_(frame), where_(std::move(where)) {}

  // [x, y] or [x, y, z] (z ignored): lon, lat in WGS84, east, north in local metres.
  [[nodiscard]] Vec2 raw(const json& c) const {
    if (!c.is_array() || c.size() < 2 || c.size() > 3) fail("a position must be [x, y] or [x, y, z]");
    for (const auto& v : c) {
      if (!v.is_number()) fail("a coordinate is not a number");
    }
    const double x = c[0].get<double>(), y = c[1].get<double>();
    if (!std::isfinite(x) || !std::isfinite(y)) fail("a coordinate is not finite");
    if (frame_ == Frame::local && (std::abs(x) > kMaxCoordinateM || std::abs(y) > kMaxCoordinateM)) {
      fail("a local coordinate is beyond " + fixed(kMaxCoordinateM, 0) + " m");
    }
    if (frame_ == Frame::wgs84) {
      if (y < -90.0 || y > 90.0) fail("latitude " + fixed(y, 6) + " is outside [-90, 90]");
      if (x < -180.0 || x > 180.0) fail("longitude " + fixed(x, 6) + " is outside [-180, 180]");
    }
    return {x, y};
  }

  [[noreturn]] void fail(const std::string& problem) const { throw_bad_input(where_ + ": " + problem); }

 private:
  Frame frame_;
  std::string where_;
};

struct RawFeature {
  std::size_t index = 0;
  std::string role;
  std::string id;
  std::string row;      // a canopy's row
  std::string ignored;  // why a feature without a role is not read
  json geometry;
  json properties;
  std::string where;
};

double number_property(const RawFeature& f, const char* key, double fallback, double min, double max) {
  if (!f.properties.contains(key)) return fallback;
  const json& v = f.properties[key];
  if (!v.is_number()) throw_bad_input(f.where + ": property " + key + " must be a number");
  const double x = v.get<double>();
  if (!std::isfinite(x) || x < min || x > max) {
    throw_bad_input(f.where + ": property " + key + " = " + fixed(x, 6) + " is outside [" + fixed(min, 3) + ", " + fixed(max, 3) + "]");
  }
  return x;
}

// A string member, or `fallback` when absent; any other type is an error naming `where`.
std::string text_value(const json& object, const char* key, const std::string& fallback, const std::string& where) {
  if (!object.is_object() || !object.contains(key)) return fallback;
  const json& v = object[key];
  if (!v.is_string()) throw_bad_input(where + ": '" + key + "' must be a string");
  return v.get<std::string>();
}

std::string string_property(const json& properties, const char* key) {
  if (!properties.is_object() || !properties.contains(key)) return "";
  const json& v = properties[key];
  return v.is_string() ? v.get<std::string>() : v.dump();
}

// Sizes given to what AGRIDS maps as points or lines (docs/formats.md).
constexpr double kAnchorPostRadiusM = 0.10;     // an end or anchor post, with its placement error
constexpr double kAnchorWireHalfWidthM = 0.10;  // an anchor wire, from the end post down to its ground anchor
constexpr double kFacilityRadiusM = 1.0;        // a toilet, tank or store mapped as a point

// How a feature is read: its role (empty: ignored, for `ignored`), its id,
// and for canopies the row they belong to.
struct Reading {
  std::string role;
  std::string id;
  std::string row;  // canopy: the row's id (rowpilot) or vine_row_id (AGRIDS)
  std::string ignored;
};

bool has(const json& p, const char* key) { return p.is_object() && p.contains(key); }

// The role of a feature: "role" as rowpilot writes it; else the AGRIDS
// export's own keys (vine_row_id, under_vine_id, mid_row_line_id, anchor
// posts and lines, blocks, class_string); else the simplified AGRIDS
// convention (properties.type / properties.class); else none.
Reading classify(const json& p, const std::string& geometry) {
  Reading r;
  r.role = string_property(p, "role");
  if (!r.role.empty()) {
    r.id = string_property(p, "id");
    r.row = string_property(p, "row");
    return r;
  }
  const std::string user_id = string_property(p, "user_defined_id");
  if (has(p, "vine_row_id")) return {"row", user_id.empty() ? string_property(p, "vine_row_id") : user_id, "", ""};
  if (has(p, "under_vine_id")) {
    std::string row = string_property(p, "under_vine_id");
    if (const auto at = row.rfind("_under_vine"); at != std::string::npos) row.erase(at);
    return {"canopy", string_property(p, "under_vine_id"), row, ""};
  }
  if (has(p, "mid_row_line_id")) return {"mid_row_line", string_property(p, "mid_row_line_id"), "", ""};
  if (has(p, "mid_row_area_id")) return {"", "", "", "AGRIDS mid-row areas (the aisles: lanes are derived from the rows)"};
  if (has(p, "anchor_post_point_id")) return {"anchor_post", string_property(p, "anchor_post_point_id"), "", ""};
  if (has(p, "anchor_post_line_id")) return {"anchor_line", string_property(p, "anchor_post_line_id"), "", ""};
  if (has(p, "total_rows") || (has(p, "block_id") && has(p, "name") && !user_id.empty())) {
    return {"block", user_id.empty() ? string_property(p, "block_id") : user_id, "", ""};
  }
  const std::string type = string_property(p, "type");
  const std::string cls = has(p, "class_string") ? string_property(p, "class_string") : string_property(p, "class");
  const std::string category = string_property(p, "category");
  if (type == "row" || cls == "row") return {"row", "", "", ""};
  if (type == "block" || cls == "block") return {"block", "", "", ""};
  if (cls == "building") return {"obstacle", "", "", ""};
  if (cls == "conservation") return {"no_go", "", "", ""};
  if (cls == "entrance_exit") return {"entrance", "", "", ""};
  if (cls == "drainage_line") return {"", "", "", "drainage lines (taken as passable: buried or flush with the ground)"};
  if (!cls.empty() && (category == "fixed_structure" || category == "hazardous_material")) {
    return {geometry == "Point"                                   ? "facility"
            : geometry == "Polygon" || geometry == "MultiPolygon" ? "obstacle"
                                                                  : "",
            "", "", "class '" + cls + "' (" + category + ") as a " + geometry};
  }
  if (!cls.empty()) return {"", "", "", "class '" + cls + "'" + (category.empty() ? "" : " (" + category + ")")};
  std::string keys;
  if (p.is_object()) {
    for (auto it = p.begin(); it != p.end(); ++it) keys += (keys.empty() ? "" : ", ") + it.key();
  }
  r.ignored = keys.empty() ? "no properties" : "no role (properties: " + keys + ")";
  return r;
}

class Loader {
 public:
  Loader(std::string source, const GeoJsonOptions& options) : source_(std::move(source)), options_(options) {}

  Field load(const std::string& text) {
    json doc;
    try {
      // GeoJSON nests at most about ten levels; refusing deeper documents
      // while parsing keeps copies and destructors of the tree off the stack
      // limit (they recurse).
      constexpr int kMaxDepth = 32;
      doc = json::parse(text, [](int depth, json::parse_event_t, json&) {
        if (depth > kMaxDepth) throw_bad_input("nested deeper than " + std::to_string(kMaxDepth) + " levels: not a GeoJSON field");
        return true;
      });
    } catch (const json::parse_error& e) {
      throw_bad_input("not JSON: " + std::string(e.what()));
    }
    if (!doc.is_object() || text_value(doc, "type", "", "the document") != "FeatureCollection") {
      throw_bad_input("a field must be a GeoJSON FeatureCollection");
    }
    if (!doc.contains("features") || !doc["features"].is_array()) throw_bad_input("'features' must be an array");
    read_header(doc);

    std::vector<RawFeature> raw;
    for (std::size_t i = 0; i < doc["features"].size(); ++i) raw.push_back(read_feature(doc["features"][i], i));
    choose_origin(raw);

    std::vector<const RawFeature*> unassigned_polygons, canopies;
    std::map<std::string, std::size_t> ignored;  // why -> how many
    for (const RawFeature& f : raw) {
      if (f.role == "boundary")
        add_boundary(f);
      else if (f.role == "row")
        add_row(f);
      else if (f.role == "row_block")
        add_row_block(f);
      else if (f.role == "obstacle")
        add_obstacle(f);
      else if (f.role == "no_go")
        field_.no_go.push_back({f.id, polygon_of(f)});
      else if (f.role == "entrance")
        add_entrance(f);
      else if (f.role == "block")
        add_block(f);
      else if (f.role == "guidance")
        add_guidance(f);
      else if (f.role == "canopy")
        canopies.push_back(&f);
      else if (f.role == "mid_row_line")
        field_.mid_row_lines.push_back({f.id, line_feature(f, "a mid-row line")});
      else if (f.role == "anchor_post")
        add_point_obstacle(f, kAnchorPostRadiusM, "anchor post");
      else if (f.role == "facility")
        add_point_obstacle(f, kFacilityRadiusM, "facility");
      else if (f.role == "anchor_line")
        add_wire(f);
      else if (f.role.empty()) {
        const std::string type = text_value(f.geometry, "type", "", f.where);
        if (type == "Polygon" || type == "MultiPolygon")
          unassigned_polygons.push_back(&f);
        else
          ++ignored[f.ignored];
      } else {
        throw_bad_input(f.where + ": unknown role '" + f.role +
                        "' (boundary, row, row_block, obstacle, no_go, entrance, guidance, block, canopy, mid_row_line)");
      }
    }
    for (const RawFeature* f : canopies) add_canopy(*f);
    attach_anchors_to_rows();
    // A field-boundary file (fiboa, Fields2Cover) has polygons and nothing
    // else: the first polygon is the boundary.
    const bool boundary_only = !raw.empty() && unassigned_polygons.size() == raw.size();
    if (!has_boundary_ && field_.rows.empty() && !boundary_only) {
      // Nothing a field is made of was understood: refuse rather than read an empty field.
      for (const RawFeature* f : unassigned_polygons) ++ignored[f->ignored];
      throw_bad_input("no rows and no boundary recognised in " + std::to_string(raw.size()) +
                      " features (not a rowpilot or AGRIDS field?): " + summary(ignored));
    }
    if (!has_boundary_ && !unassigned_polygons.empty() && boundary_only) {
      add_boundary(*unassigned_polygons.front());
      if (unassigned_polygons.size() > 1) {
        notes_.push_back(std::to_string(unassigned_polygons.size() - 1) +
                         " further polygons without a role ignored (the first is the boundary)");
      }
    } else {
      for (const RawFeature* f : unassigned_polygons) ++ignored[f->ignored];
    }
    std::size_t ignored_total = 0;
    for (const auto& [why, n] : ignored) ignored_total += n;
    if (2 * ignored_total > raw.size()) {
      throw_bad_input(std::to_string(ignored_total) + " of " + std::to_string(raw.size()) +
                      " features not understood (a field file in another schema?): " + summary(ignored));
    }
    if (ignored_total > 0) notes_.push_back("ignored: " + summary(ignored));
    if (!has_boundary_) derive_boundary();
    if (field_.name.empty()) field_.name = std::filesystem::path(source_).stem().string();
    validate(field_);
    return field_;
  }

  const std::vector<std::string>& notes() const { return notes_; }

 private:
  static std::string summary(const std::map<std::string, std::size_t>& counts) {
    std::string out;
    for (const auto& [why, n] : counts) out += (out.empty() ? "" : "; ") + std::to_string(n) + " x " + why;
    return out;
  }

  void read_header(const json& doc) {
    if (!doc.contains("rowpilot")) return;
    const json& h = doc["rowpilot"];
    if (!h.is_object()) throw_bad_input("'rowpilot' must be an object");
    const std::string frame = text_value(h, "frame", "wgs84", "rowpilot");
    if (frame == "local")
      frame_ = Frame::local;
    else if (frame != "wgs84")
      throw_bad_input("rowpilot.frame must be \"wgs84\" or \"local\", got \"" + frame + "\"");
    field_.name = text_value(h, "name", "", "rowpilot");
    if (h.contains("octomap")) {
      if (!h["octomap"].is_string()) throw_bad_input("rowpilot.octomap must be a file name");
      field_.octomap_path = h["octomap"].get<std::string>();
    }
    if (h.contains("origin")) {
      const json& o = h["origin"];
      if (!o.is_object() || !o.contains("lat") || !o.contains("lon") || !o["lat"].is_number() || !o["lon"].is_number()) {
        throw_bad_input("rowpilot.origin must be {\"lat\": deg, \"lon\": deg[, \"alt\": m]}");
      }
      if (o.contains("alt") && !o["alt"].is_number()) throw_bad_input("rowpilot.origin.alt must be a number");
      GeoOrigin g{o["lat"].get<double>(), o["lon"].get<double>(), o.contains("alt") ? o["alt"].get<double>() : 0.0};
      if (!std::isfinite(g.lat_deg) || std::abs(g.lat_deg) > 90.0 || !std::isfinite(g.lon_deg) || std::abs(g.lon_deg) > 180.0 ||
          !std::isfinite(g.alt_m)) {
        throw_bad_input("rowpilot.origin is not a valid WGS84 position");
      }
      origin_ = g;
    }
  }

  RawFeature read_feature(const json& f, std::size_t i) {
    RawFeature r;
    r.index = i;
    const std::string base = "feature " + std::to_string(i);
    if (!f.is_object() || text_value(f, "type", "", base) != "Feature") throw_bad_input(base + ": not a GeoJSON Feature");
    r.properties = f.contains("properties") && f["properties"].is_object() ? f["properties"] : json::object();
    const std::string geometry_type =
        f.contains("geometry") && f["geometry"].is_object() ? text_value(f["geometry"], "type", "", base) : "";
    Reading reading = classify(r.properties, geometry_type);
    r.role = std::move(reading.role);
    r.row = std::move(reading.row);
    r.ignored = std::move(reading.ignored);
    r.id = reading.id.empty() ? string_property(r.properties, "id") : reading.id;
    if (r.id.empty() && f.contains("id")) r.id = f["id"].is_string() ? f["id"].get<std::string>() : f["id"].dump();
    const std::string short_code = string_property(r.properties, "shortCode");
    if (!short_code.empty() && reading.id.empty()) r.id = short_code;
    r.where = base + (r.role.empty() ? "" : " (" + r.role + (r.id.empty() ? "" : " '" + r.id + "'") + ")");
    if (!f.contains("geometry") || !f["geometry"].is_object()) throw_bad_input(r.where + ": no geometry");
    r.geometry = f["geometry"];
    if (!r.geometry.contains("coordinates")) throw_bad_input(r.where + ": geometry has no coordinates");
    return r;
  }

  // First position of a geometry in file coordinates.
  std::optional<Vec2> first_position(const RawFeature& f) const {
    const json* c = &f.geometry["coordinates"];
    while (c->is_array() && !c->empty() && (*c)[0].is_array()) c = &(*c)[0];
    if (!c->is_array() || c->size() < 2) return std::nullopt;
    return Coordinates(frame_, f.where).raw(*c);
  }

  void choose_origin(const std::vector<RawFeature>& raw) {
    if (frame_ == Frame::local) return;
    if (!origin_) {
      // The first boundary vertex, else the first position in the file.
      const RawFeature* pick = nullptr;
      for (const RawFeature& f : raw) {
        if (f.role == "boundary" && first_position(f)) {
          pick = &f;
          break;
        }
      }
      for (const RawFeature& f : raw) {
        if (pick == nullptr && first_position(f)) pick = &f;
      }
      if (pick == nullptr) throw_bad_input("the file has no positions");
      const Vec2 p = *first_position(*pick);
      origin_ = GeoOrigin{p.y, p.x, 0.0};
    }
    projection_.emplace(*origin_);
    field_.origin = origin_;
  }

  Vec2 position(const json& c, const std::string& where) const {
    const Vec2 p = Coordinates(frame_, where).raw(c);
    return frame_ == Frame::wgs84 ? projection_->to_local(p.y, p.x) : p;
  }

  Polyline line_of(const json& coords, const std::string& where) const {
    if (!coords.is_array() || coords.size() < 2) throw_bad_input(where + ": a LineString needs at least two positions");
    Polyline line;
    for (const auto& c : coords) line.push_back(to_point(position(c, where)));
    return line;
  }

  Polygon::ring_type ring_of(const json& coords, const std::string& where) const {
    if (!coords.is_array() || coords.size() < 4) throw_bad_input(where + ": a polygon ring needs at least four positions");
    Polygon::ring_type ring;
    for (const auto& c : coords) ring.push_back(to_point(position(c, where)));
    if (!bg::equals(ring.front(), ring.back())) throw_bad_input(where + ": ring is not closed (its last position must repeat the first)");
    return ring;
  }

  Polygon polygon_from(const json& rings, const std::string& where) const {
    if (!rings.is_array() || rings.empty()) throw_bad_input(where + ": a Polygon needs at least one ring");
    Polygon poly;
    poly.outer() = ring_of(rings[0], where + ", outer ring");
    for (std::size_t k = 1; k < rings.size(); ++k) poly.inners().push_back(ring_of(rings[k], where + ", hole " + std::to_string(k)));
    if (bg::intersects(poly)) throw_bad_input(where + ": the polygon crosses itself");
    bg::correct(poly);  // orientation only; validity is checked below
    std::string reason;
    if (!bg::is_valid(poly, reason)) throw_bad_input(where + ": invalid polygon: " + reason);
    return poly;
  }

  // A Polygon, or a MultiPolygon of exactly one part (as AGRIDS writes blocks).
  Polygon polygon_of(const RawFeature& f) const {
    const std::string type = text_value(f.geometry, "type", "", f.where);
    const json& c = f.geometry["coordinates"];
    if (type == "Polygon") return polygon_from(c, f.where);
    if (type == "MultiPolygon") {
      if (!c.is_array() || c.size() != 1) throw_bad_input(f.where + ": a MultiPolygon must have exactly one part here");
      return polygon_from(c[0], f.where);
    }
    throw_bad_input(f.where + ": geometry must be a Polygon, got " + (type.empty() ? "none" : type));
  }

  void add_boundary(const RawFeature& f) {
    if (has_boundary_) throw_bad_input(f.where + ": a second boundary (a field has one; use holes or no_go zones)");
    field_.boundary = polygon_of(f);
    has_boundary_ = true;
    if (field_.name.empty()) field_.name = string_property(f.properties, "name");
  }

  Polyline line_feature(const RawFeature& f, const char* what) const {
    if (text_value(f.geometry, "type", "", f.where) != "LineString") throw_bad_input(f.where + ": " + what + " must be a LineString");
    return line_of(f.geometry["coordinates"], f.where);
  }

  void add_row(const RawFeature& f) {
    Row row;
    row.id = f.id.empty() ? "row" + std::to_string(field_.rows.size()) : f.id;
    row.line = line_feature(f, "a row");
    // A canopy names its row by id, or (AGRIDS) by the row's vine_row_id.
    row_index_[row.id] = field_.rows.size();
    if (const std::string native = string_property(f.properties, "vine_row_id"); !native.empty()) row_index_[native] = field_.rows.size();
    if (f.properties.contains("row_width_m")) width_given_.insert(field_.rows.size());
    if (length_m(row.line) <= 0.0) throw_bad_input(f.where + ": row has zero length");
    row.width_m = number_property(f, "row_width_m", options_.default_row_width_m, 0.0, kMaxRowWidthM);
    row.height_m = number_property(f, "height_m", 0.0, 0.0, 50.0);
    row.block = string_property(f.properties, has(f.properties, "block") ? "block" : "block_id");
    if (f.properties.contains("missing_m")) {
      const json& m = f.properties["missing_m"];
      const auto bad = [&] { throw_bad_input(f.where + ": missing_m must be a list of [from_m, to_m] pairs along the row"); };
      if (!m.is_array()) bad();
      for (const json& gap : m) {
        if (!gap.is_array() || gap.size() != 2 || !gap[0].is_number() || !gap[1].is_number()) bad();
        const double a = gap[0].get<double>(), b = gap[1].get<double>();
        if (!std::isfinite(a) || !std::isfinite(b) || a < 0.0 || b < a) bad();
        row.missing.emplace_back(a, b);
      }
    }
    field_.rows.push_back(std::move(row));
  }

  // count rows parallel to a reference (AB) line, spacing_m apart, towards the
  // left of its direction (side "left"), right, or centred on it ("centre").
  void add_row_block(const RawFeature& f) {
    if (text_value(f.geometry, "type", "", f.where) != "LineString")
      throw_bad_input(f.where + ": a row_block's reference line must be a LineString");
    const Polyline ref = line_of(f.geometry["coordinates"], f.where);
    const double spacing = number_property(f, "spacing_m", NAN, 0.05, 50.0);
    if (std::isnan(spacing)) throw_bad_input(f.where + ": a row_block needs spacing_m");
    const double count_d = number_property(f, "count", NAN, 1.0, 10000.0);
    if (std::isnan(count_d) || count_d != std::floor(count_d)) throw_bad_input(f.where + ": a row_block needs a whole count");
    const auto count = static_cast<int>(count_d);
    const std::string side = text_value(f.properties, "side", "left", f.where);
    double first = 0.0, step = spacing;
    if (side == "right")
      step = -spacing;
    else if (side == "centre" || side == "center")
      first = -0.5 * spacing * (count - 1);
    else if (side != "left")
      throw_bad_input(f.where + ": side must be left, right or centre");
    for (int k = 0; k < count; ++k) {
      Row row;
      row.id = (f.id.empty() ? "block" : f.id) + "-" + std::to_string(k);
      row.line = offset_polyline(ref, first + k * step);
      row.width_m = number_property(f, "row_width_m", options_.default_row_width_m, 0.0, kMaxRowWidthM);
      row.height_m = number_property(f, "height_m", 0.0, 0.0, 50.0);
      row.block = f.id;
      field_.rows.push_back(std::move(row));
    }
  }

  // A canopy outline: the row's canopy from now on, its mean width the
  // row's width unless the row gives row_width_m.
  void add_canopy(const RawFeature& f) {
    const auto it = row_index_.find(f.row);
    if (f.row.empty() || it == row_index_.end()) {
      throw_bad_input(f.where + ": a canopy outline for " +
                      (f.row.empty() ? "no row (give properties.row)" : "row '" + f.row + "', which the file does not have"));
    }
    Row& row = field_.rows[it->second];
    if (row.outline) throw_bad_input(f.where + ": row '" + row.id + "' has a canopy outline already");
    row.outline = polygon_of(f);
    if (!width_given_.contains(it->second)) {
      row.width_m = std::clamp(static_cast<double>(bg::area(*row.outline)) / std::max(length_m(row.line), 1e-9), 0.0, kMaxRowWidthM);
    }
  }

  void add_point_obstacle(const RawFeature& f, double radius_m, const std::string& kind) {
    if (text_value(f.geometry, "type", "", f.where) != "Point") {
      add_obstacle(f);
      field_.obstacles.back().kind = kind;
      return;
    }
    field_.obstacles.push_back({f.id, circle(position(f.geometry["coordinates"], f.where), radius_m), 0.0, kind, ""});
  }

  // A wire: the line grown by its half width, with round ends.
  void add_wire(const RawFeature& f) {
    const MultiPolygon band = disc_band(line_feature(f, "an anchor line"), kAnchorWireHalfWidthM);
    if (band.size() != 1) throw_bad_input(f.where + ": an anchor line must be one connected line");
    field_.obstacles.push_back({f.id, band.front(), 0.0, "anchor wire", ""});
  }

  // AGRIDS names an anchor after its row: the row's vine_row_id, then
  // "anchor_post_a" or "_b" (a post) or "anchor_line_..." (a wire).
  void attach_anchors_to_rows() {
    for (Obstacle& o : field_.obstacles) {
      if (!is_anchor(o) || !o.row.empty()) continue;
      const std::size_t at = o.id.find("anchor_");
      if (at == std::string::npos || at == 0) continue;
      if (const auto it = row_index_.find(o.id.substr(0, at)); it != row_index_.end()) o.row = field_.rows[it->second].id;
    }
  }

  void add_obstacle(const RawFeature& f) {
    Obstacle o;
    o.id = f.id;
    o.height_m = number_property(f, "height_m", 0.0, 0.0, 1000.0);
    o.kind = string_property(f.properties, "kind");
    o.row = string_property(f.properties, "row");
    if (text_value(f.geometry, "type", "", f.where) == "Point") {
      const double r = number_property(f, "radius_m", NAN, 0.01, 1000.0);
      if (std::isnan(r)) throw_bad_input(f.where + ": a Point obstacle needs radius_m");
      o.shape = circle(position(f.geometry["coordinates"], f.where), r);
    } else {
      o.shape = polygon_of(f);
    }
    field_.obstacles.push_back(std::move(o));
  }

  void add_entrance(const RawFeature& f) {
    if (text_value(f.geometry, "type", "", f.where) != "Point") throw_bad_input(f.where + ": an entrance must be a Point");
    field_.entrances.push_back(position(f.geometry["coordinates"], f.where));
  }

  void add_block(const RawFeature& f) { field_.blocks.push_back({f.id, string_property(f.properties, "name"), polygon_of(f)}); }

  void add_guidance(const RawFeature& f) {
    if (text_value(f.geometry, "type", "", f.where) != "LineString") throw_bad_input(f.where + ": a guidance line must be a LineString");
    GuidanceLine g;
    g.name = f.id.empty() ? "guidance-" + std::to_string(field_.guidance.size() + 1) : f.id;
    g.pattern = text_value(f.properties, "pattern", "AB", f.where);
    g.line = line_of(f.geometry["coordinates"], f.where);
    field_.guidance.push_back(std::move(g));
  }

  void derive_boundary() {
    if (field_.rows.empty() && field_.blocks.empty()) throw_bad_input("the file has no boundary and no rows to derive one from");
    bg::model::multi_point<Point> points;
    for (const Row& r : field_.rows) {
      for (const Point& p : r.line) points.push_back(p);
    }
    for (const Block& b : field_.blocks) {
      for (const Point& p : b.shape.outer()) points.push_back(p);
    }
    // Buildings, protected areas and entrances of the farm belong inside too.
    for (const Obstacle& o : field_.obstacles) {
      for (const Point& p : o.shape.outer()) points.push_back(p);
    }
    for (const NoGoZone& z : field_.no_go) {
      for (const Point& p : z.shape.outer()) points.push_back(p);
    }
    for (const Vec2& e : field_.entrances) points.push_back(to_point(e));
    Polygon hull;
    bg::convex_hull(points, hull);
    if (!(bg::area(hull) > 1.0)) {
      // Collinear features (a single row) or a single point: a metre around
      // every point keeps the hull an area.
      bg::model::multi_point<Point> spread;
      for (const Point& p : points) {
        for (const Vec2 d : {Vec2{1, 1}, Vec2{1, -1}, Vec2{-1, 1}, Vec2{-1, -1}}) spread.push_back(to_point(to_vec(p) + d));
      }
      hull.clear();
      bg::convex_hull(spread, hull);
    }
    const MultiPolygon grown = buffer(hull, options_.derived_headland_m);
    if (grown.size() != 1) throw_bad_input("could not derive a boundary from the rows");
    field_.boundary = grown.front();
    field_.boundary_derived = true;
    notes_.push_back("no boundary in the file: derived as the convex hull of all its features grown by " +
                     fixed(options_.derived_headland_m, 1) + " m");
  }

  std::string source_;
  GeoJsonOptions options_;
  Frame frame_ = Frame::wgs84;
  std::optional<GeoOrigin> origin_;
  std::optional<LocalProjection> projection_;
  Field field_;
  bool has_boundary_ = false;
  std::map<std::string, std::size_t> row_index_;  // a row's id (and vine_row_id) -> its index
  std::set<std::size_t> width_given_;             // rows whose file gives row_width_m
  std::vector<std::string> notes_;
};

}  // namespace

std::string read_text_file(const std::filesystem::path& path, const char* what) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw Error(ErrorKind::bad_input, path.string() + ": cannot read " + what + " (" + ec.message() + ")");
  if (size > kMaxFieldFileBytes) {
    throw Error(ErrorKind::bad_input, path.string() + ": " + std::to_string(size >> 20) + " MiB is larger than the " +
                                          std::to_string(kMaxFieldFileBytes >> 20) + " MiB a " + what + " may have");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorKind::bad_input, path.string() + ": cannot open " + what);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

Field parse_field_geojson(const std::string& text, const std::string& source_name, const GeoJsonOptions& options) {
  try {
    if (text.find_first_not_of(" \t\r\n") == std::string::npos) throw_bad_input("the file is empty");
    Loader loader(source_name, options);
    Field f = loader.load(text);
    f.notes = loader.notes();
    return f;
  } catch (const Error& e) {
    throw e.with_context(source_name);
  } catch (const nlohmann::json::exception& e) {
    throw Error(ErrorKind::bad_input, source_name + ": " + e.what());
  } catch (const bg::exception& e) {
    throw Error(ErrorKind::bad_input, source_name + ": geometry error: " + e.what());
  } catch (const boost::numeric::bad_numeric_cast& e) {
    throw Error(ErrorKind::bad_input, source_name + ": coordinates out of range for the geometry: " + e.what());
  }
}

Field load_field_geojson(const std::filesystem::path& path, const GeoJsonOptions& options) {
  Field f = parse_field_geojson(read_text_file(path, "field file"), path.string(), options);
  // An OctoMap named by a field file is relative to that file.
  if (f.octomap_path && std::filesystem::path(*f.octomap_path).is_relative()) {
    f.octomap_path = (path.parent_path() / *f.octomap_path).lexically_normal().string();
  }
  return f;
}

}  // namespace rowpilot::maps

namespace rowpilot::maps {
namespace {

class Writer {
 public:
  explicit Writer(const Field& f) : field_(f) {
    if (f.origin) projection_.emplace(*f.origin);
  }

  std::string write() const {
    nlohmann::json header{{"frame", projection_ ? "wgs84" : "local"}, {"name", field_.name}};
    if (field_.origin) header["origin"] = {{"lat", field_.origin->lat_deg}, {"lon", field_.origin->lon_deg}, {"alt", field_.origin->alt_m}};
    if (field_.octomap_path) header["octomap"] = *field_.octomap_path;
    nlohmann::json features = nlohmann::json::array();
    features.push_back(feature("boundary", "boundary", polygon(field_.boundary)));
    for (const Row& r : field_.rows) {
      nlohmann::json f = feature("row", r.id, {{"type", "LineString"}, {"coordinates", positions(r.line)}});
      f["properties"]["row_width_m"] = r.width_m;
      if (r.height_m > 0.0) f["properties"]["height_m"] = r.height_m;
      if (!r.block.empty()) f["properties"]["block"] = r.block;
      if (!r.missing.empty()) {
        nlohmann::json m = nlohmann::json::array();
        for (const auto& [a, b] : r.missing) m.push_back({a, b});
        f["properties"]["missing_m"] = m;
      }
      features.push_back(f);
      if (r.outline) {
        nlohmann::json c = feature("canopy", r.id + "-canopy", polygon(*r.outline));
        c["properties"]["row"] = r.id;
        features.push_back(c);
      }
    }
    for (const Block& b : field_.blocks) {
      nlohmann::json f = feature("block", b.id, polygon(b.shape));
      if (!b.name.empty()) f["properties"]["name"] = b.name;
      features.push_back(f);
    }
    for (const MidRowLine& m : field_.mid_row_lines) {
      features.push_back(feature("mid_row_line", m.id, {{"type", "LineString"}, {"coordinates", positions(m.line)}}));
    }
    for (const Obstacle& o : field_.obstacles) {
      nlohmann::json f = feature("obstacle", o.id, polygon(o.shape));
      if (o.height_m > 0.0) f["properties"]["height_m"] = o.height_m;
      if (!o.kind.empty()) f["properties"]["kind"] = o.kind;
      if (!o.row.empty()) f["properties"]["row"] = o.row;
      features.push_back(f);
    }
    for (const NoGoZone& z : field_.no_go) features.push_back(feature("no_go", z.id, polygon(z.shape)));
    for (const GuidanceLine& g : field_.guidance) {
      nlohmann::json f = feature("guidance", g.name, {{"type", "LineString"}, {"coordinates", positions(g.line)}});
      f["properties"]["pattern"] = g.pattern;
      features.push_back(f);
    }
    for (std::size_t i = 0; i < field_.entrances.size(); ++i) {
      features.push_back(
          feature("entrance", "entrance-" + std::to_string(i + 1), {{"type", "Point"}, {"coordinates", position(field_.entrances[i])}}));
    }
    // One feature per line: readable, and diffs of field files stay small.
    // Text that is not UTF-8 (every loader should have made it so) is
    // written with U+FFFD in its place rather than not at all.
    const auto dump = [](const nlohmann::json& j) { return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace); };
    std::string out = "{\"type\":\"FeatureCollection\",\"rowpilot\":" + dump(header) + ",\"features\":[\n";
    for (std::size_t i = 0; i < features.size(); ++i) out += dump(features[i]) + (i + 1 < features.size() ? ",\n" : "\n");
    return out + "]}\n";
  }

 private:
  static nlohmann::json feature(const char* role, const std::string& id, nlohmann::json geometry) {
    return {{"type", "Feature"}, {"properties", {{"role", role}, {"id", id}}}, {"geometry", std::move(geometry)}};
  }

  nlohmann::json position(Vec2 p) const {
    if (!projection_) return {p.x, p.y};
    const GeoOrigin g = projection_->to_wgs84(p);
    return {g.lon_deg, g.lat_deg};
  }

  template <typename Range>
  nlohmann::json positions(const Range& points) const {
    nlohmann::json out = nlohmann::json::array();
    for (const Point& p : points) out.push_back(position(to_vec(p)));
    return out;
  }

  nlohmann::json polygon(const Polygon& p) const {
    nlohmann::json rings = nlohmann::json::array();
    rings.push_back(positions(p.outer()));
    for (const auto& hole : p.inners()) rings.push_back(positions(hole));
    return {{"type", "Polygon"}, {"coordinates", rings}};
  }

  const Field& field_;
  std::optional<LocalProjection> projection_;
};

}  // namespace

std::string to_geojson(const Field& field) { return Writer(field).write(); }

}  // namespace rowpilot::maps
