// The occupancy grid and the signed distance field against brute force.

#include "rowpilot/maps/grid.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "map_test_support.hpp"
#include "rowpilot/maps/generator.hpp"

namespace rowpilot::maps {
namespace {

Field small_field() {
  SyntheticFieldSpec spec;
  spec.rows = 3;
  spec.length_m = 12.0;
  spec.headland_m = 3.0;
  spec.obstacles = 2;
  spec.seed = 4;
  return generate_field(spec);
}

TEST(Grid, CellsInsideTheBoundaryAreFreeUnlessBlocked) {
  const Field f = small_field();
  RasterOptions o;
  o.resolution_m = 0.1;
  const OccupancyGrid g = rasterize(f, o);
  std::mt19937 rng(2);
  int checked = 0;
  for (int iy = 0; iy < g.spec().height; ++iy) {
    for (int ix = 0; ix < g.spec().width; ++ix) {
      const Point c = to_point(g.spec().centre(ix, iy));
      bool blocked = !bg::within(c, f.boundary);
      for (const Obstacle& ob : f.obstacles) blocked = blocked || bg::within(c, ob.shape);
      // A canopy is every point within half the row width of its plant line
      // (round past the last plant); its polygons are exact to 5 mm.
      double edge = bg::distance(c, ring_line(f.boundary.outer()));
      for (const Row& r : f.rows) {
        const double d = bg::distance(c, r.line) - 0.5 * r.width_m;
        blocked = blocked || d <= 0.0;
        edge = std::min(edge, std::abs(d) - 0.005);
      }
      for (const Obstacle& ob : f.obstacles) edge = std::min(edge, bg::distance(c, ring_line(ob.shape.outer())));
      if (edge < 1e-6) continue;  // a centre on an edge may fall either way
      ASSERT_EQ(g.occupied(ix, iy), blocked) << ix << ", " << iy;
      ++checked;
    }
  }
  EXPECT_GT(checked, 10000);
}

TEST(DistanceField, MatchesBruteForceAtEveryCell) {
  const Field f = small_field();
  RasterOptions o;
  o.resolution_m = 0.25;
  const OccupancyGrid g = rasterize(f, o);
  const DistanceField d(g);
  const GridSpec& s = g.spec();
  std::vector<Vec2> occupied, free;
  for (int iy = 0; iy < s.height; ++iy) {
    for (int ix = 0; ix < s.width; ++ix) (g.occupied(ix, iy) ? occupied : free).push_back(s.centre(ix, iy));
  }
  ASSERT_FALSE(occupied.empty());
  ASSERT_FALSE(free.empty());
  for (int iy = 0; iy < s.height; ++iy) {
    for (int ix = 0; ix < s.width; ++ix) {
      const Vec2 c = s.centre(ix, iy);
      double best = INFINITY;
      for (const Vec2& q : g.occupied(ix, iy) ? free : occupied) best = std::min(best, (q - c).norm());
      const double expected = g.occupied(ix, iy) ? -best : best;
      ASSERT_NEAR(d.at(ix, iy), expected, 1e-9) << ix << ", " << iy;
    }
  }
}

TEST(DistanceField, AgreesWithTheTrueGeometryWithinOneCell) {
  const Field f = small_field();
  RasterOptions o;
  o.resolution_m = 0.1;
  o.rows_block = false;
  const DistanceField d(rasterize(f, o));
  std::mt19937 rng(9);
  const Box box = bg::return_envelope<Box>(f.boundary);
  std::uniform_real_distribution<double> x(box.min_corner().x(), box.max_corner().x()), y(box.min_corner().y(), box.max_corner().y());
  for (int i = 0; i < 2000; ++i) {
    const Point p{x(rng), y(rng)};
    if (!bg::within(p, f.boundary)) continue;
    bool in_obstacle = false;
    double truth = bg::distance(p, ring_line(f.boundary.outer()));
    for (const Obstacle& ob : f.obstacles) {
      in_obstacle = in_obstacle || bg::within(p, ob.shape);
      truth = std::min(truth, bg::distance(p, ring_line(ob.shape.outer())));
    }
    if (in_obstacle) continue;
    ASSERT_NEAR(d.bilinear(to_vec(p)), truth, 1.5 * o.resolution_m) << p.x() << ", " << p.y();
    ASSERT_NEAR(d.bicubic(to_vec(p)).distance_m, truth, 1.5 * o.resolution_m);
  }
}

TEST(DistanceField, InterpolationPassesThroughCellCentresAndPointsUphill) {
  const Field f = small_field();
  const DistanceField d(rasterize(f, {}));
  const GridSpec& s = d.spec();
  for (int iy = 2; iy < s.height - 2; iy += 7) {
    for (int ix = 2; ix < s.width - 2; ix += 7) {
      ASSERT_NEAR(d.bilinear(s.centre(ix, iy)), d.at(ix, iy), 1e-9);
      ASSERT_NEAR(d.bicubic(s.centre(ix, iy)).distance_m, d.at(ix, iy), 1e-9);
    }
  }
  // Moving inwards from the west boundary edge the distance grows: positive x gradient.
  const Box box = bg::return_envelope<Box>(f.boundary);
  const Vec2 p{box.min_corner().x() + 1.0, 0.5 * (box.min_corner().y() + box.max_corner().y())};
  EXPECT_GT(d.bicubic(p).gradient.x, 0.5);
  EXPECT_TRUE(std::isinf(d.bilinear({NAN, 0.0})));
}

TEST(Grid, RefusesAnAbsurdResolution) {
  const Field f = small_field();
  RasterOptions o;
  o.resolution_m = 1e-4;
  EXPECT_THAT(test::error_of([&] { (void)rasterize(f, o); }), testing::HasSubstr("too large"));
}

}  // namespace
}  // namespace rowpilot::maps
