#include "rowpilot/maps/lanes.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"

namespace rowpilot::maps {

std::optional<LanePlacement> parse_lane_placement(std::string_view name) noexcept {
  if (name == "between") return LanePlacement::between;
  if (name == "straddle") return LanePlacement::straddle;
  if (name == "auto") return LanePlacement::automatic;
  return std::nullopt;
}
namespace {

// Rows whose directions differ by less than this are one family of parallel rows.
constexpr double kParallelTolRad = 20.0 * kPi / 180.0;
// A neighbour further away than this multiple of the family's median spacing
// is across a gap (a track, another block), not the next row.
constexpr double kMaxGapFactor = 1.6;

struct RowInfo {
  const Row* row = nullptr;
  Polyline line;    // oriented along its family's direction, resampled: where lanes are sampled
  Polyline coarse;  // the same orientation at the file's vertices: what samples are projected onto
  Vec2 dir;
  Box box;
  int family = -1;
  double length = 0.0;
};

Vec2 chord_direction(const Polyline& l) {
  const Vec2 d = to_vec(l.back()) - to_vec(l.front());
  const double n = d.norm();
  return n > 0.0 ? d * (1.0 / n) : Vec2{1.0, 0.0};
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Cascaded union: pairwise, so that n bands cost n log n, not n^2.
MultiPolygon union_all(std::vector<MultiPolygon> parts) {
  if (parts.empty()) return {};
  while (parts.size() > 1) {
    std::vector<MultiPolygon> next;
    for (std::size_t i = 0; i + 1 < parts.size(); i += 2) {
      MultiPolygon u;
      bg::union_(parts[i], parts[i + 1], u);
      next.push_back(std::move(u));
    }
    if (parts.size() % 2 == 1) next.push_back(std::move(parts.back()));
    parts = std::move(next);
  }
  return parts.front();
}

// Distance from p along unit direction t to the boundary (its outer ring or a hole).
double ray_to_boundary(const Polygon& boundary, Vec2 p, Vec2 t) {
  Polyline ray{to_point(p), to_point(p + t * 1e5)};
  double best = INFINITY;
  const auto hit = [&](const Polyline& ring) {
    std::vector<Point> hits;
    bg::intersection(ray, ring, hits);
    for (const Point& h : hits) best = std::min(best, (to_vec(h) - p).norm());
  };
  hit(ring_line(boundary.outer()));
  for (const auto& hole : boundary.inners()) hit(ring_line(hole));
  return std::isfinite(best) ? best : 0.0;
}

// Whether p lies beside polyline b at its projection q: inside b's extent, or
// at one of b's ends but square to it (rows of equal length end side by side).
bool beside_at(const Polyline& b, double b_length, const Projection& q, Vec2 p) {
  constexpr double kEndTol = 1e-6;
  if (q.s_m > kEndTol && q.s_m < b_length - kEndTol) return true;
  if (q.distance_m <= 0.0) return false;
  const Vec2 t = q.s_m <= kEndTol ? vertex_tangent(b, 0) : vertex_tangent(b, b.size() - 1);
  return std::abs(t.dot(p - q.point)) / q.distance_m < 1e-3;
}

class LayoutBuilder {
 public:
  LayoutBuilder(const Field& f, const VehicleProfile& v, const LaneOptions& o) : field_(f), vehicle_(v), opt_(o) {}

  FieldLayout build() {
    prepare_rows();
    find_neighbours();
    FieldLayout out;
    out.median_spacing_m = median(all_spacings_);
    const bool straddle = use_straddle();
    if (straddle) add_straddle_lanes();
    else add_between_lanes();
    out.lanes = clip_and_finish();
    out.cropped = cropped_area();
    out.headland = headland(out.cropped);
    if (out.lanes.empty() && !field_.rows.empty()) {
      throw_infeasible("no lane is wide enough for the vehicle (footprint " + fixed(vehicle_.geometry.footprint_width_m, 2) +
                       " m wide) and long enough (" + fixed(opt_.min_lane_length_m, 1) + " m)" +
                       (skipped_.empty() ? "" : "; " + skipped_.front()));
    }
    return out;
  }

 private:
  void prepare_rows() {
    // Families of parallel rows, each with the direction of its longest row.
    std::vector<std::size_t> by_length(field_.rows.size());
    std::iota(by_length.begin(), by_length.end(), 0);
    std::sort(by_length.begin(), by_length.end(),
              [&](std::size_t a, std::size_t b) { return length_m(field_.rows[a].line) > length_m(field_.rows[b].line); });
    rows_.resize(field_.rows.size());
    for (std::size_t idx : by_length) {
      RowInfo& r = rows_[idx];
      r.row = &field_.rows[idx];
      r.dir = chord_direction(r.row->line);
      for (std::size_t f = 0; f < family_dirs_.size() && r.family < 0; ++f) {
        if (std::abs(r.dir.cross(family_dirs_[f])) < std::sin(kParallelTolRad)) r.family = static_cast<int>(f);
      }
      if (r.family < 0) {
        r.family = static_cast<int>(family_dirs_.size());
        family_dirs_.push_back(r.dir);
      }
      Polyline line = r.row->line;
      if (r.dir.dot(family_dirs_[static_cast<std::size_t>(r.family)]) < 0.0) {
        std::reverse(line.begin(), line.end());
        r.dir = r.dir * -1.0;
      }
      // Projections go to the row simplified to 5 mm (Douglas-Peucker): a
      // densely sampled row costs as little as its shape needs.
      bg::simplify(line, r.coarse, 0.005);
      if (r.coarse.size() < 2) r.coarse = line;
      r.line = resample(line, opt_.sample_step_m);
      r.length = length_m(r.coarse);  // arc lengths of projections are along coarse
      r.box = bg::return_envelope<Box>(r.line);
    }
    // Median nearest-row distance per family: the row spacing.
    family_spacing_.assign(family_dirs_.size(), 0.0);
    std::vector<std::vector<double>> nearest(family_dirs_.size());
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      const Vec2 mid = sample_at(rows_[i].line, 0.5 * rows_[i].length).point;
      double best = INFINITY;
      for (std::size_t j = 0; j < rows_.size(); ++j) {
        if (j == i || rows_[j].family != rows_[i].family) continue;
        if (bg::distance(to_point(mid), rows_[j].box) >= best) continue;  // cannot be nearer
        const Projection p = project(rows_[j].coarse, mid);
        if (!beside_at(rows_[j].coarse, rows_[j].length, p, mid)) continue;
        best = std::min(best, p.distance_m);
      }
      if (std::isfinite(best)) nearest[static_cast<std::size_t>(rows_[i].family)].push_back(best);
    }
    for (std::size_t f = 0; f < family_dirs_.size(); ++f) {
      family_spacing_[f] = median(nearest[f]);
      all_spacings_.insert(all_spacings_.end(), nearest[f].begin(), nearest[f].end());
    }
  }

  double spacing_of(const RowInfo& r) const {
    const double s = family_spacing_[static_cast<std::size_t>(r.family)];
    return s > 0.0 ? s : std::max(1.0, 2.0 * vehicle_.geometry.footprint_width_m);
  }

  // The left neighbour of each row: the nearest row of its family that lies to
  // its left, beside it, within the gap limit, over at least 20% of its length.
  void find_neighbours() {
    left_.assign(rows_.size(), -1);
    has_right_.assign(rows_.size(), false);
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      const RowInfo& a = rows_[i];
      const double max_gap = kMaxGapFactor * spacing_of(a);
      Box search = a.box;
      bg::expand(search, Point{a.box.min_corner().x() - max_gap, a.box.min_corner().y() - max_gap});
      bg::expand(search, Point{a.box.max_corner().x() + max_gap, a.box.max_corner().y() + max_gap});
      double best = INFINITY;
      for (std::size_t j = 0; j < rows_.size(); ++j) {
        const RowInfo& b = rows_[j];
        if (j == i || b.family != a.family || !bg::intersects(search, b.box)) continue;
        // Cheap rejection: a row whose nearest point to a's middle is far away is no neighbour.
        if (project(b.coarse, sample_at(a.line, 0.5 * a.length).point).distance_m > 3.0 * max_gap) continue;
        std::size_t beside = 0;
        double sum = 0.0;
        for (std::size_t k = 0; k < a.line.size(); ++k) {
          const Vec2 p = to_vec(a.line[k]);
          const Projection q = project(b.coarse, p);
          const Vec2 t = vertex_tangent(a.line, k);
          if (!beside_at(b.coarse, b.length, q, p) || q.distance_m > max_gap || t.cross(q.point - p) <= 0.0) continue;
          ++beside;
          sum += q.distance_m;
        }
        if (beside < std::max<std::size_t>(2, a.line.size() / 5)) continue;
        const double mean = sum / static_cast<double>(beside);
        if (mean < best) {
          best = mean;
          left_[i] = static_cast<int>(j);
        }
      }
      if (left_[i] >= 0) has_right_[static_cast<std::size_t>(left_[i])] = true;
    }
  }

