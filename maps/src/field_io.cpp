#include "rowpilot/maps/field_io.hpp"

#include <tinyxml2.h>

#include <boost/numeric/conversion/converter_policies.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string_view>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/maps/geojson.hpp"
#include "rowpilot/maps/projection.hpp"

namespace rowpilot::maps {
namespace {

std::string trimmed_start(const std::string& text) {
  const auto at = text.find_first_not_of(" \t\r\n\xef\xbb\xbf");
  return at == std::string::npos ? std::string() : text.substr(at, 200);
}

bool all_lon_lat(const Polygon& p) {
  const Box b = bg::return_envelope<Box>(p);
  return std::abs(b.min_corner().x()) <= 180.0 && std::abs(b.max_corner().x()) <= 180.0 && std::abs(b.min_corner().y()) <= 90.0 &&
         std::abs(b.max_corner().y()) <= 90.0 && b.max_corner().x() - b.min_corner().x() <= 0.5 &&
         b.max_corner().y() - b.min_corner().y() <= 0.5;
}

template <typename Ring>
void project_ring(Ring& ring, const LocalProjection& proj) {
  for (Point& p : ring) {
    const Vec2 q = proj.to_local(p.y(), p.x());
    p = to_point(q);
  }
}

// --- ISO 11783-10 -----------------------------------------------------------

// An attribute's text, in UTF-8. The files declare UTF-8, but farm software
// writes some in ISO 8859-1 ("Bl\xe9" for "Blé"): text that is not valid
// UTF-8 is read as ISO 8859-1.
std::string attr(const tinyxml2::XMLElement* e, const char* name) {
  const char* v = e->Attribute(name);
  if (v == nullptr) return "";
  std::string text(v);
  if (valid_utf8(text)) return text;
  std::string out;
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x80) {
      out += ch;
    } else {
      out += static_cast<char>(0xC0 | (c >> 6));
      out += static_cast<char>(0x80 | (c & 0x3F));
    }
  }
  return out;
}

double number_attr(const tinyxml2::XMLElement* e, const char* name, const std::string& where) {
  double v = NAN;
  if (e->QueryDoubleAttribute(name, &v) != tinyxml2::XML_SUCCESS || !std::isfinite(v)) {
    throw_bad_input(where + ": attribute " + name + " is missing or not a number");
  }
  return v;
}

class IsoXmlReader {
 public:
  explicit IsoXmlReader(const tinyxml2::XMLElement* pfd) : pfd_(pfd) {}

  Field read() {
    Field f;
    f.name = attr(pfd_, "C");
    // The projection origin: the first point of the first boundary.
    for (const auto* pln = pfd_->FirstChildElement("PLN"); pln != nullptr; pln = pln->NextSiblingElement("PLN")) {
      if (attr(pln, "A") != "1") continue;
      if (const auto* lsg = pln->FirstChildElement("LSG")) {
        if (const auto* pnt = lsg->FirstChildElement("PNT")) {
          const std::string where = "boundary PLN '" + attr(pln, "B") + "', first PNT";
          origin_ = GeoOrigin{number_attr(pnt, "C", where), number_attr(pnt, "D", where), 0.0};
          if (std::abs(origin_->lat_deg) > 90.0 || std::abs(origin_->lon_deg) > 180.0) {
            throw_bad_input(where + ": latitude/longitude out of range");
          }
        }
      }
      if (origin_) break;
    }
    if (!origin_) throw_bad_input("partfield '" + f.name + "' has no boundary polygon (PLN A=\"1\")");
    proj_.emplace(*origin_);
    f.origin = origin_;

    bool have_boundary = false;
    int index = 0;
    for (const auto* pln = pfd_->FirstChildElement("PLN"); pln != nullptr; pln = pln->NextSiblingElement("PLN"), ++index) {
      const std::string type = attr(pln, "A");
      const std::string where = "PLN " + std::to_string(index) + " ('" + attr(pln, "B") + "')";
      if (type == "1") {
        if (have_boundary) {
          f.notes.push_back(where + ": a further boundary polygon, ignored");
          continue;
        }
        f.boundary = polygon(pln, where);
        have_boundary = true;
      } else if (type == "6" || type == "4") {
        f.obstacles.push_back({where, polygon(pln, where), 0.0, type == "4" ? "building" : "", ""});
      } else if (type == "3") {
        f.no_go.push_back({where, polygon(pln, where)});
      }
    }
    read_guidance(f);
    return f;
  }

 private:
  Vec2 point(const tinyxml2::XMLElement* pnt, const std::string& where) const {
    const double lat = number_attr(pnt, "C", where), lon = number_attr(pnt, "D", where);
    if (std::abs(lat) > 90.0 || std::abs(lon) > 180.0) throw_bad_input(where + ": latitude/longitude out of range");
    return proj_->to_local(lat, lon);
  }

