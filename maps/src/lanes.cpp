#include "rowpilot/maps/lanes.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <tuple>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/vehicle_model/capabilities.hpp"

namespace rowpilot::maps {

std::optional<LanePlacement> parse_lane_placement(std::string_view name) noexcept { return value_of(kLanePlacements, name); }

LanePlacement lane_placement_named(std::string_view name, std::string_view what) { return value_named(kLanePlacements, name, what); }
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

// How far a family's reference row is extended beyond its ends, m.
constexpr double kReferenceExtensionM = 1e4;

class LayoutBuilder {
 public:
  LayoutBuilder(const Field& f, const VehicleProfile& v, const LaneOptions& o) : field_(f), vehicle_(v), opt_(o) {}

  FieldLayout build() {
    prepare_rows();
    find_neighbours();
    FieldLayout out;
    out.median_spacing_m = median(all_spacings_);
    if (field_.rows.empty()) {
      throw_infeasible("the field has no rows, so no lanes: fill its boundary with rows first (rowpilot map generate --boundary)");
    }
    const bool straddle = use_straddle();
    if (straddle)
      add_straddle_lanes();
    else
      add_between_lanes();
    // The one collision model: the lanes, the planner and the smoother check
    // the footprint on this grid. Straddled rows do not block the body.
    // Straddled rows do not block the body but do the wheels, as do OctoMap
    // voxels of low crop.
    RasterOptions ro;
    ro.resolution_m = opt_.grid_resolution_m;
    ro.rows_block = !straddle;
    OccupancyGrid grid = rasterize(field_, ro);
    std::optional<OctomapProjection> octomap;
    if (field_.octomap_path) {
      octomap = project_octomap(*field_.octomap_path, vehicle_.geometry.ground_clearance_m, opt_.grid_resolution_m);
      block_tall_cells(grid, *octomap);
      out.octomap =
          OctomapUse{octomap->occupied_leaves, static_cast<std::size_t>(std::count(octomap->tall.begin(), octomap->tall.end(), 1)),
                     static_cast<std::size_t>(std::count(octomap->low.begin(), octomap->low.end(), 1)), opt_.grid_resolution_m};
    }
    out.distance = std::make_shared<const DistanceField>(grid);
    std::vector<const Row*> low_rows;
    if (straddle) {
      for (const Row& r : field_.rows) low_rows.push_back(&r);
    }
    auto low = std::make_shared<const LowCrop>(low_rows, octomap ? &*octomap : nullptr);
    if (!low->empty()) out.low_crop = std::move(low);
    out.clearance_margin_m = opt_.clearance_margin_m;
    out.lanes = cut_and_finish(out.checker(vehicle_.geometry));
    out.cropped = cropped_area();
    out.headland = headland(out.cropped);
    out.notes = std::move(notes_);
    if (out.lanes.empty()) {
      const double need = 2.0 * lateral_reach_m(vehicle_.geometry, opt_.clearance_margin_m, opt_.grid_resolution_m);
      throw_infeasible("no lane is wide enough for the vehicle and long enough (" + fixed(opt_.min_lane_length_m, 1) +
                       " m): the footprint (" + fixed(vehicle_.geometry.footprint_width_m, 2) + " m wide) needs " + fixed(need, 2) +
                       " m clear between canopies on a " + fixed(opt_.grid_resolution_m, 2) + " m grid" +
                       (out.notes.empty() ? "" : "; " + out.notes.front()));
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
      const bool first_of_family = r.family < 0;
      if (first_of_family) {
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
      if (first_of_family) {
        // The family's reference for lateral offsets and stations: its longest
        // row, extended far along its end tangents so that every lane projects inside it.
        Polyline ref = r.coarse;
        const Vec2 t0 = vertex_tangent(ref, 0), t1 = vertex_tangent(ref, ref.size() - 1);
        ref.insert(ref.begin(), to_point(to_vec(ref.front()) - t0 * kReferenceExtensionM));
        ref.push_back(to_point(to_vec(ref.back()) + t1 * kReferenceExtensionM));
        family_refs_.push_back(std::move(ref));
      }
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

  // Whether sample k of row a has row b beside it on its left within the gap limit.
  std::optional<double> left_gap(const RowInfo& a, std::size_t k, const RowInfo& b, double max_gap, Vec2* mid) const {
    const Vec2 p = to_vec(a.line[k]);
    const Projection q = project(b.coarse, p);
    const Vec2 t = vertex_tangent(a.line, k);
    if (!beside_at(b.coarse, b.length, q, p) || q.distance_m > max_gap || t.cross(q.point - p) <= 0.0) return std::nullopt;
    if (mid != nullptr) *mid = (p + q.point) * 0.5;
    return q.distance_m;
  }

  // The left neighbours of each row: rows of its family that lie to its left,
  // beside it, within the gap limit, over at least 20 % of its length or half
  // of theirs (a full row beside a row that a hole splits has two).
  void find_neighbours() {
    left_.assign(rows_.size(), {});
    right_.assign(rows_.size(), {});
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      const RowInfo& a = rows_[i];
      const double max_gap = kMaxGapFactor * spacing_of(a);
      Box search = a.box;
      bg::expand(search, Point{a.box.min_corner().x() - max_gap, a.box.min_corner().y() - max_gap});
      bg::expand(search, Point{a.box.max_corner().x() + max_gap, a.box.max_corner().y() + max_gap});
      for (std::size_t j = 0; j < rows_.size(); ++j) {
        const RowInfo& b = rows_[j];
        if (j == i || b.family != a.family || !bg::intersects(search, b.box)) continue;
        std::size_t beside = 0;
        for (std::size_t k = 0; k < a.line.size(); ++k) beside += left_gap(a, k, b, max_gap, nullptr).has_value();
        const auto b_samples = static_cast<std::size_t>(b.length / opt_.sample_step_m);
        if (beside < 2 || (beside < a.line.size() / 5 && beside < b_samples / 2)) continue;
        left_[i].push_back(static_cast<int>(j));
        right_[j].push_back(static_cast<int>(i));
      }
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
      case LanePlacement::between:
        return false;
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

  // Lateral offset of an edge lane from its row's plant line on one side
  // (+1 left, -1 right): half a spacing, or as much further out as the
  // footprint needs beside the canopy; where the boundary runs closer than
  // that leaves room for (the median over the row of the distance to it),
  // midway between the canopy's edge and the boundary.
  double edge_offset(const RowInfo& a, double side) const {
    const double reach = lateral_reach_m(vehicle_.geometry, opt_.clearance_margin_m, opt_.grid_resolution_m);
    const double nearest = 0.5 * a.row->width_m + 0.01 + reach;
    const double preferred = std::max(0.5 * spacing_of(a), nearest);
    constexpr std::size_t kProbes = 21;
    std::vector<double> room;
    for (std::size_t n = 0; n < kProbes; ++n) {
      const PolylineSample q = sample_at(a.line, a.length * static_cast<double>(n) / (kProbes - 1));
      room.push_back(ray_to_boundary(field_.boundary, q.point, Vec2{-q.tangent.y, q.tangent.x} * side));
    }
    const double r = median(room);
    if (!(r > 0.0) || preferred + reach <= r) return preferred;
    return std::max(nearest, std::min(preferred, 0.5 * (0.5 * a.row->width_m + r)));
  }

  // Whether sample k of row i has a row beside it on its right, within the gap limit.
  bool has_right_at(std::size_t i, std::size_t k) const {
    const RowInfo& a = rows_[i];
    const double max_gap = kMaxGapFactor * spacing_of(a);
    const Vec2 p = to_vec(a.line[k]);
    const Vec2 t = vertex_tangent(a.line, k);
    for (const int j : right_[i]) {
      const RowInfo& c = rows_[static_cast<std::size_t>(j)];
      const Projection q = project(c.coarse, p);
      if (beside_at(c.coarse, c.length, q, p) && q.distance_m <= max_gap && t.cross(q.point - p) < 0.0) return true;
    }
    return false;
  }

  // One lane being traced along a row: its points, the rows beside it, and
  // the narrowest clear gap (from the row's side lane to the canopy beside).
  struct Trace {
    Polyline centre;
    std::vector<double> spacings;
    double corridor = INFINITY;
    std::string other_row;  // the first neighbour met (empty: none, an edge lane)
    double last_offset = 0.0;
  };

  void flush(Trace& tr, const RowInfo& a, bool on_left) {
    if (tr.centre.size() >= 2) {
      Lane lane;
      lane.kind = tr.other_row.empty() ? LaneKind::edge : LaneKind::between_rows;
      lane.centre = tr.centre;
      lane.spacing_m = median(tr.spacings);
      lane.corridor_half_width_m = tr.corridor;
      (on_left ? lane.right_row : lane.left_row) = a.row->id;
      if (on_left) lane.left_row = tr.other_row;
      if (lane.corridor_half_width_m > 0.0) {
        push(std::move(lane), a.family);
      } else {
        notes_.push_back("the gap between rows '" + a.row->id + "' and '" + tr.other_row + "' is too narrow for the footprint (" +
                         fixed(2.0 * (tr.corridor + 0.5 * vehicle_.geometry.footprint_width_m), 2) + " m clear between the canopies)");
      }
    }
    tr = Trace{};
  }

  // Lanes along each row's sides. On its left: midway to the nearest left
  // neighbour at each sample, and where it has none (an outermost row, a
  // staggered end, a hole's headland) at the edge offset, one lane while its
  // offset stays the same. On its right: at the edge offset wherever no row
  // lies beside it (the other lanes come from the rows on the right).
  void add_between_lanes() {
    const double half_body = 0.5 * vehicle_.geometry.footprint_width_m;
    constexpr double kSameOffsetM = 0.05;
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      const RowInfo& a = rows_[i];
      const double max_gap = kMaxGapFactor * spacing_of(a), offset = edge_offset(a, 1.0);
      Trace tr;
      for (std::size_t k = 0; k < a.line.size(); ++k) {
        int nearest = -1;
        double gap = INFINITY;
        Vec2 mid;
        for (const int j : left_[i]) {
          Vec2 m;
          const auto g = left_gap(a, k, rows_[static_cast<std::size_t>(j)], max_gap, &m);
          if (g && *g < gap) gap = *g, nearest = j, mid = m;
        }
        if (nearest < 0 && !opt_.edge_lanes) {
          flush(tr, a, true);
          continue;
        }
        const Vec2 t = vertex_tangent(a.line, k);
        const double lateral = nearest >= 0 ? 0.5 * gap : offset;
        const Vec2 point = nearest >= 0 ? mid : to_vec(a.line[k]) + Vec2{-t.y, t.x} * offset;
        if (!tr.centre.empty() && std::abs(lateral - tr.last_offset) > kSameOffsetM) flush(tr, a, true);
        tr.centre.push_back(to_point(point));
        tr.last_offset = lateral;
        if (nearest >= 0) {
          const RowInfo& b = rows_[static_cast<std::size_t>(nearest)];
          if (tr.other_row.empty()) tr.other_row = b.row->id;
          tr.spacings.push_back(gap);
          tr.corridor = std::min(tr.corridor, 0.5 * (gap - 0.5 * (a.row->width_m + b.row->width_m)) - half_body);
        } else {
          tr.spacings.push_back(spacing_of(a));
          tr.corridor = std::min(tr.corridor, offset - 0.5 * a.row->width_m - half_body);
        }
      }
      flush(tr, a, true);
      if (!opt_.edge_lanes) continue;
      const double right_offset = edge_offset(a, -1.0);
      for (std::size_t k = 0; k < a.line.size(); ++k) {
        if (has_right_at(i, k)) {
          flush(tr, a, false);
          continue;
        }
        const Vec2 t = vertex_tangent(a.line, k);
        tr.centre.push_back(to_point(to_vec(a.line[k]) + Vec2{-t.y, t.x} * -right_offset));
        tr.spacings.push_back(spacing_of(a));
        tr.corridor = std::min(tr.corridor, right_offset - 0.5 * a.row->width_m - half_body);
      }
      flush(tr, a, false);
    }
    join_end_to_end();
  }

  // Joins lanes of one family that continue each other: one ends where the
  // next begins (within a sample step and a few centimetres across), as the
  // lane between two rows does where the longer row's side goes on alone
  // past the shorter one's end.
  void join_end_to_end() {
    const double reach = 1.5 * opt_.sample_step_m;
    bool joined = true;
    while (joined) {
      joined = false;
      for (std::size_t m = 0; m < lanes_.size() && !joined; ++m) {
        for (std::size_t n = 0; n < lanes_.size() && !joined; ++n) {
          if (m == n || lane_family_[m] != lane_family_[n]) continue;
          Lane& a = lanes_[m];
          const Lane& b = lanes_[n];
          const Vec2 end = to_vec(a.centre.back()), start = to_vec(b.centre.front());
          const Vec2 t = vertex_tangent(a.centre, a.centre.size() - 1);
          const Vec2 d = start - end;
          if (d.norm() > reach || std::abs(t.cross(d)) > 0.05 || t.dot(d) < -0.05) continue;
          a.centre.insert(a.centre.end(), b.centre.begin() + (d.norm() < 1e-9 ? 1 : 0), b.centre.end());
          a.corridor_half_width_m = std::min(a.corridor_half_width_m, b.corridor_half_width_m);
          if (a.kind == LaneKind::edge && b.kind == LaneKind::between_rows) a.kind = b.kind;
          if (a.left_row.empty()) a.left_row = b.left_row;
          if (a.right_row.empty()) a.right_row = b.right_row;
          lanes_.erase(lanes_.begin() + static_cast<std::ptrdiff_t>(n));
          lane_family_.erase(lane_family_.begin() + static_cast<std::ptrdiff_t>(n));
          joined = true;
        }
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

  std::string lane_name(const Lane& lane) const {
    if (lane.kind == LaneKind::straddle) return "the lane over row '" + lane.left_row + "'";
    if (lane.kind == LaneKind::edge) return "the edge lane beside row '" + (lane.left_row.empty() ? lane.right_row : lane.left_row) + "'";
    return "the lane between rows '" + lane.right_row + "' and '" + lane.left_row + "'";
  }

  // Cuts every lane to the stretches where the footprint, on the centre line
  // and heading along it, is free: samples half a cell apart (as close as the
  // planner's sweeps), each piece's ends at its last free samples.
  std::vector<Lane> cut_and_finish(const FootprintChecker& checker) {
    struct Keyed {
      int family;
      std::size_t slot;
      double along;
      Lane lane;
    };
    const double step = std::min(0.5 * opt_.grid_resolution_m, opt_.sample_step_m);
    const std::vector<std::size_t> slot = slots();
    std::vector<Keyed> pieces;
    for (std::size_t n = 0; n < lanes_.size(); ++n) {
      const Lane& lane = lanes_[n];
      Polyline fine = resample(lane.centre, step);
      std::vector<bool> free(fine.size());
      for (std::size_t k = 0; k < fine.size(); ++k) {
        const Vec2 t = vertex_tangent(fine, k);
        free[k] = checker.free({fine[k].x(), fine[k].y(), direction_of(t.y, t.x)});
      }
      bridge_blocked_stretches(lane, fine, free, checker);
      std::size_t kept = 0;
      for (std::size_t k = 0; k < fine.size();) {
        if (!free[k]) {
          ++k;
          continue;
        }
        std::size_t j = k;
        while (j + 1 < fine.size() && free[j + 1]) ++j;
        Polyline run(fine.begin() + static_cast<std::ptrdiff_t>(k), fine.begin() + static_cast<std::ptrdiff_t>(j) + 1);
        const double len = run.size() >= 2 ? length_m(run) : 0.0;
        if (len < opt_.min_lane_length_m) {
          const bool whole = k == 0 && j + 1 == fine.size();
          notes_.push_back(
              (whole ? lane_name(lane) + " is " + fixed(len, 1) + " m long" : "a " + fixed(len, 1) + " m piece of " + lane_name(lane)) +
              " at (" + fixed(run.front().x(), 1) + ", " + fixed(run.front().y(), 1) + "), shorter than " +
              fixed(opt_.min_lane_length_m, 1) + " m: dropped");
        } else {
          Lane p = lane;
          Polyline simple;
          bg::simplify(run, simple, 0.005);
          p.centre = simple.size() >= 2 ? std::move(simple) : std::move(run);
          p.start = k == 0 && can_leave(lane, fine, 0, checker) ? LaneEnd::rows_end : LaneEnd::blocked;
          p.end = j + 1 == fine.size() && can_leave(lane, fine, fine.size() - 1, checker) ? LaneEnd::rows_end : LaneEnd::blocked;
          p.slot = slot[n];
          p.family = lane_family_[n];
          p.station_start_m = station_of(p.family, to_vec(p.centre.front())).station_m;
          p.station_end_m = station_of(p.family, to_vec(p.centre.back())).station_m;
          const auto family = static_cast<std::size_t>(lane_family_[n]);
          const Vec2 fdir = family_dirs_.empty() ? Vec2{1, 0} : family_dirs_[family];
          const Vec2 mid = sample_at(p.centre, 0.5 * length_m(p.centre)).point;
          pieces.push_back({lane_family_[n], slot[n], fdir.dot(mid), std::move(p)});
          ++kept;
        }
        k = j + 1;
      }
      if (kept == 0 && std::none_of(free.begin(), free.end(), [](bool f) { return f; })) {
        notes_.push_back(lane_name(lane) + " is not free for the footprint anywhere along it (corridor half-width " +
                         fixed(lane.corridor_half_width_m, 2) + " m before the cover's " + fixed(checker.side_overhang_m(), 2) +
                         " m and the margin's " + fixed(checker.margin_m(), 2) + " m): dropped");
      }
    }
    // Ordered right to left across each family, then along it.
    std::sort(pieces.begin(), pieces.end(),
              [](const Keyed& a, const Keyed& b) { return std::tie(a.family, a.slot, a.along) < std::tie(b.family, b.slot, b.along); });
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

  // Signed offset to the left of a family's reference row, and station (arc
  // length along it from the row's first point), m.
  struct Station {
    double lateral_m, station_m;
  };
  Station station_of(int family, Vec2 p) const {
    const Polyline& ref = family_refs_[static_cast<std::size_t>(family)];
    const Projection q = project(ref, p);
    const Vec2 t = sample_at(ref, q.s_m).tangent;
    return {t.cross(p - q.point) >= 0.0 ? q.distance_m : -q.distance_m, q.s_m - kReferenceExtensionM};
  }

  // Whether the footprint can drive straight out of the lane at its end
  // point `k` (the first or last of `fine`) until its back is clear of the
  // rows' ends (their canopies reach half a width past the last plant): with
  // something in the way sooner (a post just beyond, the boundary) the end
  // is a dead end, whatever the rows do.
  bool can_leave(const Lane& lane, const Polyline& fine, std::size_t k, const FootprintChecker& checker) const {
    double half_canopy = 0.0;
    for (const RowInfo& r : rows_) {
      if (r.row->id == lane.left_row || r.row->id == lane.right_row) half_canopy = std::max(half_canopy, 0.5 * r.row->width_m);
    }
    const double clear = half_canopy + checker.half_length_m() + checker.end_overhang_m() + checker.margin_m();
    const Vec2 t = vertex_tangent(fine, k) * (k == 0 ? -1.0 : 1.0);
    const Vec2 p = to_vec(fine[k]);
    const double heading = direction_of(t.y, t.x);
    for (double d = 0.05; d <= clear + 1e-9; d += 0.05) {
      if (!checker.free({p.x + t.x * d, p.y + t.y * d, heading})) return false;
    }
    return true;
  }

  // Where something (a post, a tree) blocks a lane's centre line for a short
  // stretch but leaves room beside it in the corridor, the lane swerves
  // round it: the centre moves sideways by d and back in a cosine S-curve
  // (ramps of max(2 m, 3 |d|), shorter where the free stretch before or
  // after is shorter, but never so short that the curvature, at most
  // pi^2 |d| / 2 ramp^2, passes half the tightest counter-phase turn's), the
  // smallest |d| in 2 cm steps up to the corridor half-width or half a
  // spacing (at most 1.5 m), left first, whose every pose is free.
  void bridge_blocked_stretches(const Lane& lane, Polyline& fine, std::vector<bool>& free, const FootprintChecker& checker) {
    constexpr double kLongestBridgeM = 5.0;  // longer blocked stretches are cuts
    constexpr double kLongestSwerveM = 1.5;
    const std::size_t n = fine.size();
    std::vector<double> s(n, 0.0);
    for (std::size_t k = 1; k < n; ++k) s[k] = s[k - 1] + (to_vec(fine[k]) - to_vec(fine[k - 1])).norm();
    const double r_min = capabilities(vehicle_).min_radius_counter_phase_m;
    const double kappa = r_min > 0.0 ? 0.5 / r_min : 0.5;  // the sharpest a ramp may bend
    for (std::size_t k0 = 1; k0 < n; ++k0) {
      if (free[k0] || !free[k0 - 1]) continue;
      std::size_t k1 = k0;
      while (k1 + 1 < n && !free[k1 + 1]) ++k1;
      if (k1 + 1 >= n || s[k1] - s[k0] > kLongestBridgeM) {
        k0 = k1;
        continue;
      }
      // The free stretches before and after, which the ramps stay within.
      std::size_t kf = k0 - 1, kl = k1 + 1;
      while (kf > 0 && free[kf - 1]) --kf;
      while (kl + 1 < n && free[kl + 1]) ++kl;
      bool bridged = false;
      // Between rows the footprint check bounds it by the corridor; beside an
      // outer row the headland may leave more room: up to half a spacing,
      // and 1.5 m at most (further, a cut loses less of the row).
      const double most = std::min(kLongestSwerveM, std::max(lane.corridor_half_width_m, 0.5 * lane.spacing_m));
      for (double d = 0.02; d <= most + 1e-9 && !bridged; d += 0.02) {
        for (const double side : {1.0, -1.0}) {
          const double preferred = std::max(2.0, 3.0 * d);
          const double shortest = std::max(3.0 * d, kPi * std::sqrt(d / (2.0 * kappa)));
          const double ramp_in = std::min(preferred, s[k0] - s[kf]), ramp_out = std::min(preferred, s[kl] - s[k1]);
          if (ramp_in < shortest || ramp_out < shortest) continue;
          const double a = s[k0] - ramp_in, b = s[k1] + ramp_out;
          Polyline moved = fine;
          std::vector<std::size_t> changed;
          for (std::size_t k = 0; k < n; ++k) {
            if (s[k] <= a || s[k] >= b) continue;
            const double u = s[k] < s[k0] ? (s[k] - a) / ramp_in : s[k] > s[k1] ? (b - s[k]) / ramp_out : 1.0;
            const double offset = side * d * 0.5 * (1.0 - std::cos(kPi * u));
            const Vec2 t = vertex_tangent(fine, k);
            moved[k] = to_point(to_vec(fine[k]) + Vec2{-t.y, t.x} * offset);
            changed.push_back(k);
          }
          bool ok = !changed.empty();
          for (std::size_t k = changed.empty() ? 0 : changed.front() - 1; ok && k <= changed.back() + 1 && k < n; ++k) {
            const Vec2 t = vertex_tangent(moved, k);
            ok = checker.free({moved[k].x(), moved[k].y(), direction_of(t.y, t.x)});
          }
          if (!ok) continue;
          fine = std::move(moved);
          for (std::size_t k = k0; k <= k1; ++k) free[k] = true;
          notes_.push_back(lane_name(lane) + " swerves " + fixed(d, 2) + " m to the " + (side > 0 ? "left" : "right") +
                           " round what blocks it at (" + fixed(fine[k0].x(), 1) + ", " + fixed(fine[k0].y(), 1) + ")");
          bridged = true;
          break;
        }
      }
      k0 = k1;
    }
  }

  // Slot of each uncut lane: lanes at one lateral offset (within a quarter
  // of the spacing) share a column; columns are numbered right to left
  // across their family, families one after another.
  std::vector<std::size_t> slots() const {
    std::vector<double> lateral(lanes_.size());
    for (std::size_t n = 0; n < lanes_.size(); ++n) {
      lateral[n] = station_of(lane_family_[n], sample_at(lanes_[n].centre, 0.5 * length_m(lanes_[n].centre)).point).lateral_m;
    }
    std::vector<std::size_t> order(lanes_.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return std::make_tuple(lane_family_[a], lateral[a], a) < std::make_tuple(lane_family_[b], lateral[b], b);
    });
    std::vector<std::size_t> slot(lanes_.size());
    std::size_t next = 0;
    for (std::size_t k = 0; k < order.size(); ++k) {
      const std::size_t n = order[k];
      const bool same_column =
          k > 0 && lane_family_[order[k - 1]] == lane_family_[n] && lateral[n] - lateral[order[k - 1]] <= 0.25 * lanes_[n].spacing_m;
      if (k > 0 && !same_column) ++next;
      slot[n] = next;
    }
    return slot;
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
  std::vector<Polyline> family_refs_;
  std::vector<double> family_spacing_;
  std::vector<double> all_spacings_;
  std::vector<std::vector<int>> left_, right_;  // neighbours on each side
  std::vector<Lane> lanes_;
  std::vector<int> lane_family_;
  std::vector<std::string> notes_;
};

}  // namespace

const char* to_string(LaneEnd end) noexcept {
  switch (end) {
    case LaneEnd::rows_end:
      return "rows_end";
    case LaneEnd::blocked:
      return "blocked";
  }
  return "?";
}

const char* to_string(LaneKind kind) noexcept {
  switch (kind) {
    case LaneKind::between_rows:
      return "between";
    case LaneKind::edge:
      return "edge";
    case LaneKind::straddle:
      return "straddle";
  }
  return "?";
}

void LaneOptions::validate() const {
  require_option_in("LaneOptions::sample_step_m", sample_step_m, 0.0, 10.0, true, "m");
  require_option_in("LaneOptions::grid_resolution_m", grid_resolution_m, 0.0, 2.0, true, "m");
  require_option_in("LaneOptions::min_lane_length_m", min_lane_length_m, 0.0, 1000.0, false, "m");
  require_option_in("LaneOptions::boundary_margin_m", boundary_margin_m, 0.0, 100.0, false, "m");
  require_option_in("LaneOptions::clearance_margin_m", clearance_margin_m, 0.0, 1.0, false, "m");
}

FieldLayout derive_layout(const Field& field, const VehicleProfile& vehicle, const LaneOptions& options) {
  options.validate();
  return LayoutBuilder(field, vehicle, options).build();
}

std::vector<MidRowCheck> check_mid_row_lines(const Field& field, const FieldLayout& layout) {
  constexpr double kStepM = 0.25, kNearM = 1.0;
  std::vector<MidRowCheck> out;
  std::vector<double> lengths;
  for (const Lane& l : layout.lanes) lengths.push_back(length_m(l.centre));
  for (const MidRowLine& m : field.mid_row_lines) {
    MidRowCheck c;
    c.id = m.id;
    c.length_m = length_m(m.line);
    std::set<std::string> lanes;
    const Polyline samples = resample(m.line, kStepM);
    for (const Point& q : samples) {
      const Vec2 p = to_vec(q);
      double best = kNearM;
      const Lane* along = nullptr;
      for (std::size_t n = 0; n < layout.lanes.size(); ++n) {
        const Projection r = project(layout.lanes[n].centre, p);
        if (r.distance_m >= best || r.s_m <= 1e-6 || r.s_m >= lengths[n] - 1e-6) continue;
        best = r.distance_m;
        along = &layout.lanes[n];
      }
      if (along == nullptr) continue;
      lanes.insert(along->id);
      c.deviation_m = std::max(c.deviation_m, best);
      c.covered_m += kStepM;
    }
    c.covered_m = std::min(c.covered_m, c.length_m);
    const Vec2 middle = sample_at(m.line, 0.5 * c.length_m).point;
    c.nearest_m = INFINITY;
    for (const Lane& l : layout.lanes) {
      const double d = project(l.centre, middle).distance_m;
      if (d < c.nearest_m) c.nearest_m = d, c.nearest_lane = l.id;
    }
    c.lanes.assign(lanes.begin(), lanes.end());
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace rowpilot::maps
