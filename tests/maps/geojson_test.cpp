// GeoJSON fields: round trips, the WGS84 projection, and every bad input
// giving a clear error that names the file, the feature and the problem.

#include "rowpilot/maps/geojson.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "map_test_support.hpp"
#include "rowpilot/maps/generator.hpp"
#include "rowpilot/maps/projection.hpp"

namespace rowpilot::maps {
namespace {

using testing::AllOf;
using testing::HasSubstr;

std::string local_field(const std::string& features) {
  return R"({"type":"FeatureCollection","rowpilot":{"frame":"local"},"features":[)" + features + "]}";
}

const std::string kSquare =
    R"({"type":"Feature","properties":{"role":"boundary"},"geometry":{"type":"Polygon","coordinates":[[[0,0],[50,0],[50,40],[0,40],[0,0]]]}})";

std::string row(double y, const std::string& id = "r") {
  return R"({"type":"Feature","properties":{"role":"row","id":")" + id + R"("},"geometry":{"type":"LineString","coordinates":[[5,)" +
         std::to_string(y) + "],[45," + std::to_string(y) + "]]}}";
}

Field parse(const std::string& text) { return parse_field_geojson(text, "field.geojson"); }

TEST(GeoJson, LocalFieldLoads) {
  const Field f = parse(local_field(kSquare + "," + row(10, "a") + "," + row(12.5, "b")));
  EXPECT_NEAR(bg::area(f.boundary), 2000.0, 1e-9);
  ASSERT_EQ(f.rows.size(), 2u);
  EXPECT_EQ(f.rows[1].id, "b");
  EXPECT_DOUBLE_EQ(f.rows[0].width_m, 0.5);
  EXPECT_FALSE(f.origin);
}

TEST(GeoJson, GeneratedFieldsRoundTripInBothFrames) {
  SyntheticFieldSpec spec;
  spec.rows = 8;
  spec.curvature_per_m = 0.01;
  spec.obstacles = 3;
  spec.gap_fraction = 0.1;
  for (const bool wgs84 : {false, true}) {
    if (wgs84) spec.wgs84_origin = GeoOrigin{51.597, -0.978, 0.0};
    const Field a = generate_field(spec);
    const Field b = parse(to_geojson(a));
    ASSERT_EQ(a.rows.size(), b.rows.size());
    EXPECT_NEAR(bg::area(a.boundary), bg::area(b.boundary), 1e-4);
    for (std::size_t i = 0; i < a.rows.size(); ++i) {
      ASSERT_EQ(a.rows[i].line.size(), b.rows[i].line.size());
      for (std::size_t k = 0; k < a.rows[i].line.size(); ++k) {
        ASSERT_NEAR(bg::distance(a.rows[i].line[k], b.rows[i].line[k]), 0.0, 1e-6);
      }
      EXPECT_EQ(a.rows[i].missing, b.rows[i].missing);
    }
    EXPECT_EQ(a.obstacles.size(), b.obstacles.size());
    EXPECT_EQ(b.origin.has_value(), wgs84);
  }
}

TEST(Projection, RoundTripsWithinAMillimetreOverTwoKilometres) {
  const LocalProjection p(GeoOrigin{58.68, 23.53, 0.0});
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> d(-2000.0, 2000.0);
  for (int i = 0; i < 2000; ++i) {
    const Vec2 x{d(rng), d(rng)};
    const GeoOrigin g = p.to_wgs84(x);
    const Vec2 back = p.to_local(g.lat_deg, g.lon_deg);
    ASSERT_LT((back - x).norm(), 1e-3) << x.x << ", " << x.y;
  }
  // One degree of latitude is about 111 km: the scale is right.
  EXPECT_NEAR(p.to_local(59.68, 23.53).y, 111'400.0, 500.0);
}

TEST(GeoJson, BadInputNamesFileFeatureAndProblem) {
  const auto err = [](const std::string& text) { return test::error_of([&] { (void)parse(text); }); };
  EXPECT_THAT(err(""), HasSubstr("field.geojson: the file is empty"));
  EXPECT_THAT(err("{not json"), AllOf(HasSubstr("field.geojson"), HasSubstr("not JSON")));
  EXPECT_THAT(err(R"({"type":"Feature"})"), HasSubstr("must be a GeoJSON FeatureCollection"));
  EXPECT_THAT(err(R"({"type":"FeatureCollection","features":{}})"), HasSubstr("'features' must be an array"));
  EXPECT_THAT(err(local_field(
                  kSquare + R"(,{"type":"Feature","properties":{"role":"row","id":"x"},"geometry":{"type":"Point","coordinates":[1,2]}})")),
              HasSubstr("feature 1 (row 'x'): a row must be a LineString"));
  EXPECT_THAT(
      err(local_field(
          R"({"type":"Feature","properties":{"role":"boundary"},"geometry":{"type":"Polygon","coordinates":[[[0,0],[50,0],[50,40],[0,40]]]}})")),
      HasSubstr("feature 0 (boundary), outer ring: ring is not closed"));
  // A bow tie crosses itself.
  EXPECT_THAT(
      err(local_field(
          R"({"type":"Feature","properties":{"role":"boundary"},"geometry":{"type":"Polygon","coordinates":[[[0,0],[10,10],[10,0],[0,10],[0,0]]]}})")),
      HasSubstr("feature 0 (boundary): the polygon crosses itself"));
  EXPECT_THAT(
      err(local_field(
          kSquare + "," +
          R"({"type":"Feature","properties":{"role":"row","id":"far"},"geometry":{"type":"LineString","coordinates":[[100,100],[120,100]]}})")),
      HasSubstr("row 'far': lies entirely outside the boundary"));
  EXPECT_THAT(
      err(local_field(
          kSquare + "," + row(10, "a") + "," +
          R"({"type":"Feature","properties":{"role":"row","id":"b"},"geometry":{"type":"LineString","coordinates":[[20,5],[20,20]]}})")),
      HasSubstr("rows 'a' and 'b' overlap"));
  EXPECT_THAT(err(local_field(
                  kSquare + "," +
                  R"({"type":"Feature","properties":{"role":"row"},"geometry":{"type":"LineString","coordinates":[[5,1e999],[6,2]]}})")),
              HasSubstr("field.geojson: [json.exception.out_of_range.406] number overflow parsing '1e999'"));
  EXPECT_THAT(
      err(R"({"type":"FeatureCollection","features":[{"type":"Feature","properties":{"role":"boundary"},"geometry":{"type":"Polygon","coordinates":[[[0,95],[1,95],[1,96],[0,95]]]}}]})"),
      HasSubstr("latitude 95.000000 is outside [-90, 90]"));
  EXPECT_THAT(
      err(R"({"type":"FeatureCollection","features":[{"type":"Feature","properties":{"role":"boundary"},"geometry":{"type":"Polygon","coordinates":[[[200,5],[201,5],[201,6],[200,5]]]}}]})"),
      HasSubstr("longitude 200.000000 is outside [-180, 180]"));
  EXPECT_THAT(
      err(local_field(kSquare + R"(,{"type":"Feature","properties":{"role":"tree"},"geometry":{"type":"Point","coordinates":[1,2]}})")),
      HasSubstr("unknown role 'tree'"));
  EXPECT_THAT(
      err(local_field(
          kSquare +
          R"(,{"type":"Feature","properties":{"role":"row","row_width_m":-1},"geometry":{"type":"LineString","coordinates":[[5,5],[6,6]]}})")),
      HasSubstr("property row_width_m = -1.000000 is outside"));
  EXPECT_THAT(
      err(local_field(kSquare + R"(,{"type":"Feature","properties":{"role":"obstacle"},"geometry":{"type":"Point","coordinates":[1,2]}})")),
      HasSubstr("a Point obstacle needs radius_m"));
  EXPECT_THAT(err(local_field("")), HasSubstr("no rows and no boundary recognised in 0 features"));
  EXPECT_THAT(err(local_field(kSquare + "," + kSquare)), HasSubstr("feature 1 (boundary): a second boundary"));
  EXPECT_THAT(err(R"({"type":"FeatureCollection","rowpilot":{"frame":"utm"},"features":[]})"), HasSubstr("rowpilot.frame"));
  // Deep nesting is refused while parsing, before anything recurses over it.
  const std::string deep =
      R"({"type":"FeatureCollection","features":[{"type":"Feature","properties":{"role":"boundary"},"geometry":{"type":"Polygon","coordinates":)" +
      std::string(100000, '[') + std::string(100000, ']') + "}}]}";
  EXPECT_THAT(err(deep), HasSubstr("nested deeper than 32 levels"));
}

TEST(GeoJson, HugeAndMissingFilesAreRefusedBeforeReading) {
  const auto path = test::temp_file("huge.geojson", "");
  std::filesystem::resize_file(path, kMaxFieldFileBytes + 1);  // sparse: no disk used
  EXPECT_THAT(test::error_of([&] { (void)load_field_geojson(path); }), HasSubstr("MiB is larger than"));
  std::filesystem::remove(path);
  EXPECT_THAT(test::error_of([] { (void)load_field_geojson("/nonexistent/field.geojson"); }),
              HasSubstr("/nonexistent/field.geojson: cannot read field file"));
}

TEST(GeoJson, RowBlocksExpandAnAbLine) {
  const Field f = parse(local_field(
      kSquare +
      R"(,{"type":"Feature","properties":{"role":"row_block","id":"ab","spacing_m":2.0,"count":5},"geometry":{"type":"LineString","coordinates":[[5,5],[45,5]]}})"));
  ASSERT_EQ(f.rows.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_NEAR(f.rows[k].line.front().y(), 5.0 + 2.0 * static_cast<double>(k), 1e-12);
    EXPECT_EQ(f.rows[k].block, "ab");
  }
}

}  // namespace
}  // namespace rowpilot::maps

namespace rowpilot::maps {
namespace {

TEST(GeoJson, ReviewedEdgeCasesGiveErrorsOrSaneFields) {
  // A boundary without positions and no origin: an error, not a crash.
  EXPECT_THAT(
      test::error_of([] {
        (void)parse(
            R"({"type":"FeatureCollection","features":[{"type":"Feature","properties":{"role":"boundary"},"geometry":{"type":"Polygon","coordinates":[]}}]})");
      }),
      HasSubstr("field.geojson"));
  // A single row without a boundary gets an area around it, not a circle at one end.
  const Field one = parse(local_field(row(10, "only")));
  EXPECT_TRUE(bg::within(one.rows.front().line, one.boundary));
  // Non-string members are named.
  EXPECT_THAT(
      test::error_of([] {
        (void)parse(local_field(
            kSquare +
            R"(,{"type":"Feature","properties":{"role":"row_block","spacing_m":2,"count":2,"side":1},"geometry":{"type":"LineString","coordinates":[[5,5],[45,5]]}})"));
      }),
      HasSubstr("feature 1 (row_block): 'side' must be a string"));
}

TEST(Geometry, SamplingAndResamplingIgnoreRepeatedVertices) {
  const Polyline l{{0, 0}, {10, 0}, {10, 0}};
  EXPECT_NEAR(sample_at(l, 11.0).point.x, 10.0, 1e-12);
  EXPECT_NEAR(sample_at(l, 10.0).point.x, 10.0, 1e-12);
  const Polyline r = resample(l, 0.3);
  EXPECT_NEAR(bg::get<0>(r.back()), 10.0, 1e-12);
  for (std::size_t i = 0; i + 1 < r.size(); ++i) EXPECT_LE(bg::get<0>(r[i]), bg::get<0>(r[i + 1]) + 1e-12);
  EXPECT_NEAR(length_m(r), 10.0, 1e-9);
}

}  // namespace
}  // namespace rowpilot::maps