  Polygon::ring_type ring(const tinyxml2::XMLElement* lsg, const std::string& where) const {
    Polygon::ring_type r;
    for (const auto* pnt = lsg->FirstChildElement("PNT"); pnt != nullptr; pnt = pnt->NextSiblingElement("PNT")) {
      r.push_back(to_point(point(pnt, where)));
    }
    if (r.size() < 3) throw_bad_input(where + ": a ring needs at least three points");
    // Version 3 files may leave rings implicitly closed.
    if (!bg::equals(r.front(), r.back())) r.push_back(r.front());
    return r;
  }

  Polygon polygon(const tinyxml2::XMLElement* pln, const std::string& where) const {
    Polygon p;
    bool outer = false;
    for (const auto* lsg = pln->FirstChildElement("LSG"); lsg != nullptr; lsg = lsg->NextSiblingElement("LSG")) {
      const std::string type = attr(lsg, "A");
      if (type == "1" && !outer) {
        p.outer() = ring(lsg, where + " outer ring");
        outer = true;
      } else if (type == "2") {
        p.inners().push_back(ring(lsg, where + " hole"));
      }
    }
    if (!outer) throw_bad_input(where + ": no outer ring (LSG A=\"1\")");
    bg::correct(p);
    std::string reason;
    if (!bg::is_valid(p, reason)) throw_bad_input(where + ": invalid polygon: " + reason);
    return p;
  }

  void read_guidance(Field& f) const {
    for (const auto* ggp = pfd_->FirstChildElement("GGP"); ggp != nullptr; ggp = ggp->NextSiblingElement("GGP")) {
      for (const auto* gpn = ggp->FirstChildElement("GPN"); gpn != nullptr; gpn = gpn->NextSiblingElement("GPN")) {
        const std::string type = attr(gpn, "C");
        std::string name = attr(gpn, "B");
        if (name.empty()) name = attr(gpn, "A");
        const std::string where = "GPN '" + name + "'";
        const auto* lsg = gpn->FirstChildElement("LSG");
        if (lsg == nullptr) {
          f.notes.push_back(where + ": guidance pattern without points, ignored");
          continue;
        }
        GuidanceLine g;
        g.name = name;
        for (const auto* pnt = lsg->FirstChildElement("PNT"); pnt != nullptr; pnt = pnt->NextSiblingElement("PNT")) {
          g.line.push_back(to_point(point(pnt, where)));
        }
        if (type == "1") {
          g.pattern = "AB";
        } else if (type == "2") {
          // A+: point A and a heading G, degrees clockwise from north.
          g.pattern = "A+";
          const double heading_deg = gpn->DoubleAttribute("G", NAN);
          if (g.line.empty() || !std::isfinite(heading_deg)) {
            f.notes.push_back(where + ": A+ pattern without a point or heading, ignored");
            continue;
          }
          const double b = deg_to_rad(heading_deg);
          g.line.resize(1);
          g.line.push_back(to_point(to_vec(g.line.front()) + Vec2{std::sin(b), std::cos(b)} * 100.0));
        } else if (type == "3") {
          g.pattern = "curve";
        } else {
          f.notes.push_back(where + ": " +
                            (type == "4"   ? "pivot"
                             : type == "5" ? "spiral"
                                           : "unknown") +
                            " guidance pattern, kept but not usable as rows");
          g.pattern = type == "4" ? "pivot" : "spiral";
        }
        if (g.line.size() < 2) {
          f.notes.push_back(where + ": fewer than two points, ignored");
          continue;
        }
        f.guidance.push_back(std::move(g));
      }
    }
  }

  const tinyxml2::XMLElement* pfd_;
  std::optional<GeoOrigin> origin_;
  std::optional<LocalProjection> proj_;
};

}  // namespace

