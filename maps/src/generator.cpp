#include "rowpilot/maps/generator.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot::maps {
namespace {

// The first row: straight along +x, or an arc of radius 1/curvature turning
// left (right for negative curvature), sampled every 0.5 m.
Polyline reference_row(double length_m, double curvature) {
  Polyline line;
  if (std::abs(curvature) < 1e-9) return Polyline{{0.0, 0.0}, {length_m, 0.0}};
  const int n = std::max(2, static_cast<int>(std::ceil(length_m / 0.5)) + 1);
  for (int k = 0; k < n; ++k) {
    const double s = length_m * k / (n - 1);
    if (std::abs(curvature) < 1e-9) {
      line.push_back({s, 0.0});
    } else {
      const double a = s * curvature;
      line.push_back({std::sin(a) / curvature, (1.0 - std::cos(a)) / curvature});
    }
  }
  return line;
}

Polyline extend(const Polyline& line, double by_m) {
  Polyline out = line;
  const Vec2 t0 = vertex_tangent(line, 0), t1 = vertex_tangent(line, line.size() - 1);
  out.insert(out.begin(), to_point(to_vec(line.front()) - t0 * by_m));
  out.push_back(to_point(to_vec(line.back()) + t1 * by_m));
  return out;
}

// The stretch of a polyline between arc lengths s0 < s1.
Polyline sub_line(const Polyline& line, double s0, double s1) {
  Polyline out{to_point(sample_at(line, s0).point)};
  double s = 0.0;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    s += (to_vec(line[i + 1]) - to_vec(line[i])).norm();
    if (s > s0 && s < s1) out.push_back(line[i + 1]);
  }
  out.push_back(to_point(sample_at(line, s1).point));
  return out;
}

}  // namespace

namespace {

void check_spec(const SyntheticFieldSpec& s) {
  if (s.rows < 1 || s.rows > 500) throw_bad_input("rows must be in [1, 500]");
  if (!(s.spacing_m > 0.3 && s.spacing_m <= 20.0)) throw_bad_input("the row spacing must be in (0.3, 20] m");
  if (!(s.length_m >= 2.0 && s.length_m <= 1000.0)) throw_bad_input("the row length must be in [2, 1000] m");
  if (!(s.headland_m >= 0.0 && s.headland_m <= 50.0)) throw_bad_input("the headland must be in [0, 50] m");
  if (!(s.gap_fraction >= 0.0 && s.gap_fraction < 0.9)) throw_bad_input("the gap fraction must be in [0, 0.9)");
  if (s.obstacles < 0 || s.obstacles > 200) throw_bad_input("obstacles must be in [0, 200]");
  if (s.holes < 0 || s.holes > 10) throw_bad_input("holes must be in [0, 10]");
  if (!(s.stagger_m >= 0.0 && s.stagger_m <= 0.45 * s.length_m)) throw_bad_input("the stagger must be in [0, 0.45 * length] m");
  if (!(s.row_width_m >= 0.0 && s.row_width_m < s.spacing_m && s.row_width_m <= kMaxRowWidthM)) {
    throw_bad_input("the row width must be below the spacing and at most " + fixed(kMaxRowWidthM, 0) + " m");
  }
  if (!(s.row_height_m >= 0.0 && s.row_height_m <= 100.0)) throw_bad_input("the row height must be in [0, 100] m");
  // The boundary's inner edge lies (rows - 1 + 0.5) spacings and a headland to
  // the left of the first row: its radius must stay positive, and the arc may
  // not turn past a half circle.
  const double span = (s.rows - 0.5) * s.spacing_m + s.headland_m;
  if (!std::isfinite(s.curvature_per_m) || std::abs(s.curvature_per_m) * span >= 0.9) {
    throw_bad_input("curvature: |K| * ((rows - 0.5) * spacing + headland) must stay below 0.9 so the inner edge keeps a radius");
  }
  if (std::abs(s.curvature_per_m) * (s.length_m + 2.0 * s.headland_m) >= 0.9 * kPi) {
    throw_bad_input("curvature: the rows would turn through more than 160 degrees; shorten the rows or reduce the curvature");
  }
  const double width = s.rows * s.spacing_m + 2.0 * s.headland_m, depth = s.length_m + 2.0 * s.headland_m;
  if (width * depth > kMaxGeneratedAreaM2) {
    throw_bad_input("the field would cover " + fixed(width, 0) + " x " + fixed(depth, 0) + " m; at most 1 km2 (the planner's 0.1 m grid " +
                    "of it holds 10^8 cells): fewer or shorter rows, or a smaller headland");
  }
}

// The seeded draws of one generated field, in the order the field takes them.
class Draws {
 public:
  explicit Draws(std::uint64_t seed) : rng_(seed) {}
  double unit() { return unit_(rng_); }
  std::uint64_t bits() { return rng_(); }

