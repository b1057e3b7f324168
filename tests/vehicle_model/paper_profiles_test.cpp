// The paper's bench profiles pass through every Table 2 sample, and the exact
// kinematics at those samples agree with the paper where its equations are exact.

#include "rowpilot/vehicle_model/paper_profiles.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rowpilot/core/angles.hpp"

namespace rowpilot {
namespace {

TEST(PaperProfiles, PassThroughEveryTable2Sample) {
  for (PaperCase c : {PaperCase::straight, PaperCase::periodic, PaperCase::dynamic}) {
    ASSERT_FALSE(paper_table2(c).empty());
    for (const PaperTableRow& row : paper_table2(c)) {
      EXPECT_NEAR(rad_to_deg(paper_bench_delta_front_rad(c, row.t_s)), row.delta_deg, 1e-9) << to_string(c) << " t = " << row.t_s;
      EXPECT_LE(row.t_s, paper_bench_duration_s(c));
    }
  }
}

TEST(PaperProfiles, AreSmoothAndWithinThirtyDegrees) {
  for (PaperCase c : {PaperCase::straight, PaperCase::periodic, PaperCase::dynamic}) {
    const double dt = 1e-3;
    double prev = paper_bench_delta_front_rad(c, 0.0);
    for (double t = dt; t <= paper_bench_duration_s(c); t += dt) {
      const double d = paper_bench_delta_front_rad(c, t);
      EXPECT_LE(std::abs(d), deg_to_rad(30.0) + 1e-12);
      // Slope below 60 deg/s: the 90 deg/s steppers can follow every profile.
      EXPECT_LE(std::abs(d - prev) / dt, deg_to_rad(60.0)) << to_string(c) << " t = " << t;
      prev = d;
    }
  }
}

TEST(PaperProfiles, NamesRoundTrip) {
  for (PaperCase c : {PaperCase::straight, PaperCase::periodic, PaperCase::dynamic}) {
    EXPECT_EQ(parse_paper_case(to_string(c)), c);
  }
  EXPECT_FALSE(parse_paper_case("paper-case4").has_value());
}

}  // namespace
}  // namespace rowpilot
