// Every real field of examples/fields loads; WKT and ISO 11783 specifics.

#include "rowpilot/maps/field_io.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "map_test_support.hpp"
#include "rowpilot/maps/generator.hpp"
#include "rowpilot/maps/geojson.hpp"

namespace rowpilot::maps {
namespace {

using testing::HasSubstr;

TEST(Formats, EveryRealFieldLoads) {
  struct Case {
    const char* file;
    double area_m2;  // as the source states it, or measured once
    double tol;
  };
  for (const Case& c : {Case{"jojos_vineyard.geojson", 36548.0, 100.0}, Case{"fields2cover_test.json", 35955.0, 100.0},
                        Case{"fields2cover_test.kml", 35955.0, 100.0}, Case{"ee_field_103.wkt", 6800.0, 200.0},  // "about 0.68 ha"
                        Case{"example_de_nrw.json", 16300.0, 100.0},  // fiboa metrics:area 1.63 ha
                        Case{"TASKDATA.XML", 3629.0, 30.0}}) {        // PFD D = 3629 m2
    const Field f = load_field(test::source_path(std::string("examples/fields/") + c.file));
    EXPECT_NEAR(bg::area(f.boundary), c.area_m2, c.tol) << c.file;
    EXPECT_TRUE(f.origin.has_value()) << c.file;
  }
}

TEST(Formats, TheDocumentedExampleLoads) {
  const Field f = load_field(test::source_path("examples/fields/example_local.geojson"));
  EXPECT_EQ(f.name, "example");
  EXPECT_EQ(f.rows.size(), 2u);
  EXPECT_EQ(f.rows[1].missing.size(), 1u);
  EXPECT_EQ(f.obstacles.size(), 1u);
  EXPECT_EQ(f.no_go.size(), 1u);
  EXPECT_EQ(f.entrances.size(), 1u);
  EXPECT_EQ(f.guidance.size(), 1u);
  EXPECT_FALSE(f.origin);
}

TEST(Formats, IsoXmlGuidanceBecomesRows) {
  const Field f = load_field(test::source_path("examples/fields/TASKDATA.XML"));
  EXPECT_EQ(f.name, "Blt");
  std::size_t ab = 0, aplus = 0, curve = 0;
  for (const GuidanceLine& g : f.guidance) {
    ab += g.pattern == "AB";
    aplus += g.pattern == "A+";
    curve += g.pattern == "curve";
  }
  EXPECT_EQ(ab, 2u);
  EXPECT_EQ(aplus, 2u);
  EXPECT_EQ(curve, 2u);
  // Rows parallel to the AB line "blt", one through it.
  const GuidanceLine* line = nullptr;
  for (const GuidanceLine& g : f.guidance) {
    if (g.name == "blt") line = &g;
  }
  ASSERT_NE(line, nullptr);
  FillSpec fill;
  fill.heading = RowHeading::reference;
  fill.reference_line = line->line;
  fill.spacing_m = 3.0;
  fill.headland_m = 4.0;
  const Field planted = fill_with_rows(f, fill);
  ASSERT_GT(planted.rows.size(), 5u);
  const Vec2 a = to_vec(line->line.front()), b = to_vec(line->line.back());
  const Vec2 d = (b - a) * (1.0 / (b - a).norm());
  for (const Row& r : planted.rows) {
    const Vec2 rd = to_vec(r.line.back()) - to_vec(r.line.front());
    EXPECT_NEAR(std::abs(d.cross(rd * (1.0 / rd.norm()))), 0.0, 1e-9);
    // Lateral offset from the AB line: a whole number of spacings.
    const double off = d.cross(to_vec(r.line.front()) - a) / 3.0;
    EXPECT_NEAR(off, std::round(off), 1e-6);
  }
}

TEST(Formats, IsoXmlTextInLatin1IsReadAsUtf8AndWrittenBack) {
  // Found by the field fuzzer: a name in ISO 8859-1 in a file that declares
  // UTF-8 made the GeoJSON writer throw. "Bl\xe9" is "Blé" in ISO 8859-1.
  const std::string xml =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?><ISO11783_TaskData><PFD A=\"PFD1\" C=\"Bl\xe9 Nord\">"
      "<PLN A=\"1\"><LSG A=\"1\"><PNT A=\"2\" C=\"51.0\" D=\"7.0\"/><PNT A=\"2\" C=\"51.0\" D=\"7.001\"/>"
      "<PNT A=\"2\" C=\"51.001\" D=\"7.001\"/><PNT A=\"2\" C=\"51.001\" D=\"7.0\"/><PNT A=\"2\" C=\"51.0\" D=\"7.0\"/>"
      "</LSG></PLN></PFD></ISO11783_TaskData>";
  const Field f = parse_field_isoxml(xml, "latin1.xml");
  EXPECT_EQ(f.name, "Bl\u00e9 Nord");
  EXPECT_EQ(parse_field_geojson(to_geojson(f), "written.geojson").name, f.name);
  // Valid UTF-8 is kept as it is.
  std::string utf8 = xml;
  utf8.replace(utf8.find("Bl\xe9"), 3, "Bl\u00e9");
  EXPECT_EQ(parse_field_isoxml(utf8, "utf8.xml").name, "Bl\u00e9 Nord");
}

TEST(Formats, MalformedFilesNameTheProblem) {
  EXPECT_THAT(test::error_of([] { (void)parse_field_wkt("POLYGON ((0 0, 1 0, 1 1", "f.wkt"); }), HasSubstr("f.wkt: not a WKT"));
  EXPECT_THAT(test::error_of([] { (void)parse_field_wkt("POLYGON ((0 0, 100 0, 100 100, 0 100))", "f.wkt"); }),
              HasSubstr("ring is not closed"));
  // Found by the field fuzzer: a coordinate beyond double's range, and a
  // self-crossing ring that every loader now refuses as GeoJSON does.
  EXPECT_THAT(test::error_of([] { (void)parse_field_wkt("POLYGON ((0 0, 1e300 0, 1 1, 0 0))", "f.wkt"); }),
              HasSubstr("f.wkt: a coordinate is beyond 10000000"));
  EXPECT_THAT(
      test::error_of([] {
        (void)parse_field_geojson(
            R"({"type":"FeatureCollection","rowpilot":{"frame":"local"},"features":[{"type":"Feature","properties":{"role":"boundary"},"geometry":{"type":"Polygon","coordinates":[[[0,0],[1e300,0],[1,1],[0,0]]]}}]})",
            "f.geojson");
      }),
      HasSubstr("a local coordinate is beyond 10000000 m"));
  EXPECT_THAT(test::error_of([] { (void)parse_field_wkt("POLYGON ((0 0, 10 10, 10 0, 0 10, 0 0))", "f.wkt"); }),
              HasSubstr("f.wkt: boundary: the polygon crosses itself"));
  const Field local = parse_field_wkt("POLYGON ((0 0, 100 0, 100 100, 0 100, 0 0))\n", "f.wkt");
  EXPECT_NEAR(bg::area(local.boundary), 1e4, 1e-9);
  EXPECT_FALSE(local.origin);
  EXPECT_THAT(test::error_of([] { (void)parse_field_isoxml("<ISO11783_TaskData><PFD", "t.xml"); }), HasSubstr("t.xml: not XML"));
  EXPECT_THAT(test::error_of([] { (void)parse_field_isoxml("<Other/>", "t.xml"); }), HasSubstr("not an ISO 11783-10 TaskData"));
  EXPECT_THAT(test::error_of([] { (void)parse_field_isoxml("<ISO11783_TaskData><PFD C=\"x\"/></ISO11783_TaskData>", "t.xml"); }),
              HasSubstr("has no boundary polygon"));
  EXPECT_THAT(test::error_of([] {
                (void)parse_field_isoxml(
                    "<ISO11783_TaskData><PFD C=\"x\"><PLN A=\"1\"><LSG A=\"1\"><PNT A=\"2\" C=\"95\" D=\"1\"/>"
                    "</LSG></PLN></PFD></ISO11783_TaskData>",
                    "t.xml");
              }),
              HasSubstr("t.xml"));
  const auto empty = test::temp_file("empty.geojson", "  \n");
  EXPECT_THAT(test::error_of([&] { (void)load_field(empty); }), HasSubstr("empty.geojson: the file is empty"));
}

}  // namespace
}  // namespace rowpilot::maps
