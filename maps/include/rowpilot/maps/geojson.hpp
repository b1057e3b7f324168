#pragma once
// Fields as GeoJSON FeatureCollections (format: docs/formats.md).

#include <cstdint>
#include <filesystem>
#include <string>

#include "rowpilot/maps/field.hpp"

namespace rowpilot::maps {

struct GeoJsonOptions {
  // Depth added around the rows and blocks when a file has no boundary.
  double derived_headland_m = 8.0;
  // Default canopy width of rows that do not give row_width_m.
  double default_row_width_m = 0.5;
};

// Throws rowpilot::Error (bad_input) "<file>: feature <i> (<role> '<id>'): <problem>".
[[nodiscard]] Field load_field_geojson(const std::filesystem::path& path, const GeoJsonOptions& options = {});
[[nodiscard]] Field parse_field_geojson(const std::string& text, const std::string& source_name, const GeoJsonOptions& options = {});

// Writes a field as GeoJSON: in WGS84 when it has an origin, else in the local
// frame (rowpilot.frame = "local"). parse_field_geojson reads it back.
[[nodiscard]] std::string to_geojson(const Field& field);

// Files larger than this are refused before parsing.
inline constexpr std::uintmax_t kMaxFieldFileBytes = 256ull << 20;

// Reads a whole text file with the size limit above; errors name the path.
[[nodiscard]] std::string read_text_file(const std::filesystem::path& path, const char* what);

}  // namespace rowpilot::maps