  bool straddle_fits(const RowInfo& r, bool height_known_required) const {
    const Geometry& g = vehicle_.geometry;
    if (height_known_required && r.row->height_m <= 0.0) return false;
    if (r.row->height_m >= g.ground_clearance_m) return false;
    return straddle_room(r) > 0.0;
  }

  // Lateral room before a wheel touches a canopy: inside (the row under the
  // body) or outside (the neighbouring rows).
  double straddle_room(const RowInfo& r) const {
    const Geometry& g = vehicle_.geometry;
    const double w = r.row->width_m;
    const double inside = 0.5 * g.track_m - 0.5 * g.wheel_width_m - 0.5 * w;
    const double outside = spacing_of(r) - 0.5 * w - 0.5 * g.track_m - 0.5 * g.wheel_width_m;
    return std::min(inside, outside);
  }

  bool use_straddle() const {
    if (rows_.empty()) return false;
    switch (opt_.placement) {
      case LanePlacement::between: return false;
      case LanePlacement::straddle:
        for (const RowInfo& r : rows_) {
          if (!straddle_fits(r, false)) {
            throw_infeasible("row '" + r.row->id + "' cannot be straddled: needs canopy height below ground_clearance_m (" +
                             fixed(vehicle_.geometry.ground_clearance_m, 2) + " m) and the wheels clear of the canopy");
          }
        }
        return true;
      case LanePlacement::automatic:
        return std::all_of(rows_.begin(), rows_.end(), [&](const RowInfo& r) { return straddle_fits(r, true); });
    }
    return false;
  }