Field parse_field_wkt(const std::string& text, const std::string& source_name) {
  try {
    Field f;
    f.name = std::filesystem::path(source_name).stem().string();
    MultiPolygon mp;
    const auto first = text.find_first_not_of(" \t\r\n\xef\xbb\xbf");
    const auto last = text.find_last_not_of(" \t\r\n");
    const std::string wkt = first == std::string::npos ? std::string() : text.substr(first, last - first + 1);
    try {
      if (wkt.rfind("MULTIPOLYGON", 0) == 0) {
        bg::read_wkt(wkt, mp);
      } else {
        Polygon p;
        bg::read_wkt(wkt, p);
        mp.push_back(p);
      }
    } catch (const bg::read_wkt_exception& e) {
      throw_bad_input(std::string("not a WKT POLYGON or MULTIPOLYGON: ") + e.what());
    } catch (const boost::numeric::bad_numeric_cast& e) {
      // A number beyond double's range ("1e999"): Boost's conversion throws this, not a WKT error.
      throw_bad_input(std::string("a WKT coordinate is out of range: ") + e.what());
    }
    if (mp.empty() || mp.front().outer().size() < 4) throw_bad_input("the WKT polygon has fewer than three vertices");
    if (mp.size() > 1) f.notes.push_back("MULTIPOLYGON: the first of " + std::to_string(mp.size()) + " polygons is the boundary");
    Polygon p = mp.front();
    const auto check_ring = [](const auto& ring) {
      for (const Point& q : ring) {
        if (!std::isfinite(q.x()) || !std::isfinite(q.y())) throw_bad_input("a coordinate is not finite");
        if (std::abs(q.x()) > kMaxCoordinateM || std::abs(q.y()) > kMaxCoordinateM) {
          throw_bad_input("a coordinate is beyond " + fixed(kMaxCoordinateM, 0) + " (neither longitude/latitude nor local metres)");
        }
      }
    };
    check_ring(p.outer());
    for (const auto& hole : p.inners()) check_ring(hole);
    if (!bg::equals(p.outer().front(), p.outer().back())) throw_bad_input("ring is not closed (its last point must repeat the first)");
    if (all_lon_lat(p)) {
      f.origin = GeoOrigin{p.outer().front().y(), p.outer().front().x(), 0.0};
      const LocalProjection proj(*f.origin);
      project_ring(p.outer(), proj);
      for (auto& hole : p.inners()) project_ring(hole, proj);
      f.notes.push_back("WKT coordinates read as WGS84 longitude latitude");
    } else {
      f.notes.push_back("WKT coordinates read as local metres");
    }
    if (bg::intersects(p)) throw_bad_input("boundary: the polygon crosses itself");
    bg::correct(p);
    std::string reason;
    if (!bg::is_valid(p, reason)) throw_bad_input("invalid polygon: " + reason);
    f.boundary = p;
    validate(f);
    return f;
  } catch (const Error& e) {
    throw e.with_context(source_name);
  } catch (const boost::numeric::bad_numeric_cast& e) {
    throw Error(ErrorKind::bad_input, source_name + ": coordinates out of range for the geometry: " + e.what());
  }
}

Field parse_field_isoxml(const std::string& text, const std::string& source_name) {
  try {
    tinyxml2::XMLDocument doc;
    if (doc.Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS) {
      throw_bad_input(std::string("not XML: ") + doc.ErrorStr());
    }
    const auto* root = doc.FirstChildElement("ISO11783_TaskData");
    if (root == nullptr) throw_bad_input("not an ISO 11783-10 TaskData file (no ISO11783_TaskData element)");
    const auto* pfd = root->FirstChildElement("PFD");
    if (pfd == nullptr) throw_bad_input("the TaskData has no partfield (PFD)");
    Field f = IsoXmlReader(pfd).read();
    if (pfd->NextSiblingElement("PFD") != nullptr) f.notes.push_back("several partfields: the first, '" + f.name + "', is read");
    validate(f);
    return f;
  } catch (const Error& e) {
    throw e.with_context(source_name);
  }
}

Field load_field(const std::filesystem::path& path, const FieldLoadOptions& options) {
  const std::string text = read_text_file(path, "field file");
  // Binary vector formats, by their magic numbers: Shapefile (file code 9994,
  // big-endian), GeoPackage (SQLite), KMZ or a zipped Shapefile (zip).
  const bool shapefile = text.size() >= 4 && text.compare(0, 4, std::string("\x00\x00\x27\x0a", 4)) == 0;
  const bool sqlite = text.rfind("SQLite format 3", 0) == 0;
  const bool zip = text.rfind("PK\x03\x04", 0) == 0;
  if (shapefile || sqlite || zip) return load_field_ogr(path, options);
  const std::string head = trimmed_start(text);
  if (head.empty()) throw Error(ErrorKind::bad_input, path.string() + ": the file is empty");
  if (head.front() == '<') {
    if (text.find("ISO11783_TaskData") != std::string::npos) return parse_field_isoxml(text, path.string());
    return load_field_ogr(path, options);  // KML, GML
  }
  if (head.rfind("POLYGON", 0) == 0 || head.rfind("MULTIPOLYGON", 0) == 0) return parse_field_wkt(text, path.string());
  return load_field_geojson(path);  // resolves an OctoMap named relative to the file
}

}  // namespace rowpilot::maps