 private:
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> unit_{0.0, 1.0};
};

// The outer rows pushed out by the headland, extended beyond the row ends;
// `right` is the edge beside the first row (the entrance is at its start).
struct SyntheticBoundary {
  Polygon boundary;
  Polyline right;
};
SyntheticBoundary synthetic_boundary(const Polyline& ref, const SyntheticFieldSpec& s) {
  const double side = 0.5 * s.spacing_m + s.headland_m;
  SyntheticBoundary b;
  b.right = extend(offset_polyline(ref, -side), s.headland_m);
  const Polyline left = extend(offset_polyline(ref, (s.rows - 1) * s.spacing_m + side), s.headland_m);
  for (const Point& p : b.right) b.boundary.outer().push_back(p);
  for (auto it = left.rbegin(); it != left.rend(); ++it) b.boundary.outer().push_back(*it);
  b.boundary.outer().push_back(b.boundary.outer().front());
  bg::correct(b.boundary);
  return b;
}

// Holes inside the planted area, each clear of the outer edge and of the
// others by more than two headlands, so the headland rings around them and
// along the boundary do not merge.
std::vector<Polygon> place_holes(const Polyline& ref, const Polygon& boundary, const SyntheticFieldSpec& s, Draws& draw) {
  std::vector<Polygon> holes;
  const double planted_width = (s.rows - 1) * s.spacing_m;
  const double max_radius = std::max(1.0, std::min(6.0, 0.15 * std::min(s.length_m, planted_width + s.spacing_m)));
  for (int h = 0; h < s.holes; ++h) {
    for (int attempt = 0; attempt < 50; ++attempt) {
      const double lateral = (0.1 + 0.8 * draw.unit()) * planted_width;
      const double along = (0.2 + 0.6 * draw.unit()) * s.length_m;
      const double radius = 1.0 + (max_radius - 1.0) * draw.unit();
      const Polygon hole = circle(sample_at(offset_polyline(ref, lateral), along).point, radius, 20);
      const bool inside = bg::within(buffer(hole, s.headland_m + 1.0), boundary);
      const bool apart =
          std::all_of(holes.begin(), holes.end(), [&](const Polygon& o) { return bg::distance(hole, o) > 2.0 * s.headland_m + 1.0; });
      if (inside && apart) {
        holes.push_back(hole);
        break;
      }
    }
  }
  return holes;
}

// The rows: parallel copies of the reference, staggered, cut around the
// holes' headlands (a row split in two gets ids row-k.1, row-k.2).
std::vector<Row> synthetic_rows(const Polyline& ref, const MultiPolygon& hole_headlands, const SyntheticFieldSpec& s, Draws& draw) {
  std::vector<Row> rows;
  for (int k = 0; k < s.rows; ++k) {
    Polyline line = offset_polyline(ref, k * s.spacing_m);
    if (s.stagger_m > 0.0) {
      // Staggered ends: each end moved inwards by up to stagger_m.
      const double len = length_m(line);
      const double a = draw.unit() * s.stagger_m, b = draw.unit() * s.stagger_m;
      line = sub_line(line, a, len - b);
    }
    MultiPolyline pieces;
    if (hole_headlands.empty()) {
      pieces.push_back(line);
    } else {
      bg::difference(line, hole_headlands, pieces);
    }
    std::vector<Polyline> kept;
    for (Polyline& piece : pieces) {
      if (piece.size() >= 2 && length_m(piece) >= 1.0) kept.push_back(std::move(piece));
    }
    for (std::size_t p = 0; p < kept.size(); ++p) {
      Row r;
      r.id = "row-" + std::to_string(k + 1) + (kept.size() > 1 ? "." + std::to_string(p + 1) : "");
      r.line = std::move(kept[p]);
      r.width_m = s.row_width_m;
      r.height_m = s.row_height_m;
      rows.push_back(std::move(r));
    }
  }
  return rows;
}

// Obstacles in turn on a row (blocking the lanes beside it where they are
// narrow), in the middle of a lane (cutting it) and in the headland beyond
// the row ends.
std::vector<Obstacle> synthetic_obstacles(const Polyline& ref, const std::vector<Row>& rows, const SyntheticFieldSpec& s, Draws& draw) {
  std::vector<Obstacle> out;
  for (int k = 0; k < s.obstacles && !rows.empty(); ++k) {
    Obstacle o;
    o.id = "obstacle-" + std::to_string(k + 1);
    o.height_m = 1.0 + draw.unit();
    const double radius = 0.3 + 0.4 * draw.unit();
    Vec2 centre;
    switch (k % 3) {
      case 0: {
        const Row& r = rows[static_cast<std::size_t>(draw.bits() % rows.size())];
        centre = sample_at(r.line, (0.2 + 0.6 * draw.unit()) * length_m(r.line)).point;
        break;
      }
      case 1: {
        const double lateral = (std::floor(draw.unit() * s.rows) - 0.5) * s.spacing_m;
        centre = sample_at(offset_polyline(ref, lateral), (0.2 + 0.6 * draw.unit()) * s.length_m).point;
        break;
      }
      default: {
        const bool far_end = draw.unit() < 0.5;
        const double lateral = draw.unit() * (s.rows - 1) * s.spacing_m;
        const Polyline across = offset_polyline(ref, lateral);
        const PolylineSample end = sample_at(across, far_end ? s.length_m : 0.0);
        centre = end.point + end.tangent * ((far_end ? 1.0 : -1.0) * 0.5 * s.headland_m);
        break;
      }
    }
    o.shape = circle(centre, radius);
    out.push_back(std::move(o));
  }
  return out;
}

}  // namespace