  void add_straddle_lanes() {
    for (const RowInfo& r : rows_) {
      Lane lane;
      lane.kind = LaneKind::straddle;
      lane.centre = r.line;
      lane.corridor_half_width_m = straddle_room(r);
      lane.spacing_m = spacing_of(r);
      lane.left_row = lane.right_row = r.row->id;
      push(std::move(lane), r.family);
    }
  }

  void add_between_lanes() {
    const double half_body = 0.5 * vehicle_.geometry.footprint_width_m;
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      const RowInfo& a = rows_[i];
      if (left_[i] >= 0) {
        const RowInfo& b = rows_[static_cast<std::size_t>(left_[i])];
        const double max_gap = kMaxGapFactor * spacing_of(a);
        // Midpoints of the stretches where b runs beside a; a break starts a new lane.
        Polyline current;
        std::vector<double> gaps;
        const auto flush = [&] {
          if (current.size() >= 2) {
            Lane lane;
            lane.kind = LaneKind::between_rows;
            lane.centre = current;
            lane.spacing_m = median(gaps);
            const double clear = *std::min_element(gaps.begin(), gaps.end()) - 0.5 * (a.row->width_m + b.row->width_m);
            lane.corridor_half_width_m = 0.5 * clear - half_body;
            lane.right_row = a.row->id;
            lane.left_row = b.row->id;
            if (lane.corridor_half_width_m > 0.0) push(std::move(lane), a.family);
            else skipped_.push_back("the gap between rows '" + a.row->id + "' and '" + b.row->id + "' is too narrow");
          }
          current.clear();
          gaps.clear();
        };
        for (std::size_t k = 0; k < a.line.size(); ++k) {
          const Vec2 p = to_vec(a.line[k]);
          const Projection q = project(b.coarse, p);
          const Vec2 t = vertex_tangent(a.line, k);
          const bool beside = beside_at(b.coarse, b.length, q, p) && q.distance_m <= max_gap && t.cross(q.point - p) > 0.0;
          if (!beside) {
            flush();
            continue;
          }
          current.push_back(to_point((p + q.point) * 0.5));
          gaps.push_back(q.distance_m);
        }
        flush();
      }
      if (!opt_.edge_lanes) continue;
      // Outermost rows: a lane half a spacing outside, on each free side.
      const double s = spacing_of(a);
      const double corridor = 0.5 * (s - a.row->width_m) - half_body;
      if (corridor <= 0.0) continue;
      for (const double side : {+1.0, -1.0}) {
        const bool free_side = side > 0 ? left_[i] < 0 : !has_right_[i];
        if (!free_side) continue;
        Lane lane;
        lane.kind = LaneKind::edge;
        lane.centre = offset_polyline(a.line, side * 0.5 * s);
        lane.spacing_m = s;
        lane.corridor_half_width_m = corridor;
        (side > 0 ? lane.right_row : lane.left_row) = a.row->id;
        push(std::move(lane), a.family);
      }
    }
  }

