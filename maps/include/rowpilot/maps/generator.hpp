#pragma once
// Fields made rather than loaded: synthetic test fields, and real boundaries
// filled with rows (the swath generation of Fields2Cover, for plantings).

#include <cstdint>
#include <optional>

#include "rowpilot/maps/field.hpp"

namespace rowpilot::maps {

struct SyntheticFieldSpec {
  int rows = 10;                 // [1, 500]
  double spacing_m = 2.5;        // (0.3, 20]
  double length_m = 50.0;        // [2, 1000]
  double curvature_per_m = 0.0;  // of the first row; the others are concentric (left is +)
  double headland_m = 8.0;       // [0, 50]: boundary distance beyond the row ends, beside the outer rows and around holes
  double gap_fraction = 0.0;     // [0, 0.9): share of each row with missing plants (row property missing_m)
  // [0, 200]: posts and trees (circles of radius 0.3-0.7 m) in turn on a
  // row, in the middle of a lane (cutting it) and in a headland.
  int obstacles = 0;
  // [0, 10]: holes in the boundary (ponds, power pylons) inside the planted
  // area, rows cut around each at the headland distance.
  int holes = 0;
  // [0, 0.45 * length]: each row end is moved inwards by a random amount up to this.
  double stagger_m = 0.0;
  std::uint64_t seed = 1;
  double row_width_m = 0.5;               // [0, spacing), at most 20 m
  double row_height_m = 1.2;              // [0, 100]; 0 = unknown
  std::optional<GeoOrigin> wgs84_origin;  // anchor the field here (written as WGS84)
};

// Largest area a generated field may cover, m^2 (1 km^2: the planner's 0.1 m
// grid of it holds 10^8 cells, its limit).
inline constexpr double kMaxGeneratedAreaM2 = 1e6;

// Rows run east from the origin, row k at k * spacing to the north (curving
// left for positive curvature). Deterministic per seed. Throws rowpilot::Error
// (bad_input) for a spec outside the bounds above.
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
  double row_height_m = 0.0;  // [0, 100]; 0 = unknown
  double min_row_length_m = 2.0;
};

// The field's boundary, obstacles and no-go zones, with rows filling the
// boundary shrunk by the headland (cut around obstacles). A note records the
// heading chosen. Throws rowpilot::Error (infeasible) when no row fits.
[[nodiscard]] Field fill_with_rows(const Field& field, const FillSpec& spec);

}  // namespace rowpilot::maps