Field generate_field(const SyntheticFieldSpec& s) {
  check_spec(s);
  Draws draw(s.seed);
  Field f;
  f.name = "generated";
  const Polyline ref = reference_row(s.length_m, s.curvature_per_m);
  SyntheticBoundary outline = synthetic_boundary(ref, s);
  const std::vector<Polygon> holes = place_holes(ref, outline.boundary, s, draw);
  for (const Polygon& hole : holes) {
    Polygon::ring_type ring = hole.outer();
    std::reverse(ring.begin(), ring.end());  // holes run clockwise
    outline.boundary.inners().push_back(ring);
  }
  bg::correct(outline.boundary);
  f.boundary = outline.boundary;
  f.entrances.push_back(to_vec(outline.right.front()) + vertex_tangent(outline.right, 0) * 1.0);
  MultiPolygon hole_headlands;
  for (const Polygon& hole : holes) {
    MultiPolygon grown = buffer(hole, s.headland_m), merged;
    bg::union_(hole_headlands, grown, merged);
    hole_headlands = std::move(merged);
  }
  f.rows = synthetic_rows(ref, hole_headlands, s, draw);
  // Missing plants: one gap per row of the requested share, at a random place.
  for (Row& r : f.rows) {
    if (s.gap_fraction <= 0.0) break;
    const double len = length_m(r.line), gap = s.gap_fraction * len;
    const double start = draw.unit() * (len - gap);
    r.missing.push_back({start, start + gap});
  }
  f.obstacles = synthetic_obstacles(ref, f.rows, s, draw);
  if (s.wgs84_origin) f.origin = s.wgs84_origin;
  validate(f);
  return f;
}

