#pragma once
// A field in the local east-north-up frame (metres): boundary with holes, crop
// rows, obstacles, no-go zones and entrances. Loaders (geojson.hpp, ...) fill
// it; lanes.hpp derives what the robot drives.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rowpilot/maps/geometry.hpp"

namespace rowpilot::maps {

// WGS84 point the local frame is anchored at (east-north-up tangent plane).
struct GeoOrigin {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double alt_m = 0.0;
};

// Widest canopy a row may have, m (loaders and generators share it).
inline constexpr double kMaxRowWidthM = 20.0;
// Largest local coordinate a loader accepts, m: about the Earth's quadrant.
// Beyond it Boost.Geometry's integer rescaling overflows.
inline constexpr double kMaxCoordinateM = 1e7;

struct Row {
  std::string id;
  Polyline line;          // the plant line, ENU metres
  double width_m = 0.0;   // canopy width across the row
  double height_m = 0.0;  // canopy height; 0 = unknown
  std::string block;      // the block (group of parallel rows) it belongs to, if given
  // Stretches with missing plants, as [from, to] arc lengths along the line, m.
  // The row still bounds its lanes there.
  std::vector<std::pair<double, double>> missing;
  // The canopy's measured outline (an AGRIDS under-vine polygon, a "canopy"
  // feature), when the file gives one; width_m is then its mean width.
  std::optional<Polygon> outline;
};

// The canopy of a row: its outline when it has one; otherwise every point
// within width_m / 2 of its plant line, so that it reaches half its width
// past the first and last plant (round ends, as a plant's canopy is round).
// Stretches with missing plants are part of it: the row still blocks there
// (posts and wires stay where plants are missing). As polygons that contain
// the true shape to within 1 mm.
[[nodiscard]] MultiPolygon canopy(const Row& row);
// Distance from p to a row's canopy (negative inside), m.
[[nodiscard]] double canopy_distance_m(const Row& row, Vec2 p);

// A block of rows as a mapping tool draws it (AGRIDS blocks): its outline and name.
struct Block {
  std::string id;
  std::string name;
  Polygon shape;
};

// A line a mapping tool gives along the middle of an aisle between two rows
// (AGRIDS mid-row lines): not driven as such, but the lanes rowpilot derives
// are checked against it (maps::check_mid_row_lines).
struct MidRowLine {
  std::string id;
  Polyline line;
};

struct Obstacle {
  std::string id;
  Polygon shape;
  double height_m = 0.0;  // 0 = unknown, treated as blocking at any clearance
  // What it is, where the file says: "anchor post", "anchor wire",
  // "facility", or empty for an obstacle of no stated kind.
  std::string kind;
  std::string row;  // the row it belongs to (an anchor's), if the file says
};

// An anchor post or anchor wire (kind "anchor post" or "anchor wire").
[[nodiscard]] bool is_anchor(const Obstacle& obstacle) noexcept;

// An obstacle as messages name it: "obstacle 'post-3'", "anchor wire of row
// 'pn-v1' ('<id>')".
[[nodiscard]] std::string describe(const Obstacle& obstacle);

struct NoGoZone {
  std::string id;
  Polygon shape;
};

// A guidance line set on a tractor terminal (ISO 11783 GPN) or in a field
// file: the reference rows can be planted or driven parallel to.
struct GuidanceLine {
  std::string name;
  std::string pattern;  // "AB", "A+", "curve", "pivot", "spiral"
  Polyline line;        // A+ lines are A plus a point 100 m along the heading
};

struct Field {
  std::string name;
  Polygon boundary;  // outer ring CCW, holes CW
  // True when the file had no boundary and it was derived from its features
  // (their convex hull grown by the headland depth).
  bool boundary_derived = false;
  std::vector<Row> rows;
  std::vector<Obstacle> obstacles;
  std::vector<NoGoZone> no_go;
  std::vector<Vec2> entrances;
  std::vector<GuidanceLine> guidance;
  std::vector<Block> blocks;
  std::vector<MidRowLine> mid_row_lines;
  std::optional<GeoOrigin> origin;          // set for fields read from WGS84
  std::optional<std::string> octomap_path;  // 3-D canopy, relative to the field file
  // What the loader assumed or ignored, for the user to read (map info prints it).
  std::vector<std::string> notes;
};

// Structural checks on a field in memory (closed, simple boundary; finite
// coordinates; rows inside the boundary and not overlapping). Throws
// rowpilot::Error (bad_input) naming the feature.
void validate(const Field& field);

}  // namespace rowpilot::maps
