// Lanes lie midway between their rows and inside the boundary, their count
// matches the rows, obstacles and boundaries cut them, and real fields work.

#include "rowpilot/maps/lanes.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>

#include "map_test_support.hpp"
#include "rowpilot/maps/field_io.hpp"
#include "rowpilot/maps/generator.hpp"

namespace rowpilot::maps {
namespace {

const Row* row_named(const Field& f, const std::string& id) {
  for (const Row& r : f.rows) {
    if (r.id == id) return &r;
  }
  return nullptr;
}

testing::AssertionResult midway_and_inside(const Field& f, const Lane& lane, double tol_m) {
  if (!bg::within(lane.centre, f.boundary)) return testing::AssertionFailure() << lane.id << " leaves the boundary";
  if (lane.kind != LaneKind::between_rows) return testing::AssertionSuccess();
  const Row* left = row_named(f, lane.left_row);
  const Row* right = row_named(f, lane.right_row);
  if (left == nullptr || right == nullptr) return testing::AssertionFailure() << lane.id << " names unknown rows";
  for (const Point& p : lane.centre) {
    const double dl = project(left->line, to_vec(p)).distance_m, dr = project(right->line, to_vec(p)).distance_m;
    if (std::abs(dl - dr) > tol_m) {
      return testing::AssertionFailure() << lane.id << " at (" << p.x() << ", " << p.y() << "): " << dl << " m to "
                                         << lane.left_row << " but " << dr << " m to " << lane.right_row;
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
  f.obstacles.push_back({"post", circle({25.0, 1.25}, 0.5), 1.5});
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
    for (std::size_t k = 0; k < pieces.size(); ++k) kept.push_back({r.id + "." + std::to_string(k), pieces[k], r.width_m, r.height_m, "", {}});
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
