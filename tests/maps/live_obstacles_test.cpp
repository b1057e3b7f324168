// Obstacles reported while driving: the same id replaces, a clear or the
// end of a lifetime removes, a bad report changes nothing and says why, and
// the footprint's clearance is the exact distance, from the body or, for an
// obstacle lower than the ground clearance, from the wheels.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "rowpilot/core/angles.hpp"
#include "rowpilot/maps/live_obstacles.hpp"
#include "support/test_data.hpp"

namespace rowpilot::maps {
namespace {

using testing::HasSubstr;

TEST(LiveObstacles, TheSameIdReplacesAClearOrALifetimeRemoves) {
  ObstacleSet set;
  EXPECT_FALSE(set.apply(disc_obstacle("dog", {1.0, 2.0}, 0.3, 5.0), 10.0));
  EXPECT_FALSE(set.apply(polygon_obstacle("trailer", {{5, 0}, {7, 0}, {7, 2}, {5, 2}}), 10.0));
  ASSERT_EQ(set.obstacles().size(), 2u);
  EXPECT_EQ(*set.obstacles()[0].expires_s, 15.0);
  EXPECT_FALSE(set.obstacles()[1].expires_s);  // until cleared
  const auto v = set.version();
  EXPECT_FALSE(set.apply(disc_obstacle("dog", {3.0, 2.0}, 0.3, 5.0), 12.0));  // it moved
  ASSERT_EQ(set.obstacles().size(), 2u);
  EXPECT_NEAR(set.obstacles()[0].centre.x, 3.0, 1e-12);
  EXPECT_EQ(*set.obstacles()[0].expires_s, 17.0);
  EXPECT_GT(set.version(), v);
  EXPECT_TRUE(set.expire(16.9).empty());
  EXPECT_EQ(set.expire(17.0), std::vector<std::string>{"dog"});
  EXPECT_FALSE(set.apply(clear_obstacle("nobody"), 18.0));  // nothing to clear: applied, no change
  const auto w = set.version();
  EXPECT_FALSE(set.apply(clear_obstacle("trailer"), 18.0));
  EXPECT_TRUE(set.empty());
  EXPECT_GT(set.version(), w);
  EXPECT_FALSE(set.apply(disc_obstacle("a", {0, 0}, 1.0), 0.0));
  EXPECT_FALSE(set.apply(disc_obstacle("b", {9, 0}, 1.0), 0.0));
  EXPECT_FALSE(set.apply(clear_all_obstacles(), 1.0));
  EXPECT_TRUE(set.empty());
}

TEST(LiveObstacles, ABadReportChangesNothingAndSaysWhy) {
  Polygon field;
  for (const auto& [x, y] : {std::pair{0.0, 0.0}, {50.0, 0.0}, {50.0, 30.0}, {0.0, 30.0}, {0.0, 0.0}}) field.outer().emplace_back(x, y);
  ObstacleSet set(field);
  ASSERT_FALSE(set.apply(disc_obstacle("post", {10, 10}, 0.2), 0.0));
  const auto v = set.version();
  const double nan = std::nan("");
  const std::vector<std::pair<ObstacleReport, std::string>> bad = {
      {disc_obstacle("", {1, 1}, 0.2), "an obstacle id is 1 to 64"},
      {disc_obstacle("a b", {1, 1}, 0.2), "(got 'a b')"},
      {disc_obstacle(std::string(65, 'x'), {1, 1}, 0.2), "1 to 64"},
      {disc_obstacle("p", {nan, 1}, 0.2), "obstacle 'p': the centre is not finite"},
      {disc_obstacle("p", {1e39, 1}, 0.2), "beyond 1e6 m of the field's origin"},
      {disc_obstacle("p", {1, 1}, 0.0), "the radius must be in (0, 50] m"},
      {disc_obstacle("p", {1, 1}, 51.0), "the radius"},
      {disc_obstacle("p", {1, 1}, 0.2, -1.0), "the lifetime must be in [0, 86400] s"},
      {disc_obstacle("p", {1, 1}, 0.2, 0.0, nan), "the height must be in [0, 100] m"},
      {polygon_obstacle("q", {{0, 0}, {1, 0}}), "a polygon has 3 to 64 vertices"},
      {polygon_obstacle("q", {{0, 0}, {1, 1}, {1, 0}, {0, 1}}), "the polygon crosses itself"},
      {polygon_obstacle("q", {{0, 0}, {1, 1}, {2, 2}}), "the polygon has no area"},
      {polygon_obstacle("q", {{0, 0}, {1, nan}, {2, 2}}), "a vertex is not finite"},
      {disc_obstacle("far", {80, 10}, 0.5), "obstacle 'far' lies outside the field's boundary"},
      {clear_obstacle("a b"), "an obstacle id"},
  };
  for (const auto& [report, why] : bad) {
    const auto refused = set.apply(report, 1.0);
    ASSERT_TRUE(refused) << why;
    EXPECT_THAT(*refused, HasSubstr(why));
  }
  EXPECT_EQ(set.version(), v);
  ASSERT_EQ(set.obstacles().size(), 1u);
  // Either winding, and one that straddles the boundary, is taken.
  EXPECT_FALSE(set.apply(polygon_obstacle("cw", {{5, 5}, {5, 6}, {6, 6}, {6, 5}}), 1.0));
  EXPECT_FALSE(set.apply(disc_obstacle("edge", {50.5, 10}, 1.0), 1.0));
  EXPECT_GT(bg::area(set.obstacles()[1].shape), 0.99);
}

TEST(LiveObstacles, TheClearanceIsTheBodysOrForALowObstacleTheWheels) {
  const VehicleProfile p = test::paper_prototype();
  const Geometry& g = p.geometry;
  ObstacleSet set;
  // A square 1 m ahead of the body's front edge, and the same turned 90 degrees.
  ASSERT_FALSE(set.apply(polygon_obstacle("box", {{1.4, -0.1}, {1.6, -0.1}, {1.6, 0.1}, {1.4, 0.1}}), 0.0));
  const LiveObstacle& box = set.obstacles()[0];
  EXPECT_NEAR(obstacle_clearance(box, g, {0, 0, 0}), 1.4 - 0.5 * g.footprint_length_m, 1e-9);
  EXPECT_NEAR(obstacle_clearance(box, g, {1.5, -1.0, kPi / 2}), 0.9 - 0.5 * g.footprint_length_m, 1e-9);
  EXPECT_EQ(obstacle_clearance(box, g, {1.2, 0, 0}), 0.0);  // overlapping
  // A low stone under the middle of the body: the body passes over it, the wheels keep their distance.
  ASSERT_FALSE(set.apply(polygon_obstacle("stone", {{-0.05, -0.05}, {0.05, -0.05}, {0.05, 0.05}, {-0.05, 0.05}}, 0.0, 0.1), 0.0));
  const LiveObstacle& stone = set.obstacles()[1];
  const double wheel_r = std::hypot(g.wheel_radius_m, 0.5 * g.wheel_width_m);
  const double to_wheel = std::hypot(0.5 * g.wheelbase_m - 0.05, 0.5 * g.track_m - 0.05);
  EXPECT_NEAR(obstacle_clearance(stone, g, {0, 0, 0}), to_wheel - wheel_r, 1e-9);
  LiveObstacle tall = stone;
  tall.height_m = 0.0;  // unknown: as high as the body
  EXPECT_EQ(obstacle_clearance(tall, g, {0, 0, 0}), 0.0);
  tall.height_m = g.ground_clearance_m;  // as high as the clearance: the body touches it
  EXPECT_EQ(obstacle_clearance(tall, g, {0, 0, 0}), 0.0);
  // A disc is held by its circumscribed polygon: never closer than the true disc.
  ASSERT_FALSE(set.apply(disc_obstacle("dog", {2.0, 0.0}, 0.3), 0.0));
  const double c = obstacle_clearance(set.obstacles()[2], g, {0, 0, 0});
  EXPECT_LE(c, 2.0 - 0.3 - 0.5 * g.footprint_length_m);
  EXPECT_GE(c, 2.0 - 0.3 / std::cos(kPi / 32) - 0.5 * g.footprint_length_m - 1e-9);
}

TEST(LiveObstacles, ReportsDescribeThemselves) {
  EXPECT_EQ(describe(disc_obstacle("dog", {12, 3.5}, 0.4, 5.0)), "disc 'dog' at (12.00, 3.50) r 0.40 m for 5.0 s");
  EXPECT_EQ(describe(polygon_obstacle("t", {{1, 2}, {3, 2}, {3, 4}}, 0.0, 1.2)),
            "polygon 't' of 3 vertices from (1.00, 2.00), 1.20 m high");
  EXPECT_EQ(describe(clear_obstacle("dog")), "clear 'dog'");
  EXPECT_EQ(describe(clear_all_obstacles()), "clear all");
}

}  // namespace
}  // namespace rowpilot::maps