namespace {

// Rows across `area` parallel to unit direction d, spacing apart, the first
// half a spacing inside the area's edge.
std::vector<Polyline> sweep(const MultiPolygon& area, Vec2 d, double spacing, double min_len) {
  const Vec2 n{-d.y, d.x};
  double lo = INFINITY, hi = -INFINITY, a_lo = INFINITY, a_hi = -INFINITY;
  for (const Polygon& p : area) {
    for (const Point& q : p.outer()) {
      lo = std::min(lo, n.dot(to_vec(q)));
      hi = std::max(hi, n.dot(to_vec(q)));
      a_lo = std::min(a_lo, d.dot(to_vec(q)));
      a_hi = std::max(a_hi, d.dot(to_vec(q)));
    }
  }
  std::vector<Polyline> rows;
  if (!(hi > lo)) return rows;
  const double first = lo + 0.5 * spacing;
  for (double c = first; c <= hi; c += spacing) {
    const Polyline line{to_point(d * (a_lo - 1.0) + n * c), to_point(d * (a_hi + 1.0) + n * c)};
    MultiPolyline pieces;
    bg::intersection(line, area, pieces);
    for (Polyline& piece : pieces) {
      if (piece.size() >= 2 && length_m(piece) >= min_len) {
        if ((to_vec(piece.back()) - to_vec(piece.front())).dot(d) < 0.0) std::reverse(piece.begin(), piece.end());
        rows.push_back(std::move(piece));
      }
    }
  }
  return rows;
}

// Rows as parallel copies of a reference line (straight or curved) at whole
// multiples of the spacing, each clipped to the area. The reference is first
// extended along its end tangents past the area, as terminals extend AB lines.
std::vector<Polyline> offsets_of(const MultiPolygon& area, const Polyline& reference, double spacing, double min_len) {
  const Box box = bg::return_envelope<Box>(area);
  const double diag = (to_vec(box.max_corner()) - to_vec(box.min_corner())).norm();
  // The reference must lie near the field: within ten field diagonals (and 10 km).
  const double away = bg::distance(reference, box);
  if (!(away <= std::min(10.0 * diag + 100.0, 1e4))) {
    throw_bad_input("the reference line lies " + fixed(away, 0) + " m from the field");
  }
  const double reach =
      diag + (to_vec(box.min_corner()) - to_vec(reference.front())).norm() + (to_vec(box.min_corner()) - to_vec(reference.back())).norm();
  if (!(reach / spacing <= 1e5)) throw_bad_input("the reference line is too long for the spacing");
  Polyline base = reference;
  const Vec2 t0 = vertex_tangent(reference, 0), t1 = vertex_tangent(reference, reference.size() - 1);
  base.insert(base.begin(), to_point(to_vec(reference.front()) - t0 * reach));
  base.push_back(to_point(to_vec(reference.back()) + t1 * reach));
  const int k_max = static_cast<int>(std::ceil(reach / spacing));
  std::vector<std::pair<int, Polyline>> found;
  for (int k = -k_max; k <= k_max; ++k) {
    MultiPolyline pieces;
    bg::intersection(offset_polyline(base, k * spacing), area, pieces);
    for (Polyline& piece : pieces) {
      if (piece.size() >= 2 && length_m(piece) >= min_len) found.emplace_back(k, std::move(piece));
    }
  }
  std::vector<Polyline> rows;
  rows.reserve(found.size());
  for (auto& [k, piece] : found) rows.push_back(std::move(piece));
  return rows;
}

}  // namespace

