#pragma once
// Loading fields from every supported format (docs/formats.md). The format is
// recognised by the content, not the extension:
//   '{'                      GeoJSON FeatureCollection (rowpilot, fiboa, AGRIDS, Fields2Cover)
//   POLYGON / MULTIPOLYGON   WKT boundary
//   '<' ... ISO11783_TaskData  ISO 11783-10 TASKDATA.XML (boundary and guidance patterns)

#include <filesystem>
#include <string>

#include "rowpilot/maps/field.hpp"

namespace rowpilot::maps {

[[nodiscard]] Field load_field(const std::filesystem::path& path);

// WKT POLYGON or MULTIPOLYGON (its first polygon). Coordinates that all lie in
// lon/lat range within half a degree are taken as WGS84 lon lat (projected
// about the first vertex); others as local metres. Notes record the choice.
[[nodiscard]] Field parse_field_wkt(const std::string& text, const std::string& source_name);

// ISO 11783-10 TaskData: the first partfield (PFD) with a boundary polygon
// (PLN A=1: LSG A=1 outer ring, A=2 holes); obstacle (6), building (4) and
// water (3) polygons; guidance patterns (GGP/GPN: AB, A+, curve).
[[nodiscard]] Field parse_field_isoxml(const std::string& text, const std::string& source_name);

}  // namespace rowpilot::maps
