// AGRIDS vineyards as the AGRIDS tool exports them and in the simplified
// variant, and files of an unknown schema refused rather than misread.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "map_test_support.hpp"
#include "rowpilot/maps/field_io.hpp"
#include "rowpilot/maps/field_summary.hpp"
#include "rowpilot/maps/geojson.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "support/test_data.hpp"

namespace rowpilot::maps {
namespace {

using testing::AllOf;
using testing::HasSubstr;

const Field& native() {
  static const Field f = load_field(test::source_path("examples/fields/jojo_agrids.geojson"));
  return f;
}

double distance_to_row_end(const Field& f, Vec2 p) {
  double best = INFINITY;
  for (const Row& r : f.rows) best = std::min({best, (p - to_vec(r.line.front())).norm(), (p - to_vec(r.line.back())).norm()});
  return best;
}

TEST(Agrids, TheNativeExportLoadsEveryRowBlockAnchorAndEntrance) {
  const Field& f = native();
  ASSERT_EQ(f.rows.size(), 92u);
  ASSERT_EQ(f.blocks.size(), 10u);
  EXPECT_EQ(f.mid_row_lines.size(), 91u);
  EXPECT_EQ(f.entrances.size(), 3u);
  EXPECT_EQ(f.no_go.size(), 1u);  // the conservation area
  // 184 anchor posts, 184 anchor wires, the building, a toilet, a sceptic tank and a chemical store.
  EXPECT_EQ(f.obstacles.size(), 184u + 184u + 1u + 3u);
  EXPECT_TRUE(f.boundary_derived);
  std::set<std::string> block_ids, names;
  for (const Block& b : f.blocks) block_ids.insert(b.id), names.insert(b.name);
  EXPECT_TRUE(names.contains("Pinot Noir"));
  std::map<std::string, int> rows_per_block;
  for (const Row& r : f.rows) {
    // Ids are the vineyard's own (user_defined_id), blocks those of the block polygons.
    EXPECT_EQ(r.id.find_first_of("0123456789abcdef") != std::string::npos && r.id.size() < 12, true) << r.id;
    EXPECT_TRUE(block_ids.contains(r.block)) << r.id << " in " << r.block;
    ++rows_per_block[r.block];
    // Every row has its under-vine outline, which holds its plant line.
    ASSERT_TRUE(r.outline.has_value()) << r.id;
    EXPECT_NEAR(r.width_m, 0.89, 0.1) << r.id;
    EXPECT_GT(bg::area(*r.outline), 0.8 * r.width_m * length_m(r.line)) << r.id;
    EXPECT_LT(canopy_distance_m(r, sample_at(r.line, 0.5 * length_m(r.line)).point), 0.0) << r.id;
  }
  EXPECT_EQ(rows_per_block["2019-a-3"], 23);
  // Anchors sit at the row ends: posts about 2 m beyond one, wires reaching back to it.
  std::size_t posts = 0, wires = 0, anchors = 0;
  for (const Obstacle& o : f.obstacles) {
    if (is_anchor(o)) {
      ++anchors;
      // Each anchor knows its row, which the file names by its vine_row_id.
      const bool known = std::any_of(f.rows.begin(), f.rows.end(), [&](const Row& r) { return r.id == o.row; });
      EXPECT_TRUE(known) << o.id << " of row '" << o.row << "'";
      EXPECT_EQ(describe(o), o.kind + " of row '" + o.row + "' ('" + o.id + "')");
    }
    if (o.id.find("anchor_post_") != std::string::npos) {
      EXPECT_EQ(o.kind, "anchor post");
      ++posts;
      Point c;
      bg::centroid(o.shape, c);
      EXPECT_NEAR(distance_to_row_end(f, to_vec(c)), 2.0, 0.3) << o.id;
      EXPECT_NEAR(bg::area(o.shape), 3.14159 * 0.1 * 0.1, 0.005) << o.id;
    } else if (o.id.find("anchor_line_") != std::string::npos) {
      EXPECT_EQ(o.kind, "anchor wire");
      ++wires;
      double touches = INFINITY;
      for (const Row& r : f.rows) touches = std::min(touches, static_cast<double>(bg::distance(o.shape, r.line)));
      EXPECT_LT(touches, 0.01) << o.id;
    }
  }
  EXPECT_EQ(posts, 184u);
  EXPECT_EQ(wires, 184u);
  EXPECT_EQ(anchors, posts + wires);  // and not the building or the facilities
  // What is not read is counted, not listed feature by feature.
  EXPECT_LE(f.notes.size(), 3u);
  bool summarised = false;
  for (const std::string& n : f.notes) summarised = summarised || n.find("91 x AGRIDS mid-row areas") != std::string::npos;
  EXPECT_TRUE(summarised) << testing::PrintToString(f.notes);
}

TEST(Agrids, TheSimplifiedVariantReadsTheSameClasses) {
  const Field f = load_field(test::source_path("examples/fields/jojos_vineyard.geojson"));
  EXPECT_EQ(f.rows.size(), 92u);
  EXPECT_EQ(f.blocks.size(), 10u);
  EXPECT_EQ(f.entrances.size(), 3u);
  EXPECT_EQ(f.no_go.size(), 1u);
  EXPECT_EQ(f.obstacles.size(), 4u);  // the building and the three facilities
  // Its rows and the native export's are the same vineyard.
  const Field& n = native();
  std::size_t matched = 0;
  for (const Row& r : f.rows) {
    for (const Row& s : n.rows) {
      if (s.id == r.id) ++matched;
    }
  }
  EXPECT_GT(matched, 80u);
}

TEST(Agrids, LanesRunAlongTheMidRowLines) {
  const FieldLayout layout = derive_layout(native(), test::paper_prototype());
  const std::vector<MidRowCheck> checks = check_mid_row_lines(native(), layout);
  ASSERT_EQ(checks.size(), 91u);
  std::size_t along = 0;
  for (const MidRowCheck& c : checks) {
    if (c.covered_m >= 0.8 * c.length_m) ++along;
    // Where a lane runs beside the line, it is the aisle's middle within 5 cm.
    if (c.covered_m > 0.0) {
      EXPECT_LT(c.deviation_m, 0.05) << c.id;
    }
  }
  EXPECT_GE(along, 85u);
}

// map info's figures: the summary adds up what the layout and the checks say.
TEST(Agrids, SummaryAddsUpTheLayout) {
  const FieldLayout layout = derive_layout(native(), test::paper_prototype());
  const FieldSummary alone = summarize(native());
  EXPECT_FALSE(alone.layout);
  EXPECT_EQ(alone.notes, native().notes);
  const FieldSummary s = summarize(native(), &layout);
  EXPECT_EQ(s.rows, native().rows.size());
  EXPECT_LE(s.row_length_m.min, s.row_length_m.median);
  EXPECT_LE(s.row_length_m.median, s.row_length_m.max);
  EXPECT_GT(s.row_length_m.min, 0.0);
  EXPECT_NEAR(s.area_m2, bg::area(native().boundary), 1e-6);
  ASSERT_TRUE(s.layout);
  EXPECT_EQ(s.layout->between_lanes + s.layout->edge_lanes + s.layout->straddle_lanes, layout.lanes.size());
  EXPECT_EQ(s.layout->straddle_lanes, 0u);
  ASSERT_TRUE(s.layout->mid_row);
  const MidRowCoverage& mid = *s.layout->mid_row;
  ASSERT_EQ(mid.lines.size(), 91u);
  double length = 0.0, covered = 0.0, worst = 0.0;
  std::size_t short_lines = 0;
  for (const MidRowCheck& c : mid.lines) {
    length += c.length_m, covered += c.covered_m, worst = std::max(worst, c.deviation_m);
    if (c.covered_m < 0.9 * c.length_m) ++short_lines;
  }
  EXPECT_NEAR(mid.covered_pct, 100.0 * covered / length, 1e-9);
  EXPECT_DOUBLE_EQ(mid.worst_m, worst);
  // The loader's notes, the layout's, then one per line covered for less than 90 %.
  ASSERT_EQ(s.notes.size(), native().notes.size() + layout.notes.size() + short_lines);
  EXPECT_EQ(s.notes.front(), native().notes.front());
  for (std::size_t k = s.notes.size() - short_lines; k < s.notes.size(); ++k) EXPECT_THAT(s.notes[k], HasSubstr("mid-row line '"));
}

TEST(Agrids, CanopyOutlinesRoundTrip) {
  Field f = native();
  const std::string text = to_geojson(f);
  const Field back = parse_field_geojson(text, "written.geojson");
  ASSERT_EQ(back.rows.size(), f.rows.size());
  for (std::size_t k = 0; k < f.rows.size(); ++k) {
    ASSERT_TRUE(back.rows[k].outline.has_value());
    EXPECT_NEAR(bg::area(*back.rows[k].outline), bg::area(*f.rows[k].outline), 1e-3);
    EXPECT_NEAR(back.rows[k].width_m, f.rows[k].width_m, 1e-9);
  }
  EXPECT_EQ(back.blocks.size(), f.blocks.size());
  EXPECT_EQ(back.mid_row_lines.size(), f.mid_row_lines.size());
  ASSERT_EQ(back.obstacles.size(), f.obstacles.size());
  for (std::size_t k = 0; k < f.obstacles.size(); ++k) {
    EXPECT_EQ(back.obstacles[k].kind, f.obstacles[k].kind);
    EXPECT_EQ(back.obstacles[k].row, f.obstacles[k].row);
  }
}

std::string wgs84_collection(const std::string& features) { return R"({"type":"FeatureCollection","features":[)" + features + "]}"; }

TEST(Agrids, FilesOfAnotherSchemaAreRefusedNamingWhatWasNotUnderstood) {
  const auto err = [](const std::string& text) { return test::error_of([&] { (void)parse_field_geojson(text, "parcels.geojson"); }); };
  const std::string point =
      R"({"type":"Feature","properties":{"FLIK":"DENW1","kind":"tree"},"geometry":{"type":"Point","coordinates":[7.0,51.0]}})";
  const std::string line =
      R"({"type":"Feature","properties":{"FLIK":"DENW2"},"geometry":{"type":"LineString","coordinates":[[7.0,51.0],[7.001,51.0]]}})";
  EXPECT_THAT(err(wgs84_collection(point + "," + line)),
              AllOf(HasSubstr("parcels.geojson: no rows and no boundary recognised in 2 features"),
                    HasSubstr("no role (properties: FLIK, kind)"), HasSubstr("no role (properties: FLIK)")));
  // Rows, but most of the file not understood.
  const std::string row =
      R"({"type":"Feature","properties":{"vine_row_id":"a","user_defined_id":"r1"},"geometry":{"type":"LineString","coordinates":[[7.0,51.0],[7.001,51.0]]}})";
  EXPECT_THAT(err(wgs84_collection(row + "," + point + "," + point)), HasSubstr("2 of 3 features not understood"));
  // A canopy outline for a row the file does not have.
  const std::string canopy =
      R"({"type":"Feature","properties":{"under_vine_id":"zz_under_vine"},"geometry":{"type":"Polygon","coordinates":[[[7.0,51.0],[7.001,51.0],[7.001,51.00001],[7.0,51.0]]]}})";
  EXPECT_THAT(err(wgs84_collection(row + "," + canopy)), HasSubstr("row 'zz', which the file does not have"));
  // A boundary-only file with two polygons and nothing else is still a boundary.
  const std::string parcel =
      R"({"type":"Feature","properties":{"FLIK":"DENW3"},"geometry":{"type":"Polygon","coordinates":[[[7.0,51.0],[7.001,51.0],[7.001,51.001],[7.0,51.0]]]}})";
  const Field two = parse_field_geojson(wgs84_collection(parcel + "," + parcel), "parcels.geojson");
  EXPECT_GT(bg::area(two.boundary), 1000.0);
  ASSERT_EQ(two.notes.size(), 1u);
  EXPECT_THAT(two.notes.front(), HasSubstr("1 further polygons without a role ignored"));
}

}  // namespace
}  // namespace rowpilot::maps