  void push(Lane lane, int family) {
    // Centre lines keep their shape to 5 mm with the vertices it needs: cutting
    // them against the field costs per vertex.
    Polyline simple;
    bg::simplify(lane.centre, simple, 0.005);
    if (simple.size() >= 2) lane.centre = std::move(simple);
    lanes_.push_back(std::move(lane));
    lane_family_.push_back(family);
  }

  // Where the body centre may be: inside the boundary (less the margin), clear
  // of obstacles and no-go zones by half the footprint's larger side.
  MultiPolygon drivable() const {
    MultiPolygon area = opt_.boundary_margin_m > 0.0 ? buffer(field_.boundary, -opt_.boundary_margin_m) : MultiPolygon{field_.boundary};
    const double clearance = 0.5 * std::max(vehicle_.geometry.footprint_length_m, vehicle_.geometry.footprint_width_m);
    std::vector<MultiPolygon> blocked;
    for (const Obstacle& o : field_.obstacles) blocked.push_back(buffer(o.shape, clearance));
    for (const NoGoZone& z : field_.no_go) blocked.push_back(buffer(z.shape, clearance));
    if (blocked.empty()) return area;
    MultiPolygon out;
    bg::difference(area, union_all(std::move(blocked)), out);
    return out;
  }

  std::vector<Lane> clip_and_finish() {
    const MultiPolygon area = drivable();
    struct Keyed {
      int family;
      double lateral, along;
      Lane lane;
    };
    std::vector<Keyed> pieces;
    for (std::size_t n = 0; n < lanes_.size(); ++n) {
      const Lane& lane = lanes_[n];
      MultiPolyline cut;
      bg::intersection(lane.centre, area, cut);
      const Vec2 dir = chord_direction(lane.centre);
      for (Polyline& piece : cut) {
        if (piece.size() < 2 || length_m(piece) < opt_.min_lane_length_m) continue;
        if (chord_direction(piece).dot(dir) < 0.0) std::reverse(piece.begin(), piece.end());
        Lane p = lane;
        p.centre = std::move(piece);
        const auto family = static_cast<std::size_t>(lane_family_[n]);
        const Vec2 fdir = family_dirs_.empty() ? Vec2{1, 0} : family_dirs_[family];
        const Vec2 mid = sample_at(p.centre, 0.5 * length_m(p.centre)).point;
        pieces.push_back({lane_family_[n], fdir.cross(mid), fdir.dot(mid), std::move(p)});
      }
    }
    // Ordered right to left across each family, then along it.
    // Lateral positions in 5 cm bins, so pieces of one lane sort along it (a
    // tolerance compare would not be a strict weak ordering).
    std::sort(pieces.begin(), pieces.end(), [](const Keyed& a, const Keyed& b) {
      const long la = std::lround(a.lateral / 0.05), lb = std::lround(b.lateral / 0.05);
      return std::tie(a.family, la, a.along) < std::tie(b.family, lb, b.along);
    });
    std::vector<Lane> out;
    for (Keyed& k : pieces) {
      Lane& lane = k.lane;
      const std::size_t n = out.size() + 1;
      lane.id = "lane-" + std::string(n < 10 ? "00" : n < 100 ? "0" : "") + std::to_string(n);
      const Vec2 start = to_vec(lane.centre.front()), end = to_vec(lane.centre.back());
      const Vec2 t_start = sample_at(lane.centre, 0.0).tangent;
      const Vec2 t_end = sample_at(lane.centre, length_m(lane.centre)).tangent;
      lane.headland_depth_start_m = ray_to_boundary(field_.boundary, start, t_start * -1.0);
      lane.headland_depth_end_m = ray_to_boundary(field_.boundary, end, t_end);
      out.push_back(std::move(lane));
    }
    return out;
  }

