#pragma once
// Fields made rather than loaded: synthetic test fields, and real boundaries
// filled with rows (the swath generation of Fields2Cover, for plantings).

#include <cstdint>
#include <optional>

#include "rowpilot/maps/field.hpp"

namespace rowpilot::maps {

struct SyntheticFieldSpec {
  int rows = 10;
  double spacing_m = 2.5;
  double length_m = 50.0;
  double curvature_per_m = 0.0;  // of the first row; the others are concentric (left is +)
  double headland_m = 8.0;       // boundary distance beyond the row ends and beside the outer rows
  double gap_fraction = 0.0;     // share of each row with missing plants (row property missing_m)
  int obstacles = 0;             // circles, half in rows (cutting lanes), half in the headland
  std::uint64_t seed = 1;
  double row_width_m = 0.5;
  double row_height_m = 1.2;
  std::optional<GeoOrigin> wgs84_origin;  // anchor the field here (written as WGS84)
};

// Rows run east from the origin, row k at k * spacing to the north (curving
// left for positive curvature). Deterministic per seed. Throws rowpilot::Error
// (bad_input) for an impossible spec.
[[nodiscard]] Field generate_field(const SyntheticFieldSpec& spec);

enum class RowHeading {
  given,         // heading_rad
  reference,     // parallel to a reference (AB line or curve): one row on it, the others offset from it
  longest_edge,  // parallel to the longest boundary edge
  min_rows,      // the direction that needs the fewest rows (Fields2Cover's NSwath objective)
};

struct FillSpec {
  double spacing_m = 2.5;
  double headland_m = 8.0;  // rows end this far inside the boundary
  RowHeading heading = RowHeading::min_rows;
  double heading_rad = 0.0;  // row direction, counter-clockwise from east
  Polyline reference_line;   // field frame, for RowHeading::reference (2 points: an AB line)
  double row_width_m = 0.5;
  double min_row_length_m = 2.0;
};

// The field's boundary, obstacles and no-go zones, with rows filling the
// boundary shrunk by the headland (cut around obstacles). A note records the
// heading chosen. Throws rowpilot::Error (infeasible) when no row fits.
[[nodiscard]] Field fill_with_rows(const Field& field, const FillSpec& spec);

}  // namespace rowpilot::maps
