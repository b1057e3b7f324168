#pragma once
// Random generator specs across `map generate`'s options, for the planner's
// property sweep (tests/planner/plan_sweep_test.cpp) and its benchmark
// (bench/planner_bench.cpp). Deterministic per generator state.
//
// Two bands are left out, where whether a field has a plan depends on the
// grid the collision model runs on rather than on the field: clear gaps
// between canopies from the footprint's width (below it no lane can exist)
// to the width the checker needs with its cover, margin and grid (above it a
// lane always fits), and headlands from where the footprint's inscribed disc
// cannot pass the row ends (below 0.3 m) to where the body clears the row
// ends with room to shift across (2 m). Without a headland there are no
// holes or staggered ends either: they would leave pockets as narrow.

#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <string>

#include "rowpilot/maps/footprint.hpp"
#include "rowpilot/maps/generator.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/vehicle_model/profile.hpp"

namespace rowpilot::test {

struct SweepRanges {
  int max_rows = 40;
  double max_length_m = 80.0;
};

class FieldSweep {
 public:
  FieldSweep(const Geometry& g, std::uint64_t seed, SweepRanges ranges = {})
      : rng_(seed),
        ranges_(ranges),
        no_fit_gap_m_(g.footprint_width_m - 0.02),
        fit_gap_m_(2.0 * maps::lateral_reach_m(g, maps::LaneOptions{}.clearance_margin_m, maps::LaneOptions{}.grid_resolution_m) + 0.02) {}

  // The spec of field number `index` (its generator seed is index + 1).
  maps::SyntheticFieldSpec next(int index) {
    maps::SyntheticFieldSpec s;
    s.seed = static_cast<std::uint64_t>(index) + 1;
    s.rows = static_cast<int>(std::lround(std::exp(uniform(0.0, std::log(static_cast<double>(ranges_.max_rows))))));
    s.row_width_m = uniform(0.1, 0.8);
    const double gap = chance(0.08) ? uniform(0.25, no_fit_gap_m_) : uniform(fit_gap_m_, 3.5);
    s.spacing_m = s.row_width_m + gap;
    s.length_m = std::exp(uniform(std::log(4.0), std::log(ranges_.max_length_m)));
    const bool no_headland = chance(0.06);
    s.headland_m = no_headland ? uniform(0.0, 0.3) : uniform(2.0, 10.0);
    if (chance(0.4)) {
      const double span = (s.rows - 0.5) * s.spacing_m + s.headland_m;
      const double k_max = 0.95 * std::min(0.9 / span, 0.9 * 3.14159 / (s.length_m + 2.0 * s.headland_m));
      s.curvature_per_m = uniform(-k_max, k_max);
    }
    if (chance(0.3)) s.gap_fraction = uniform(0.05, 0.5);
    if (chance(0.5)) s.obstacles = static_cast<int>(rng_() % 8) + 1;
    if (chance(0.3) && !no_headland) s.holes = static_cast<int>(rng_() % 3) + 1;
    if (chance(0.3) && !no_headland) s.stagger_m = uniform(0.0, 0.25 * s.length_m);
    // Every eighth field is of low crop the lanes straddle: narrow canopies
    // under the ground clearance (drawn apart from the rest, so that the
    // other fields stay as they were).
    if (index % 8 == 7) {
      std::mt19937_64 low(s.seed * 0x9E3779B97F4A7C15ULL);
      const double u = static_cast<double>(low() >> 11) * 0x1.0p-53;
      s.row_width_m = 0.05 + 0.2 * u;
      s.row_height_m = 0.05 + 0.15 * u;
    }
    return s;
  }

 private:
  double uniform(double lo, double hi) { return lo + (hi - lo) * static_cast<double>(rng_() >> 11) * 0x1.0p-53; }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }
  std::mt19937_64 rng_;
  SweepRanges ranges_;
  double no_fit_gap_m_, fit_gap_m_;
};

// The spec as the command line that makes the same field.
inline std::string describe(const maps::SyntheticFieldSpec& s) {
  std::ostringstream o;
  o << "map generate --rows " << s.rows << " --spacing " << s.spacing_m << " --row-width " << s.row_width_m << " --row-height "
    << s.row_height_m << " --length " << s.length_m << " --headland " << s.headland_m << " --curvature " << s.curvature_per_m << " --gaps "
    << s.gap_fraction << " --obstacles " << s.obstacles << " --holes " << s.holes << " --stagger " << s.stagger_m << " --seed " << s.seed;
  return o.str();
}

}  // namespace rowpilot::test
