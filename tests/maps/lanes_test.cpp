// Lanes lie midway between their rows and inside the boundary, their count
// matches the rows, obstacles and boundaries cut them, and real fields work.

#include "rowpilot/maps/lanes.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "map_test_support.hpp"
#include "rowpilot/maps/field_io.hpp"
#include "rowpilot/maps/generator.hpp"

namespace rowpilot::maps {
namespace {

// Every point of a lane lies inside the boundary and either midway between
// the rows either side of it (the nearest on each side, beside it within 1.6
// spacings) or half a spacing from the row it follows (an edge lane, or the
// side of a row past its neighbour's end), or further out where the
// footprint needs the room (by at most the corridor the lane reports).
// Points at the lane's ends, where rows end, are not checked.
testing::AssertionResult midway_and_inside(const Field& f, const Lane& lane, double tol_m) {
  if (!bg::within(lane.centre, f.boundary)) return testing::AssertionFailure() << lane.id << " leaves the boundary";
  if (lane.kind == LaneKind::straddle) return testing::AssertionSuccess();
  const Polyline points = resample(lane.centre, 0.5);
  for (std::size_t k = 1; k + 1 < points.size(); ++k) {
    const Vec2 q = to_vec(points[k]);
    const Vec2 t = vertex_tangent(points, k);
    double left = INFINITY, right = INFINITY;
    for (const Row& r : f.rows) {
      const Projection pr = project(r.line, q);
      // Beside: square to the row where the lane point projects onto it.
      const Vec2 rt = sample_at(r.line, std::clamp(pr.s_m, 1e-6, length_m(r.line) - 1e-6)).tangent;
      const bool beside = pr.distance_m > 0.0 && std::abs(rt.dot(q - pr.point)) < 0.02 * pr.distance_m + 1e-6;
      if (!beside || pr.distance_m > 1.6 * lane.spacing_m) continue;
      double& side = t.cross(pr.point - q) > 0.0 ? left : right;
      side = std::min(side, pr.distance_m);
    }
    const bool midway = std::isfinite(left) && std::isfinite(right) && std::abs(left - right) <= tol_m;
    const double d = std::min(left, right);
    const bool follows = d >= 0.5 * lane.spacing_m - tol_m && d <= 0.5 * lane.spacing_m + std::max(lane.corridor_half_width_m, 0.5) + tol_m;
    if (!midway && !follows) {
      return testing::AssertionFailure() << lane.id << " at (" << q.x << ", " << q.y << "): " << left << " m to the row on its left and "
                                         << right << " m to the one on its right";
    }
  }
  return testing::AssertionSuccess();
}

TEST(Lanes, StraightRowsGiveOneLanePerGapPlusTwoEdges) {
  SyntheticFieldSpec spec;
  spec.rows = 12;
  const Field f = generate_field(spec);
  const FieldLayout layout = derive_layout(f, test::paper_prototype());
  std::size_t between = 0, edge = 0;
  for (const Lane& l : layout.lanes) {
    EXPECT_TRUE(midway_and_inside(f, l, 1e-9));
    between += l.kind == LaneKind::between_rows;
    edge += l.kind == LaneKind::edge;
    EXPECT_NEAR(length_m(l.centre), spec.length_m, 0.01);
    EXPECT_NEAR(l.spacing_m, spec.spacing_m, 1e-9);
    // Half the clear gap between canopies less half the body.
    EXPECT_NEAR(l.corridor_half_width_m, 0.5 * (2.5 - 0.5) - 0.3, 1e-9);
    EXPECT_NEAR(l.headland_depth_start_m, spec.headland_m, 1e-6);
    EXPECT_NEAR(l.headland_depth_end_m, spec.headland_m, 1e-6);
  }
  EXPECT_EQ(between, 11u);
  EXPECT_EQ(edge, 2u);
  EXPECT_NEAR(layout.median_spacing_m, 2.5, 1e-9);
  // The headland surrounds the cropped area: boundary area = cropped + headland.
  EXPECT_NEAR(bg::area(layout.cropped) + bg::area(layout.headland), bg::area(f.boundary), 1e-3 * bg::area(f.boundary));
}

TEST(Lanes, CurvedRowsAreFollowed) {
  SyntheticFieldSpec spec;
  spec.rows = 8;
  spec.curvature_per_m = 0.02;
  spec.length_m = 60.0;
  const Field f = generate_field(spec);
  const FieldLayout layout = derive_layout(f, test::paper_prototype());
  ASSERT_EQ(layout.lanes.size(), 9u);
  for (const Lane& l : layout.lanes) EXPECT_TRUE(midway_and_inside(f, l, 0.01));
}

TEST(Lanes, ObstacleInALaneSplitsIt) {
  SyntheticFieldSpec spec;
  spec.rows = 4;
  Field f = generate_field(spec);
  const std::size_t before = derive_layout(f, test::paper_prototype()).lanes.size();
  // A 0.5 m post midway between rows 1 and 2, halfway along.
  f.obstacles.push_back({"post", circle({25.0, 1.25}, 0.5), 1.5, "", ""});
  const FieldLayout layout = derive_layout(f, test::paper_prototype());
  EXPECT_EQ(layout.lanes.size(), before + 1);
  for (const Lane& l : layout.lanes) {
    // The body (half its longer side, 0.4 m) stays clear of the post.
    EXPECT_GE(bg::distance(l.centre, f.obstacles.back().shape), 0.4 - 1e-6) << l.id;
  }
}

TEST(Lanes, BoundaryCutsRowsIntoLanePieces) {
  SyntheticFieldSpec spec;
  spec.rows = 6;
  Field f = generate_field(spec);
  // A notch in the boundary through the middle of rows 3-6.
  Polygon notch;
  notch.outer() = {{20, 4.0}, {30, 4.0}, {30, 30}, {20, 30}, {20, 4.0}};
  bg::correct(notch);
  MultiPolygon cut;
  bg::difference(f.boundary, notch, cut);
  ASSERT_EQ(cut.size(), 1u);
  f.boundary = cut.front();
  std::vector<Row> kept;
  for (Row r : f.rows) {
    MultiPolyline pieces;
    bg::intersection(r.line, f.boundary, pieces);
    for (std::size_t k = 0; k < pieces.size(); ++k)
      kept.push_back({r.id + "." + std::to_string(k), pieces[k], r.width_m, r.height_m, "", {}, std::nullopt});
  }
  f.rows = kept;
  const FieldLayout layout = derive_layout(f, test::paper_prototype());
  for (const Lane& l : layout.lanes) EXPECT_TRUE(midway_and_inside(f, l, 1e-6));
  EXPECT_GT(layout.lanes.size(), 7u);  // the lanes north of the notch come in two pieces
}

TEST(Lanes, LowNarrowRowsAreStraddled) {
  SyntheticFieldSpec spec;
  spec.rows = 5;
  spec.spacing_m = 1.0;
  spec.row_width_m = 0.2;
  spec.row_height_m = 0.15;  // below the prototype's 0.25 m clearance
  const Field f = generate_field(spec);
  const FieldLayout layout = derive_layout(f, test::paper_prototype());
  ASSERT_EQ(layout.lanes.size(), 5u);
  for (const Lane& l : layout.lanes) {
    EXPECT_EQ(l.kind, LaneKind::straddle);
    // Inside: 0.22 - 0.03 - 0.1 = 0.09 m; outside: 1.0 - 0.1 - 0.22 - 0.03 = 0.65 m.
    EXPECT_NEAR(l.corridor_half_width_m, 0.09, 1e-9);
  }
  LaneOptions between;
  between.placement = LanePlacement::between;
  // At 1 m spacing the 0.6 m body does not fit between 0.2 m canopies with room: 0.5*(0.8) - 0.3 = 0.1 m > 0.
  EXPECT_EQ(derive_layout(f, test::paper_prototype(), between).lanes.front().kind, LaneKind::edge);
}

TEST(Lanes, TooNarrowForTheVehicleIsInfeasible) {
  SyntheticFieldSpec spec;
  spec.rows = 4;
  spec.spacing_m = 0.8;
  spec.row_width_m = 0.5;
  spec.row_height_m = 1.5;
  spec.headland_m = 0.2;  // no room for edge lanes outside the outer rows either
  const Field f = generate_field(spec);
  EXPECT_THAT(test::error_of([&] { (void)derive_layout(f, test::paper_prototype()); }, ErrorKind::infeasible),
              testing::HasSubstr("no lane is wide enough"));
  LaneOptions straddle;
  straddle.placement = LanePlacement::straddle;
  EXPECT_THAT(test::error_of([&] { (void)derive_layout(f, test::paper_prototype(), straddle); }, ErrorKind::infeasible),
              testing::HasSubstr("cannot be straddled"));
}

TEST(Lanes, RealVineyardEveryRowHasALaneBesideIt) {
  const Field f = load_field(test::source_path("examples/fields/jojos_vineyard.geojson"));
  ASSERT_EQ(f.rows.size(), 92u);
  EXPECT_TRUE(f.boundary_derived);
  const FieldLayout layout = derive_layout(f, test::paper_prototype());
  std::set<std::string> served;
  for (const Lane& l : layout.lanes) {
    EXPECT_TRUE(midway_and_inside(f, l, 0.15));  // real rows are not exactly parallel
    served.insert(l.left_row);
    served.insert(l.right_row);
  }
  for (const Row& r : f.rows) EXPECT_TRUE(served.contains(r.id)) << r.id;
  EXPECT_GE(layout.lanes.size(), 93u);
  EXPECT_NEAR(layout.median_spacing_m, 2.4, 0.2);
}

}  // namespace
}  // namespace rowpilot::maps
