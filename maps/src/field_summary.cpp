#include "rowpilot/maps/field_summary.hpp"

#include <algorithm>

#include "rowpilot/core/format.hpp"
#include "rowpilot/maps/geometry.hpp"

namespace rowpilot::maps {
namespace {

Spread spread_of(std::vector<double> v) {
  if (v.empty()) return {};
  std::sort(v.begin(), v.end());
  return {v.front(), v[v.size() / 2], v.back()};
}

MidRowCoverage coverage_of(std::vector<MidRowCheck> lines, std::vector<std::string>& notes) {
  MidRowCoverage c;
  double length = 0.0, covered = 0.0;
  for (const MidRowCheck& m : lines) {
    length += m.length_m;
    covered += m.covered_m;
    if (m.deviation_m >= c.worst_m) c.worst_m = m.deviation_m, c.worst_id = m.id;
    if (m.covered_m < 0.9 * m.length_m) {
      notes.push_back("mid-row line '" + m.id + "': a lane runs beside " + fixed(m.covered_m, 1) + " m of its " + fixed(m.length_m, 1) +
                      " m; the lane nearest its middle, " + m.nearest_lane + ", is " + fixed(m.nearest_m, 2) +
                      " m from it (rows more than 1.6 spacings apart get an edge lane each instead of one between them; lanes "
                      "end where the footprint is not free, as the notes above say)");
    }
  }
  c.covered_pct = length > 0.0 ? 100.0 * covered / length : 0.0;
  c.lines = std::move(lines);
  return c;
}

}  // namespace

FieldSummary summarize(const Field& field, const FieldLayout* layout) {
  FieldSummary s;
  s.area_m2 = bg::area(field.boundary);
  s.boundary_vertices = field.boundary.outer().empty() ? 0 : field.boundary.outer().size() - 1;
  s.boundary_holes = field.boundary.inners().size();
  s.bbox = bg::return_envelope<Box>(field.boundary);
  s.rows = field.rows.size();
  std::vector<double> lengths;
  for (const Row& r : field.rows) lengths.push_back(length_m(r.line));
  s.row_length_m = spread_of(std::move(lengths));
  s.obstacles = field.obstacles.size();
  s.no_go_zones = field.no_go.size();
  s.entrances = field.entrances.size();
  s.notes = field.notes;
  if (layout == nullptr) return s;

  s.notes.insert(s.notes.end(), layout->notes.begin(), layout->notes.end());
  LayoutSummary l;
  l.median_row_spacing_m = layout->median_spacing_m;
  l.headland_area_m2 = bg::area(layout->headland);
  for (const Lane& lane : layout->lanes) {
    (lane.kind == LaneKind::between_rows ? l.between_lanes : lane.kind == LaneKind::edge ? l.edge_lanes : l.straddle_lanes) += 1;
  }
  if (!field.mid_row_lines.empty()) l.mid_row = coverage_of(check_mid_row_lines(field, *layout), s.notes);
  s.layout = std::move(l);
  return s;
}

}  // namespace rowpilot::maps
