// Low crop: the shapes the wheels keep clear of while the body passes over
// them, measured exactly, and the footprint checker's use of them.

#include "rowpilot/maps/low_crop.hpp"

#include <gtest/gtest.h>

#include <random>
#include <type_traits>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/maps/footprint.hpp"
#include "support/test_data.hpp"

namespace rowpilot::maps {
namespace {

Row straight_row(std::string id, Vec2 a, Vec2 b, double width) {
  Row r;
  r.id = std::move(id);
  r.line = {to_point(a), to_point(b)};
  r.width_m = width;
  return r;
}

// The checker keeps a reference to its distance field: built from a
// temporary it would dangle, so that does not compile.
static_assert(std::is_constructible_v<FootprintChecker, const DistanceField&, const Geometry&, double>);
static_assert(!std::is_constructible_v<FootprintChecker, DistanceField&&, const Geometry&, double>);

TEST(LowCrop, DistancesAreTheCanopiesOwn) {
  Row plain = straight_row("plain", {0, 0}, {10, 3}, 0.3);
  plain.line.insert(plain.line.begin() + 1, Point{5, 0.5});  // a bend
  Row outlined = straight_row("outlined", {0, 4}, {10, 4}, 0.0);
  outlined.outline = Polygon{};
  outlined.outline->outer() = {{0, 3.8}, {10, 3.7}, {10, 4.3}, {5, 4.1}, {0, 4.2}, {0, 3.8}};
  bg::correct(*outlined.outline);
  const LowCrop low({&plain, &outlined}, nullptr);
  EXPECT_EQ(low.shapes(), 2u);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> x(-1.0, 11.0), y(-1.0, 5.0);
  constexpr double kReach = 0.8;
  for (int i = 0; i < 2000; ++i) {
    const Vec2 p{x(rng), y(rng)};
    const double expected = std::min({canopy_distance_m(plain, p), canopy_distance_m(outlined, p), kReach});
    const double got = low.distance_m(p, kReach);
    if (expected >= 0.0) {
      EXPECT_NEAR(got, expected, 1e-9) << p.x << ", " << p.y;
    } else {
      EXPECT_LE(got, 0.0) << p.x << ", " << p.y;  // inside: only the sign is promised
    }
  }
}

TEST(LowCrop, LowVoxelCellsAreBoxes) {
  OctomapProjection o;
  o.spec.origin_m = {1.0, 2.0};
  o.spec.resolution_m = 0.1;
  o.spec.width = 10;
  o.spec.height = 5;
  o.low.assign(o.spec.size(), 0);
  for (int ix = 2; ix <= 4; ++ix) o.low[o.spec.index(ix, 1)] = 1;  // x in [1.2, 1.5), y in [2.1, 2.2)
  o.low[o.spec.index(9, 4)] = 1;                                   // x in [1.9, 2.0), y in [2.4, 2.5)
  const LowCrop low({}, &o);
  EXPECT_EQ(low.shapes(), 2u);
  EXPECT_NEAR(low.distance_m({1.35, 2.5}, 1.0), 0.3, 1e-9);                  // above the run
  EXPECT_NEAR(low.distance_m({1.0, 2.15}, 1.0), 0.2, 1e-9);                  // west of it
  EXPECT_NEAR(low.distance_m({1.6, 2.3}, 1.0), std::hypot(0.1, 0.1), 1e-9);  // off a corner
  EXPECT_LE(low.distance_m({1.3, 2.15}, 1.0), 0.0);                          // on it
  EXPECT_NEAR(low.distance_m({2.3, 2.45}, 1.0), 0.3, 1e-9);                  // east of the single cell
  EXPECT_NEAR(low.distance_m({5.0, 5.0}, 1.0), 1.0, 1e-12);                  // beyond reach
}

TEST(LowCrop, TheBodyPassesOverAndTheWheelsDoNot) {
  // An open 10 x 10 m grid and a strip of low crop 0.2 m wide running east.
  OccupancyGrid grid(GridSpec{{0, 0}, 0.1, 100, 100}, false);
  const DistanceField df(grid);
  Row strip = straight_row("strip", {2, 5}, {8, 5}, 0.2);
  const auto low = std::make_shared<const LowCrop>(std::vector<const Row*>{&strip}, nullptr);
  const Geometry g = test::paper_prototype().geometry;
  const FootprintChecker body_only(df, g, 0.02);
  const FootprintChecker with_wheels(df, g, 0.02, low);
  // Straddling the strip, along it: the wheels are 0.22 - 0.1 m off it.
  const Pose2 straddling{5.0, 5.0, 0.0};
  EXPECT_TRUE(with_wheels.free(straddling));
  const double wheel_room = 0.5 * g.track_m - 0.1 - std::hypot(g.wheel_radius_m, 0.5 * g.wheel_width_m) - 0.02;
  EXPECT_NEAR(with_wheels.wheel_clearance(straddling), wheel_room, 1e-9);
  // Shifted so that the left wheels stand on it.
  EXPECT_TRUE(body_only.free({5.0, 4.78, 0.0}));
  EXPECT_FALSE(with_wheels.free({5.0, 4.78, 0.0}));
  // Across it: free with the strip between the axles, not under the front wheels.
  EXPECT_TRUE(with_wheels.free({5.0, 5.0, kPi / 2}));
  EXPECT_FALSE(with_wheels.free({5.0, 5.0 - 0.5 * g.wheelbase_m, kPi / 2}));
  EXPECT_TRUE(body_only.free({5.0, 5.0 - 0.5 * g.wheelbase_m, kPi / 2}));
  // Past the strip's end the wheels are clear again.
  EXPECT_TRUE(with_wheels.free({8.0 + 0.1 + 0.25 + 0.1, 5.0, kPi / 2}));
  // An empty LowCrop checks nothing more.
  const FootprintChecker empty(df, g, 0.02, std::make_shared<const LowCrop>(std::vector<const Row*>{}, nullptr));
  EXPECT_FALSE(empty.low_crop());
  EXPECT_TRUE(empty.free({5.0, 5.0, kPi / 2}));
}

}  // namespace
}  // namespace rowpilot::maps
