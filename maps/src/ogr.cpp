// Vector files through GDAL/OGR: each feature becomes a GeoJSON feature in
// WGS84 (its geometry transformed from its layer's CRS), with its attributes
// as properties and its role from the role attribute, and the whole is read
// as rowpilot GeoJSON (geojson.hpp): one set of rules for every format.

#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>
#include <ogrsf_frmts.h>

#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>

#include "rowpilot/core/error.hpp"
#include "rowpilot/maps/field_io.hpp"
#include "rowpilot/maps/geojson.hpp"

namespace rowpilot::maps {
namespace {

// GDAL's errors go to its last-error slot, not to stderr, while a file is read.
class QuietGdal {
 public:
  QuietGdal() {
    static std::once_flag registered;
    std::call_once(registered, [] { GDALAllRegister(); });
    CPLPushErrorHandler(CPLQuietErrorHandler);
    CPLErrorReset();
  }
  ~QuietGdal() { CPLPopErrorHandler(); }
  QuietGdal(const QuietGdal&) = delete;
  QuietGdal& operator=(const QuietGdal&) = delete;

  static std::string last_error() {
    const char* m = CPLGetLastErrorMsg();
    return m != nullptr && *m != '\0' ? std::string(m) : std::string("no reason given");
  }
};

struct DatasetCloser {
  void operator()(GDALDataset* d) const { GDALClose(d); }
};
using Dataset = std::unique_ptr<GDALDataset, DatasetCloser>;

Dataset open_vector(const std::string& path) {
  Dataset d(GDALDataset::Open(path.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, nullptr, nullptr, nullptr));
  // A KMZ is a zip holding a KML; GDAL without libkml reads it through /vsizip/.
  if (!d) d.reset(GDALDataset::Open(("/vsizip/" + path).c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, nullptr, nullptr, nullptr));
  return d;
}

nlohmann::json attributes(OGRFeature& f) {
  nlohmann::json p = nlohmann::json::object();
  OGRFeatureDefn* defn = f.GetDefnRef();
  for (int i = 0; i < defn->GetFieldCount(); ++i) {
    if (!f.IsFieldSetAndNotNull(i)) continue;
    const OGRFieldDefn* d = defn->GetFieldDefn(i);
    const std::string name = d->GetNameRef();
    switch (d->GetType()) {
      case OFTInteger:
      case OFTInteger64:
        p[name] = f.GetFieldAsInteger64(i);
        break;
      case OFTReal:
        p[name] = f.GetFieldAsDouble(i);
        break;
      default:
        p[name] = f.GetFieldAsString(i);
    }
  }
  return p;
}

}  // namespace

std::map<std::string, std::string> parse_role_map(const std::string& text) {
  std::map<std::string, std::string> out;
  if (text.empty()) return out;
  std::stringstream pairs(text);
  std::string pair;
  while (std::getline(pairs, pair, ',')) {
    const std::size_t eq = pair.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == pair.size()) {
      throw_bad_input("role map: '" + pair + "' is not VALUE=ROLE");
    }
    out[pair.substr(0, eq)] = pair.substr(eq + 1);
  }
  if (text.back() == ',') throw_bad_input("role map: '' is not VALUE=ROLE");
  return out;
}

Field load_field_ogr(const std::filesystem::path& path, const FieldLoadOptions& options) {
  const std::string source = path.string();
  const QuietGdal quiet;
  const Dataset ds = open_vector(source);
  if (!ds) throw Error(ErrorKind::bad_input, source + ": not a field file GDAL/OGR can read (" + QuietGdal::last_error() + ")");
  OGRSpatialReference wgs84;
  wgs84.SetWellKnownGeogCS("WGS84");
  wgs84.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);  // longitude, latitude
  nlohmann::json features = nlohmann::json::array();
  bool any_role = false;
  for (OGRLayer* layer : ds->GetLayers()) {
    const std::string where = source + ": layer '" + layer->GetName() + "'";
    if (layer->GetGeomType() == wkbNone) continue;  // an attribute table
    const OGRSpatialReference* srs = layer->GetSpatialRef();
    if (srs == nullptr) {
      throw Error(ErrorKind::bad_input, where + " has no coordinate reference system (a Shapefile keeps it in its .prj)");
    }
    const std::unique_ptr<OGRCoordinateTransformation> to_wgs84(OGRCreateCoordinateTransformation(srs, &wgs84));
    if (!to_wgs84) {
      throw Error(ErrorKind::bad_input,
                  where + ": its coordinate reference system cannot be transformed to WGS84 (" + QuietGdal::last_error() + ")");
    }
    layer->ResetReading();
    std::size_t index = 0;
    for (const auto& feature : *layer) {
      const std::string at = where + ", feature " + std::to_string(index++);
      const OGRGeometry* g = feature->GetGeometryRef();
      if (g == nullptr || g->IsEmpty()) throw Error(ErrorKind::bad_input, at + ": no geometry");
      std::unique_ptr<OGRGeometry> moved(g->clone());
      if (moved->transform(to_wgs84.get()) != OGRERR_NONE) {
        throw Error(ErrorKind::bad_input, at + ": cannot be transformed to WGS84 (" + QuietGdal::last_error() + ")");
      }
      moved->flattenTo2D();
      char* text = moved->exportToJson();
      if (text == nullptr) throw Error(ErrorKind::bad_input, at + ": its geometry cannot be written as GeoJSON");
      nlohmann::json geometry = nlohmann::json::parse(text, nullptr, false);
      CPLFree(text);
      if (geometry.is_discarded()) throw Error(ErrorKind::bad_input, at + ": its geometry cannot be written as GeoJSON");
      nlohmann::json properties = attributes(*feature);
      properties.erase("role");
      if (const int i = feature->GetFieldIndex(options.role_attribute.c_str()); i >= 0 && feature->IsFieldSetAndNotNull(i)) {
        const std::string value = feature->GetFieldAsString(i);
        const auto mapped = options.role_map.find(value);
        properties["role"] = mapped != options.role_map.end() ? mapped->second : value;
        any_role = true;
      }
      features.push_back({{"type", "Feature"}, {"properties", std::move(properties)}, {"geometry", std::move(geometry)}});
    }
  }
  if (features.empty()) throw Error(ErrorKind::bad_input, source + ": no features with a geometry in any layer");
  const nlohmann::json doc{
      {"type", "FeatureCollection"}, {"rowpilot", {{"name", path.stem().string()}}}, {"features", std::move(features)}};
  try {
    return parse_field_geojson(doc.dump(), source);
  } catch (const Error& e) {
    if (any_role || e.kind() != ErrorKind::bad_input) throw;
    throw Error(e.kind(), std::string(e.what()) + " (roles come from the attribute '" + options.role_attribute +
                              "', which no feature has: rowpilot --role-attribute NAME --role-map VALUE=ROLE,... name another)");
  }
}

}  // namespace rowpilot::maps
