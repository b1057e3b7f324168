#pragma once
// Loading fields from every supported format (docs/formats.md). The format is
// recognised by the content, not the extension:
//   '{'                      GeoJSON FeatureCollection (rowpilot, fiboa, AGRIDS, Fields2Cover)
//   POLYGON / MULTIPOLYGON   WKT boundary
//   '<' ... ISO11783_TaskData  ISO 11783-10 TASKDATA.XML (boundary and guidance patterns)
//   Shapefile, GeoPackage, KMZ (zip), KML, GML and other OGR vector files: through GDAL/OGR
//   (ogr.hpp), in the file's own coordinate reference system

#include <filesystem>
#include <map>
#include <string>

#include "rowpilot/maps/field.hpp"

namespace rowpilot::maps {

// How the features of a file read through GDAL/OGR get their roles: the
// value of the attribute `role_attribute`, renamed by `role_map` (a value
// not in it is taken as a rowpilot role as it is). docs/formats.md.
struct FieldLoadOptions {
  std::string role_attribute = "role";
  std::map<std::string, std::string> role_map;
};

[[nodiscard]] Field load_field(const std::filesystem::path& path, const FieldLoadOptions& options = {});

// A vector file through GDAL/OGR: every layer's features, their geometry
// transformed from the layer's coordinate reference system to WGS84 and read
// as rowpilot GeoJSON is (roles from `options`). A layer without a CRS, a
// geometry that cannot be transformed or a file GDAL cannot open is an error
// (bad_input) naming the file and the layer.
[[nodiscard]] Field load_field_ogr(const std::filesystem::path& path, const FieldLoadOptions& options = {});

// Parses "VALUE=ROLE,VALUE=ROLE" (the CLI's --role-map); throws bad_input naming the pair.
[[nodiscard]] std::map<std::string, std::string> parse_role_map(const std::string& text);

// WKT POLYGON or MULTIPOLYGON (its first polygon). Coordinates that all lie in
// lon/lat range within half a degree are taken as WGS84 lon lat (projected
// about the first vertex); others as local metres. Notes record the choice.
[[nodiscard]] Field parse_field_wkt(const std::string& text, const std::string& source_name);

// ISO 11783-10 TaskData: the first partfield (PFD) with a boundary polygon
// (PLN A=1: LSG A=1 outer ring, A=2 holes); obstacle (6), building (4) and
// water (3) polygons; guidance patterns (GGP/GPN: AB, A+, curve).
[[nodiscard]] Field parse_field_isoxml(const std::string& text, const std::string& source_name);

}  // namespace rowpilot::maps