namespace {

void check_fill(const FillSpec& s) {
  if (!(s.spacing_m > 0.1 && s.spacing_m <= 50.0)) throw_bad_input("the row spacing must be in (0.1, 50] m");
  if (!(s.headland_m >= 0.0 && s.headland_m <= 1000.0)) throw_bad_input("the headland must be in [0, 1000] m");
  if (!(s.row_width_m >= 0.0 && s.row_width_m < s.spacing_m && s.row_width_m <= kMaxRowWidthM)) {
    throw_bad_input("the row width must be below the spacing and at most " + fixed(kMaxRowWidthM, 0) + " m");
  }
  if (!(s.row_height_m >= 0.0 && s.row_height_m <= 100.0)) throw_bad_input("the row height must be in [0, 100] m");
  if (s.heading == RowHeading::reference) {
    for (const Point& p : s.reference_line) {
      if (!std::isfinite(p.x()) || !std::isfinite(p.y())) throw_bad_input("the reference line has a non-finite point");
    }
    if (s.reference_line.size() < 2 || !(length_m(s.reference_line) > 0.0)) throw_bad_input("the reference line needs two distinct points");
  }
}

// Where rows may go: the boundary shrunk by the headland, less obstacles and
// no-go zones with half a spacing around them.
MultiPolygon plantable_area(const Field& input, const FillSpec& s) {
  MultiPolygon area = s.headland_m > 0.0 ? buffer(input.boundary, -s.headland_m) : MultiPolygon{input.boundary};
  const auto cut_out = [&](const Polygon& shape) {
    MultiPolygon cut;
    bg::difference(area, buffer(shape, 0.5 * s.spacing_m), cut);
    area = std::move(cut);
  };
  for (const Obstacle& o : input.obstacles) cut_out(o.shape);
  for (const NoGoZone& z : input.no_go) cut_out(z.shape);
  if (area.empty()) throw_infeasible("the headland of " + fixed(s.headland_m, 1) + " m leaves no room for rows");
  return area;
}

struct ChosenHeading {
  double heading_rad = 0.0;
  std::string why;
};

// The row direction the spec asks for (a reference line's rows follow the line instead).
ChosenHeading row_heading(const Field& input, const MultiPolygon& area, const FillSpec& s) {
  ChosenHeading c{s.heading_rad, ""};
  switch (s.heading) {
    case RowHeading::given:
      c.why = "given";
      break;
    case RowHeading::reference: {
      const Vec2 ab = to_vec(s.reference_line.back()) - to_vec(s.reference_line.front());
      c.heading_rad = direction_of(ab.y, ab.x);
      c.why = "parallel to the reference line";
      break;
    }
    case RowHeading::longest_edge: {
      double best = -1.0;
      const auto& ring = input.boundary.outer();
      for (std::size_t i = 0; i + 1 < ring.size(); ++i) {
        const Vec2 e = to_vec(ring[i + 1]) - to_vec(ring[i]);
        if (e.norm() > best) {
          best = e.norm();
          c.heading_rad = direction_of(e.y, e.x);
        }
      }
      c.why = "along the longest boundary edge (" + fixed(best, 1) + " m)";
      break;
    }
    case RowHeading::min_rows: {
      // Whole degrees over a half turn: the count of rows (pieces), ties to the longer total.
      std::size_t best = SIZE_MAX;
      double best_len = 0.0;
      for (int deg = 0; deg < 180; ++deg) {
        const double h = deg_to_rad(deg);
        const auto rows = sweep(area, {std::cos(h), std::sin(h)}, s.spacing_m, s.min_row_length_m);
        double len = 0.0;
        for (const Polyline& r : rows) len += length_m(r);
        if (!rows.empty() && (rows.size() < best || (rows.size() == best && len > best_len))) {
          best = rows.size();
          best_len = len;
          c.heading_rad = h;
        }
      }
      c.why = "that needs the fewest rows";
      break;
    }
  }
  c.heading_rad = wrap_to_pi(c.heading_rad);
  return c;
}

}  // namespace

Field fill_with_rows(const Field& input, const FillSpec& s) {
  check_fill(s);
  const MultiPolygon area = plantable_area(input, s);
  const ChosenHeading heading = row_heading(input, area, s);
  const auto rows = s.heading == RowHeading::reference
                        ? offsets_of(area, s.reference_line, s.spacing_m, s.min_row_length_m)
                        : sweep(area, {std::cos(heading.heading_rad), std::sin(heading.heading_rad)}, s.spacing_m, s.min_row_length_m);
  if (rows.empty()) throw_infeasible("no row of at least " + fixed(s.min_row_length_m, 1) + " m fits the boundary");
  Field f = input;
  f.rows.clear();
  for (std::size_t k = 0; k < rows.size(); ++k) {
    Row r;
    r.id = "row-" + std::to_string(k + 1);
    r.line = rows[k];
    r.width_m = s.row_width_m;
    r.height_m = s.row_height_m;
    f.rows.push_back(std::move(r));
  }
  f.notes.push_back("rows generated at heading " + fixed(rad_to_deg(heading.heading_rad), 1) + " deg (counter-clockwise from east), " +
                    heading.why + ": " + std::to_string(rows.size()) + " rows, spacing " + fixed(s.spacing_m, 2) + " m, headland " +
                    fixed(s.headland_m, 1) + " m");
  validate(f);
  return f;
}

}  // namespace rowpilot::maps
