#include "rowpilot/maps/generator.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "map_test_support.hpp"
#include "rowpilot/core/angles.hpp"
#include "rowpilot/maps/geojson.hpp"

namespace rowpilot::maps {
namespace {

TEST(Generator, IsDeterministicPerSeed) {
  SyntheticFieldSpec spec;
  spec.obstacles = 6;
  spec.gap_fraction = 0.2;
  spec.curvature_per_m = -0.005;
  const std::string a = to_geojson(generate_field(spec));
  EXPECT_EQ(a, to_geojson(generate_field(spec)));
  spec.seed = 2;
  EXPECT_NE(a, to_geojson(generate_field(spec)));
}

TEST(Generator, RowsAreSpacedAndInsideTheBoundary) {
  SyntheticFieldSpec spec;
  spec.rows = 15;
  spec.spacing_m = 3.0;
  const Field f = generate_field(spec);
  ASSERT_EQ(f.rows.size(), 15u);
  for (std::size_t k = 0; k < f.rows.size(); ++k) {
    EXPECT_TRUE(bg::within(f.rows[k].line, f.boundary));
    EXPECT_NEAR(f.rows[k].line.front().y(), 3.0 * static_cast<double>(k), 1e-9);
  }
}

TEST(Generator, ImpossibleSpecsAreRefused) {
  SyntheticFieldSpec spec;
  spec.rows = 0;
  EXPECT_THAT(test::error_of([&] { (void)generate_field(spec); }), testing::HasSubstr("rows must be in [1, 500]"));
  spec = {};
  spec.curvature_per_m = 0.5;
  EXPECT_THAT(test::error_of([&] { (void)generate_field(spec); }), testing::HasSubstr("curvature: "));
  spec = {};
  spec.row_width_m = 3.0;
  EXPECT_THAT(test::error_of([&] { (void)generate_field(spec); }), testing::HasSubstr("row width"));
}

Field rectangle(double w, double h) {
  Field f;
  f.boundary.outer() = {{0, 0}, {w, 0}, {w, h}, {0, h}, {0, 0}};
  bg::correct(f.boundary);
  return f;
}

TEST(Fill, FewestRowsRunsAlongTheLongSide) {
  FillSpec spec;
  spec.spacing_m = 2.0;
  spec.headland_m = 5.0;
  const Field f = fill_with_rows(rectangle(200.0, 50.0), spec);
  for (const Row& r : f.rows) {
    const Vec2 d = to_vec(r.line.back()) - to_vec(r.line.front());
    EXPECT_NEAR(std::abs(d.y), 0.0, 1e-6);
    EXPECT_NEAR(d.norm(), 190.0, 1e-6);
  }
  EXPECT_EQ(f.rows.size(), 20u);  // 40 m between the headlands at 2 m
}

TEST(Fill, GivenHeadingAndLongestEdge) {
  FillSpec spec;
  spec.spacing_m = 2.0;
  spec.headland_m = 5.0;
  spec.heading = RowHeading::given;
  spec.heading_rad = deg_to_rad(90.0);
  const Field north = fill_with_rows(rectangle(200.0, 50.0), spec);
  EXPECT_EQ(north.rows.size(), 95u);
  for (const Row& r : north.rows) EXPECT_TRUE(bg::within(r.line, buffer(north.boundary, -5.0 + 1e-6)));
  spec.heading = RowHeading::longest_edge;
  EXPECT_EQ(fill_with_rows(rectangle(200.0, 50.0), spec).rows.size(), 20u);
}

TEST(Fill, NoRoomIsInfeasible) {
  FillSpec spec;
  spec.headland_m = 30.0;
  EXPECT_THAT(test::error_of([&] { (void)fill_with_rows(rectangle(50.0, 50.0), spec); }, ErrorKind::infeasible),
              testing::HasSubstr("no room"));
}

}  // namespace
}  // namespace rowpilot::maps

namespace rowpilot::maps {
namespace {

TEST(Generator, ReviewedLimits) {
  SyntheticFieldSpec spec;
  spec.rows = 1;
  spec.headland_m = 0.0;
  spec.spacing_m = 10.0;
  spec.curvature_per_m = 0.25;
  EXPECT_THAT(test::error_of([&] { (void)generate_field(spec); }), testing::HasSubstr("curvature: "));
  spec = {};
  spec.length_m = 1000.0;
  spec.curvature_per_m = 0.02;
  spec.rows = 2;
  EXPECT_THAT(test::error_of([&] { (void)generate_field(spec); }), testing::HasSubstr("160 degrees"));
  FillSpec fill;
  fill.heading = RowHeading::reference;
  fill.reference_line = Polyline{{0, 0}, {1e12, 0}};
  EXPECT_THAT(test::error_of([&] { (void)fill_with_rows(rectangle(100, 100), fill); }), testing::HasSubstr("reference line"));
  fill.reference_line = Polyline{{5e5, 5e5}, {5e5 + 10, 5e5}};
  EXPECT_THAT(test::error_of([&] { (void)fill_with_rows(rectangle(100, 100), fill); }), testing::HasSubstr("from the field"));
}

}  // namespace
}  // namespace rowpilot::maps