  MultiPolygon cropped_area() const {
    std::vector<MultiPolygon> bands;
    // Half a spacing and 5 % more: the bands of neighbouring rows then overlap
    // instead of sharing nearly coincident edges, which overlay handles slowly.
    // The simplified lines are used because buffers cost per vertex.
    for (const RowInfo& r : rows_) bands.push_back(band(r.coarse, 0.525 * spacing_of(r)));
    return union_all(std::move(bands));
  }

  MultiPolygon headland(const MultiPolygon& cropped) const {
    MultiPolygon area = opt_.boundary_margin_m > 0.0 ? buffer(field_.boundary, -opt_.boundary_margin_m) : MultiPolygon{field_.boundary};
    std::vector<MultiPolygon> taken{cropped};
    for (const Obstacle& o : field_.obstacles) taken.push_back(MultiPolygon{o.shape});
    for (const NoGoZone& z : field_.no_go) taken.push_back(MultiPolygon{z.shape});
    MultiPolygon out;
    bg::difference(area, union_all(std::move(taken)), out);
    return out;
  }

  const Field& field_;
  const VehicleProfile& vehicle_;
  LaneOptions opt_;
  std::vector<RowInfo> rows_;
  std::vector<Vec2> family_dirs_;
  std::vector<double> family_spacing_;
  std::vector<double> all_spacings_;
  std::vector<int> left_;
  std::vector<bool> has_right_;
  std::vector<Lane> lanes_;
  std::vector<int> lane_family_;
  std::vector<std::string> skipped_;
};

}  // namespace

const char* to_string(LaneKind kind) noexcept {
  switch (kind) {
    case LaneKind::between_rows: return "between";
    case LaneKind::edge: return "edge";
    case LaneKind::straddle: return "straddle";
  }
  return "?";
}

FieldLayout derive_layout(const Field& field, const VehicleProfile& vehicle, const LaneOptions& options) {
  if (!(options.sample_step_m > 0.0) || !(options.min_lane_length_m >= 0.0) || !(options.boundary_margin_m >= 0.0)) {
    throw_bad_input("lane options must be positive");
  }
  return LayoutBuilder(field, vehicle, options).build();
}

}  // namespace rowpilot::maps
