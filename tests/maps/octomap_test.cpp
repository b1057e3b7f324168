// OctoMap loading and its projection to the vehicle's traversability.

#include "rowpilot/maps/octomap_grid.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include "map_test_support.hpp"

namespace rowpilot::maps {
namespace {

constexpr double kRes = 0.1;

// Ground at z in [0, 0.1); a low crop column at x, y in [1.0, 1.2) up to 0.2 m;
// a tall post at x, y in [2.0, 2.1) up to 1.0 m.
std::filesystem::path make_tree(const std::string& name, bool binary) {
  octomap::OcTree tree(kRes);
  for (double x = 0.05; x < 3.0; x += kRes) {
    for (double y = 0.05; y < 3.0; y += kRes) tree.updateNode(octomap::point3d(float(x), float(y), 0.05f), true);
  }
  for (double x : {1.05, 1.15}) {
    for (double y : {1.05, 1.15}) {
      for (double z : {0.15}) tree.updateNode(octomap::point3d(float(x), float(y), float(z)), true);
    }
  }
  for (double z = 0.15; z < 1.0; z += kRes) tree.updateNode(octomap::point3d(2.05f, 2.05f, float(z)), true);
  const auto path = std::filesystem::temp_directory_path() / "rowpilot_map_tests" / name;
  std::filesystem::create_directories(path.parent_path());
  if (binary)
    tree.writeBinary(path.string());
  else
    tree.write(path.string());
  return path;
}

TEST(Octomap, BlocksExactlyTheCellsAboveTheClearance) {
  for (const bool binary : {true, false}) {
    const auto path = make_tree(binary ? "tree.bt" : "tree.ot", binary);
    const OctomapProjection p = project_octomap(path, 0.25, kRes);
    EXPECT_NEAR(p.ground_z_m, 0.0, 1e-6);
    for (int iy = 0; iy < p.spec.height; ++iy) {
      for (int ix = 0; ix < p.spec.width; ++ix) {
        const Vec2 c = p.spec.centre(ix, iy);
        const bool post = c.x > 2.0 && c.x < 2.1 && c.y > 2.0 && c.y < 2.1;
        const bool crop = c.x > 1.0 && c.x < 1.2 && c.y > 1.0 && c.y < 1.2;
        ASSERT_EQ(p.tall[p.spec.index(ix, iy)] != 0, post) << ix << ", " << iy;
        ASSERT_EQ(p.low[p.spec.index(ix, iy)] != 0, crop) << ix << ", " << iy;
      }
    }
    // A taller vehicle clearance turns the post into something to straddle.
    const OctomapProjection high = project_octomap(path, 1.5, kRes);
    EXPECT_EQ(std::count(high.tall.begin(), high.tall.end(), 1), 0);
  }
}

TEST(Octomap, TallCellsBlockAFieldGrid) {
  const auto path = make_tree("tree2.bt", true);
  const OctomapProjection p = project_octomap(path, 0.25, kRes);
  GridSpec spec{{0.0, 0.0}, 0.05, 60, 60};
  OccupancyGrid grid(spec, false);
  block_tall_cells(grid, p);
  EXPECT_EQ(grid.count_occupied(), 4u);  // the 0.1 m post covers 2 x 2 cells of 0.05 m
  EXPECT_TRUE(grid.occupied(41, 41));
}

TEST(Octomap, RealFileLoadsAndBadFilesAreRefused) {
  const OctomapProjection p = project_octomap(test::source_path("examples/fields/geb079.bt"), 0.25, 0.2);
  EXPECT_NEAR(p.octree_resolution_m, 0.08, 1e-6);
  EXPECT_GT(p.occupied_leaves, 100000u);
  EXPECT_GT(std::count(p.tall.begin(), p.tall.end(), 1), 1000);

  std::ifstream in(test::source_path("examples/fields/geb079.bt"), std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  for (const std::size_t keep : {std::size_t{10}, std::size_t{200}, std::size_t{5000}, bytes.size() / 2}) {
    const auto cut = test::temp_file("truncated.bt", bytes.substr(0, keep));
    EXPECT_THAT(test::error_of([&] { (void)project_octomap(cut, 0.25, 0.2); }), testing::HasSubstr("truncated.bt"))
        << "kept " << keep << " bytes";
  }
  const auto text = test::temp_file("not_a_tree.bt", "hello\nworld\n");
  EXPECT_THAT(test::error_of([&] { (void)project_octomap(text, 0.25, 0.2); }), testing::HasSubstr("not an OctoMap file"));
  EXPECT_THAT(test::error_of([&] { (void)project_octomap("/nonexistent.bt", 0.25, 0.2); }), testing::HasSubstr("cannot open"));
}

}  // namespace
}  // namespace rowpilot::maps

namespace rowpilot::maps {
namespace {

TEST(Octomap, AFieldThatNamesAnOctomapRasterizesItsTallCells) {
  const auto tree = make_tree("field_tree.bt", true);
  Field f;
  f.boundary.outer() = {{0, 0}, {3, 0}, {3, 3}, {0, 3}, {0, 0}};
  bg::correct(f.boundary);
  f.octomap_path = tree.string();
  RasterOptions o;
  o.resolution_m = 0.05;
  o.padding_m = 0.0;
  OccupancyGrid grid = rasterize(f, o);
  const std::size_t without = grid.count_occupied();
  block_tall_cells(grid, project_octomap(*f.octomap_path, 0.25, o.resolution_m));
  EXPECT_EQ(grid.count_occupied(), without + 4);
}

}  // namespace
}  // namespace rowpilot::maps

namespace rowpilot::maps {
namespace {

TEST(Octomap, AVoxelSmallerThanACellStillBlocksIt) {
  const auto path = make_tree("small_voxels.bt", true);
  // 0.25 m cells over 0.1 m voxels: the post's single column must still show.
  const OctomapProjection p = project_octomap(path, 0.25, 0.25);
  EXPECT_GE(std::count(p.tall.begin(), p.tall.end(), 1), 1);
}

}  // namespace
}  // namespace rowpilot::maps
