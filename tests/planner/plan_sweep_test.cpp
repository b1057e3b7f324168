// Plan every field: a property sweep over generated fields across the
// generator's options (rows, spacing down to the narrowest lane the
// footprint fits, length, curvature, gaps, obstacles on rows, in lanes and in
// headlands, staggered row ends, holes). Each field is either planned, and
// the smoothed plan passes every path checker and the independent checks of
// field_checkers.hpp, or refused where an independent check shows that no
// plan exists. Nothing else. Every plan is made under the default reverse
// policy (lanes forwards, at most 3 m backwards at a time), which its poses
// must keep; a lane blocked at one end that it refuses must have no room
// to turn on the spot near that end.
//
// The sweep leaves out two bands where the outcome depends on the grid the
// collision model runs on rather than on the field (support/field_sweep.hpp).
// bench_planner's sweep covers more fields and larger ones.

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <tuple>

#include "field_checkers.hpp"
#include "path_checkers.hpp"
#include "rowpilot/core/error.hpp"
#include "rowpilot/maps/field_io.hpp"
#include "rowpilot/maps/generator.hpp"
#include "rowpilot/planner/plan.hpp"
#include "rowpilot/planner/smoother.hpp"
#include "support/field_sweep.hpp"
#include "support/test_data.hpp"

namespace rowpilot::planner {
namespace {

#if defined(__SANITIZE_ADDRESS__)
// Under the sanitizers the sweep looks for memory errors on the same code
// paths; the ci preset checks the properties over all 200 fields. The first
// 12 (field 15, whose lanes are all unreachable, searches every fallback to
// its budget: 27 s in the ci preset, four minutes under ASan).
constexpr int kFields = 12;
constexpr bool kSanitized = true;
#else
constexpr int kFields = 200;
constexpr bool kSanitized = false;
#endif

// The start a refusal names: "no lane can be reached from the start (x, y)".
std::optional<Vec2> start_named(const std::string& message) {
  const auto at = message.find("from the start (");
  double x = 0, y = 0;
  if (at == std::string::npos || std::sscanf(message.c_str() + at, "from the start (%lf, %lf)", &x, &y) != 2) return std::nullopt;
  return Vec2{x, y};
}

// The largest disc around the body origin that the footprint's circle cover
// (docs/planner.md, "Footprint"), each circle grown by `margin_m`, contains.
double inscribed_radius(const Geometry& g, double margin_m) {
  const maps::FootprintCover cover = maps::FootprintCover::of(g);
  double radius = INFINITY;
  for (int deg = 0; deg < 360; ++deg) {
    const Vec2 u{std::cos(deg * 3.14159265358979 / 180.0), std::sin(deg * 3.14159265358979 / 180.0)};
    double t = 0.0;
    const auto covered = [&](double at) {
      for (const Vec2& c : cover.centres) {
        if ((u * at - c).norm() <= cover.radius_m + margin_m) return true;
      }
      return false;
    };
    while (covered(t + 0.001)) t += 0.001;
    radius = std::min(radius, t);
  }
  return radius;
}

// Why a lane a plan refuses cannot be reached, checked independently with
// two discs: the largest the footprint's cover grown by the clearance margin
// contains (a footprint the planner accepts always contains it, so a lane it
// cannot reach is unreachable for any plan), and one as wide as the room the
// documented footprint model needs across (maps::lateral_reach_m: half the
// body, the cover's overhang, the margin and the grid's accuracy on each
// side; to within the fill's 5 cm cells): a lane that one cannot reach lies
// beyond a gap narrower than the planner's model needs, which the planner
// may refuse.
enum class Refusal { proven, narrower_than_the_model, unfounded };

struct RefusalCheck {
  RefusalCheck(const maps::Field& f, const test::FieldGeometry& geometry, const Geometry& g, Vec2 start)
      : sound(f, geometry, inscribed_radius(g, maps::LaneOptions{}.clearance_margin_m), 0.05, start),
        model(f, geometry, maps::lateral_reach_m(g, maps::LaneOptions{}.clearance_margin_m, 0.1), 0.05, start, /*lenient=*/false) {}
  Refusal of(const maps::Lane& lane, std::string* way = nullptr) const {
    bool sound_reaches = false, model_reaches = false;
    for (const maps::Point& p : maps::resample(lane.centre, 0.1)) {
      sound_reaches = sound_reaches || sound.reaches(maps::to_vec(p));
      if (!model_reaches && model.reaches(maps::to_vec(p)) && way != nullptr) *way = model.way_to(maps::to_vec(p));
      model_reaches = model_reaches || model.reaches(maps::to_vec(p));
    }
    return !sound_reaches ? Refusal::proven : !model_reaches ? Refusal::narrower_than_the_model : Refusal::unfounded;
  }
  test::DiscReach sound, model;
};

// Independent proof that no lane can exist: nowhere beside a row does the
// footprint rectangle fit (exactly, without margins) over the shortest lane
// kept (2 m), at any offset where a lane may run (docs/formats.md): from
// touching the canopy out to half a spacing, or, beside a field's only row
// (which has no spacing), out to where the checker first accepts it.
//
// With `room_m` > 0 the rectangle must keep that much clearance: the room the
// footprint model needs beside the body (the cover's overhang, the margin and
// the grid's accuracy). A field where the rectangle fits only with less is
// refused beyond a gap narrower than the model needs, as the planner may.
testing::AssertionResult NoLaneFits(const maps::Field& f, const test::FieldGeometry& geometry, const Geometry& g, double spacing,
                                    double min_length_m, double room_m = 0.0) {
  const double reach = maps::lateral_reach_m(g, maps::LaneOptions{}.clearance_margin_m, 0.1);
  for (const maps::Row& r : f.rows) {
    const double len = maps::length_m(r.line);
    const double furthest = f.rows.size() == 1 ? 0.5 * r.width_m + reach + 0.05 : std::max(0.5 * spacing, 0.5 * r.width_m + reach + 0.05);
    for (double s = 0.0; s + min_length_m <= len; s += 0.5) {
      for (const double side : {1.0, -1.0}) {
        for (double d = 0.5 * r.width_m + 0.5 * g.footprint_width_m; d <= furthest; d += 0.05) {
          bool fits = true;
          for (const double ds : {0.0, 0.5 * min_length_m, min_length_m}) {
            const maps::PolylineSample p = maps::sample_at(r.line, s + ds);
            const Vec2 q = p.point + Vec2{-p.tangent.y, p.tangent.x} * (side * d);
            const Pose2 pose{q.x, q.y, std::atan2(p.tangent.y, p.tangent.x)};
            fits = fits && geometry.clearance(test::FieldGeometry::rectangle(pose, g.footprint_length_m, g.footprint_width_m),
                                              room_m + 0.1) >= room_m;
          }
          if (fits) {
            return testing::AssertionFailure() << "the layout found no lane, but the footprint fits beside row '" << r.id << "' from " << s
                                               << " m, " << d << " m to its " << (side > 0 ? "left" : "right");
          }
        }
      }
    }
  }
  return testing::AssertionSuccess();
}

struct Outcomes {
  int planned = 0, partial = 0, no_lane = 0, unreachable = 0;
  int narrow = 0;  // lanes (or fields without a lane) refused beyond a gap narrower than the footprint model needs
  // Lanes blocked at one end where the rectangle could turn on the spot but
  // the footprint model cannot: its cover sweeps a wider circle (with the
  // margin) than the rectangle's half diagonal, by design.
  int narrow_turn = 0;
};

// A lane blocked at one end that the forwards policy refuses, checked
// independently: the disc the footprint rectangle sweeps turning on the
// spot (its half diagonal) fits nowhere within `search_m` of the blocked
// end, exactly (proven), or only with less room than the footprint model
// keeps (narrower than the model).
Refusal no_pivot_near_end(const maps::Lane& lane, bool at_end, const test::FieldGeometry& geometry, const Geometry& g, double search_m) {
  const double turn = std::hypot(0.5 * g.footprint_length_m, 0.5 * g.footprint_width_m);
  const double room = maps::lateral_reach_m(g, maps::LaneOptions{}.clearance_margin_m, 0.1) - 0.5 * g.footprint_width_m;
  const double len = maps::length_m(lane.centre);
  const bool end_blocked = at_end;
  Refusal r = Refusal::proven;
  for (double back = 0.0; back <= std::min(search_m, len) + 1e-9; back += 0.05) {
    const Vec2 p = maps::sample_at(lane.centre, end_blocked ? len - back : back).point;
    const double c = geometry.point_clearance(p, turn + room + 0.1);
    if (c >= turn + room) return Refusal::unfounded;
    if (c >= turn) r = Refusal::narrower_than_the_model;
  }
  return r;
}

// The refusal of `lane` is founded: a blocked lane's by the pivot check,
// any other by the two discs.
void expect_founded(const RefusalCheck& check, const maps::Lane& lane, const std::string& reason, Outcomes& out,
                    const test::FieldGeometry& geometry, const Geometry& g) {
  if (reason.find(lane.id + " is blocked at one end") != std::string::npos) {
    const Refusal r = no_pivot_near_end(lane, lane.end == maps::LaneEnd::blocked, geometry, g, 3.0);
    EXPECT_NE(r, Refusal::unfounded) << lane.id
                                     << " was refused as blocked at one end, but the footprint can turn on the spot within 3 m of "
                                     << "that end; the reason given:\n"
                                     << reason;
    if (r == Refusal::narrower_than_the_model) ++out.narrow_turn;
    return;
  }
  std::string way;
  const Refusal r = check.of(lane, &way);
  EXPECT_NE(r, Refusal::unfounded) << lane.id << " was refused, but a disc as wide as the footprint needs reaches it, back to the start by"
                                   << way << "; the reason given:\n"
                                   << reason;
  if (r == Refusal::narrower_than_the_model) ++out.narrow;
}

// The plan says it could not get back to its end pose.
bool ends_short_of_start(const Plan& plan) {
  return std::any_of(plan.notes.begin(), plan.notes.end(),
                     [](const std::string& n) { return n.find("the end pose cannot be reached") != std::string::npos; });
}

// Every check of a plan: the path checkers (on the smoothed plan too, when
// `smooth_too`), the footprint clear of the field in exact geometry, the
// plan back at its start, and (when no lane was skipped) every stretch the
// footprint fits beside driven.
void check_plan(const maps::Field& field, const maps::FieldLayout& layout, const Plan& plan, const test::FieldGeometry& geometry,
                double spacing_m, bool smooth_too) {
  // Over straddled rows the body passes above the canopies and the wheels
  // beside them: the body is checked against the rest, the wheels against the canopies.
  const bool straddled =
      std::any_of(layout.lanes.begin(), layout.lanes.end(), [](const maps::Lane& l) { return l.kind == maps::LaneKind::straddle; });
  const test::FieldGeometry body_geometry(field, !straddled);
  const VehicleProfile v = test::paper_prototype();
  const Geometry& g = v.geometry;
  const PlanOptions o;
  const MotionModel model(v, o.limits);
  const FootprintChecker checker = layout.checker(g);
  std::vector<const Trajectory*> trajectories{&plan.trajectory};
  SmoothResult smoothed;
  if (smooth_too) {
    SmootherOptions so;
    so.corridor_half_width_m = corridor_half_widths(layout.lanes);
    smoothed = smooth(plan.trajectory, model, checker, so);
    trajectories.push_back(&smoothed.trajectory);
    EXPECT_TRUE(test::SteeringRateWithinLimit(smoothed.trajectory, v));
    EXPECT_TRUE(test::SteeringAccelWithinLimit(smoothed.trajectory, v));
  }
  for (const Trajectory* t : trajectories) {
    SCOPED_TRACE(t == &plan.trajectory ? "as planned" : "smoothed");
    EXPECT_TRUE(test::EveryLaneCoveredOnce(*t, layout, 0.05));
    EXPECT_TRUE(test::FootprintClearOfField(*t, body_geometry, g));
    if (straddled) {
      EXPECT_TRUE(test::WheelsOffEveryCanopy(*t, field, g));
    }
    EXPECT_TRUE(test::WithinModeLimits(*t, model));
    EXPECT_TRUE(test::CrabKeepsHeading(*t));
    EXPECT_TRUE(test::PoseContinuous(*t, o.sample_spacing_m, o.sample_spacing_m / 0.5 + 1e-9));
    EXPECT_TRUE(test::DirectionChangesOnlyAtStops(*t));
    // The default policy, kept by the poses themselves: no lane driven
    // backwards, no transition reversing more than 3 m in one go.
    EXPECT_EQ(plan.driving.reverse, ReverseUse::transitions);
    EXPECT_TRUE(test::KeepsTheReversePolicy(*t, plan.driving));
    EXPECT_TRUE(test::ModeChangesOnlyAtRestOrOnStraightWheels(*t));
    EXPECT_TRUE(test::CrabMovesAlongItsAngle(*t, 0.01));
    EXPECT_TRUE(test::TimingConsistent(*t, 0.02));
    EXPECT_TRUE(test::WithinSpeedCaps(*t, o.limits, o.lane_speed_mps));
    EXPECT_TRUE(test::HeadingsAgreeWithCurvature(*t, 5e-3, 0.05));
    // A plan from a start returns to it, unless it says it cannot: then,
    // with the lanes driven forwards, the robot cannot turn on the spot
    // near the end of the last lane (it found no turn in the headland
    // either, which this does not check).
    const bool short_of_end = ends_short_of_start(plan);
    if (short_of_end && !plan.route.empty()) {
      const LaneVisit& last = plan.route.back();
      EXPECT_NE(no_pivot_near_end(layout.lanes[last.lane], last.along != last.out_and_back, geometry, g, 3.0), Refusal::unfounded)
          << "the plan ends after " << layout.lanes[last.lane].id << ", short of its start, but the footprint can turn near its end";
    } else if (!field.entrances.empty()) {
      EXPECT_LT(std::hypot(t->samples.back().x_m - plan.start.x_m, t->samples.back().y_m - plan.start.y_m), 1e-6);
    }
  }
  if (plan.skipped.empty() && !straddled) {
    // A lane swerves round a post by up to 1.5 m, with ramps up to 4.5 m long before and after it.
    EXPECT_TRUE(test::CoverableStretchesDriven(plan.trajectory, field, geometry, g, spacing_m, 0.25, 1.5, 6.0));
  }
}

// `smooth`: also smooth the plan (Ceres) and check the result.
void check_field(const maps::SyntheticFieldSpec& spec, bool smooth_too, Outcomes& out) {
  SCOPED_TRACE(test::describe(spec));
  const VehicleProfile v = test::paper_prototype();
  const Geometry& g = v.geometry;
  const maps::Field field = maps::generate_field(spec);
  const test::FieldGeometry geometry(field, true);
  maps::FieldLayout layout;
  try {
    layout = maps::derive_layout(field, v);
  } catch (const Error& e) {
    ASSERT_EQ(e.kind(), ErrorKind::infeasible) << e.what();
    const double min_length = maps::LaneOptions{}.min_lane_length_m;
    const double model_room = maps::lateral_reach_m(g, maps::LaneOptions{}.clearance_margin_m, 0.1) - 0.5 * g.footprint_width_m;
    EXPECT_TRUE(NoLaneFits(field, geometry, g, spec.spacing_m, min_length, model_room));
    if (!NoLaneFits(field, geometry, g, spec.spacing_m, min_length)) ++out.narrow;
    ++out.no_lane;
    return;
  }
  PlanOptions o;
  o.allow_partial = true;
  Plan plan;
  try {
    plan = plan_field(field, layout, v, o);
  } catch (const Error& e) {
    ASSERT_EQ(e.kind(), ErrorKind::infeasible) << e.what();
    const std::optional<Vec2> start = start_named(e.what());
    ASSERT_TRUE(start.has_value()) << e.what();
    const RefusalCheck check(field, geometry, g, *start);
    for (const maps::Lane& l : layout.lanes) expect_founded(check, l, e.what(), out, geometry, g);
    ++out.unreachable;
    return;
  }
  const bool short_of_end = ends_short_of_start(plan);
  if (!plan.skipped.empty() || short_of_end) {
    const RefusalCheck check(field, geometry, g, {plan.start.x_m, plan.start.y_m});
    for (const SkippedLaneReport& s : plan.skipped) expect_founded(check, layout.lanes[s.lane], s.reason, out, geometry, g);
    ++out.partial;
  } else {
    ++out.planned;
  }
  check_plan(field, layout, plan, geometry, spec.spacing_m, smooth_too);
}

// The sweep in four shards that ctest runs side by side: shard k checks the
// fields i with (i / 4) % 4 == k, so that each has its share of the smoothed
// ones (every fourth field).
constexpr int kSweepShards = 4;
class PlanSweep : public testing::TestWithParam<int> {};

TEST_P(PlanSweep, EveryGeneratedFieldIsPlannedOrProvablyImpossible) {
  const int shard = GetParam();
  test::FieldSweep sweep(test::paper_prototype().geometry, 20261215);
  Outcomes out;
  // ROWPILOT_SWEEP_FROM=N starts at field N (the same fields: the draws before
  // it are made); ROWPILOT_SWEEP_FIELDS=N checks N fields instead.
  const int from = std::getenv("ROWPILOT_SWEEP_FROM") != nullptr ? std::atoi(std::getenv("ROWPILOT_SWEEP_FROM")) : 0;
  const int fields =
      std::getenv("ROWPILOT_SWEEP_FIELDS") != nullptr ? std::max(1, std::atoi(std::getenv("ROWPILOT_SWEEP_FIELDS"))) : kFields;
  int checked = 0;
  for (int i = 0; i < fields; ++i) {
    const maps::SyntheticFieldSpec spec = sweep.next(i);
    if (i < from || (i / 4) % kSweepShards != shard) continue;
    ++checked;
    const auto t0 = std::chrono::steady_clock::now();
    // Ceres takes most of a field's time: every fourth plan is smoothed too.
    check_field(spec, i % 4 == 0, out);
    if (std::getenv("ROWPILOT_SWEEP_VERBOSE") != nullptr) {
      std::cout << i << " " << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
                << " s: " << test::describe(spec) << "\n";
    }
    if (HasFailure()) break;  // one field's report is enough to work on
  }
  if (checked == 0) GTEST_SKIP() << "no field of this shard among the " << fields << " checked";
  RecordProperty("planned", out.planned);
  std::cout << "shard " << shard << ", fields: " << out.planned << " planned whole, " << out.partial
            << " with unreachable lanes proven so, " << out.no_lane << " without a lane that fits, " << out.unreachable
            << " with no lane reachable; " << out.narrow << " refusals beyond a gap narrower than the footprint model; " << out.narrow_turn
            << " blocked lanes where only the rectangle, not the model, could turn\n";
  // The shares hold over many fields (a shard of the ci preset's 50), not
  // over the sanitizers' few.
  if (checked >= 20) {
    // With the lanes driven forwards (the default), a field with a lane
    // blocked at one end where the footprint cannot turn, or whose last
    // lane cannot be turned out of, is planned in part (each such refusal
    // is proven above): 69-83 % of a shard's fields are planned whole.
    EXPECT_GT(3 * out.planned, 2 * checked);
    // Gaps in the band between the two discs are rare in the sweep.
    EXPECT_LE(out.narrow, std::max(1, checked / 20));
  }
}

INSTANTIATE_TEST_SUITE_P(Shards, PlanSweep, testing::Range(0, kSweepShards));

}  // namespace
}  // namespace rowpilot::planner

namespace rowpilot::planner {
namespace {

// The real fields of examples/, exactly as their tools export them; those
// with only a boundary first filled with rows as `map generate --boundary`
// does (2.5 m apart, 6 m headland).
class RealFields : public testing::TestWithParam<std::string> {};

TEST_P(RealFields, PlanAndPassEveryCheck) {
  const std::string file = GetParam();
  if (kSanitized && (file == "jojos_vineyard.geojson" || file == "jojo_agrids.geojson" || file == "fields2cover_test.json")) {
    GTEST_SKIP() << "the largest fields run in the ci preset only";
  }
  maps::Field field = maps::load_field(test::source_path("examples/fields/" + file));
  double spacing = 2.5;
  if (field.rows.empty()) {
    maps::FillSpec fill;
    fill.spacing_m = spacing;
    fill.headland_m = 6.0;
    field = maps::fill_with_rows(field, fill);
  } else {
    spacing = maps::derive_layout(field, test::paper_prototype()).median_spacing_m;
  }
  const VehicleProfile v = test::paper_prototype();
  const maps::FieldLayout layout = maps::derive_layout(field, v);
  const Plan plan = plan_field(field, layout, v, {});
  EXPECT_TRUE(plan.skipped.empty());
  check_plan(field, layout, plan, test::FieldGeometry(field, true), spacing, true);
}

INSTANTIATE_TEST_SUITE_P(Examples, RealFields,
                         testing::Values("example_local.geojson", "jojos_vineyard.geojson", "jojo_agrids.geojson", "fields2cover_test.json",
                                         "ee_field_103.wkt", "example_de_nrw.json", "TASKDATA.XML"),
                         [](const testing::TestParamInfo<std::string>& i) {
                           std::string name = i.param.substr(0, i.param.find('.'));
                           for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
                           return name;
                         });

// A real boundary (Fields2Cover's test field) with three holes in it, a pond
// and two pylons, filled with rows: the lanes either side of each hole are
// regions of their own, and every one is planned.
TEST(RealFields, ABoundaryWithThreeHolesFilledWithRows) {
  if (kSanitized) GTEST_SKIP() << "a 3.6 ha field: the ci preset runs it";
  maps::Field field = maps::load_field(test::source_path("examples/fields/fields2cover_test.json"));
  maps::Point c;
  boost::geometry::centroid(field.boundary, c);
  for (const auto& [dx, dy, r] : {std::tuple{-30.0, 10.0, 8.0}, std::tuple{25.0, -20.0, 3.0}, std::tuple{20.0, 45.0, 2.0}}) {
    maps::Polygon::ring_type ring = maps::circle({c.x() + dx, c.y() + dy}, r, 24).outer();
    std::reverse(ring.begin(), ring.end());
    field.boundary.inners().push_back(ring);
  }
  boost::geometry::correct(field.boundary);
  maps::validate(field);
  maps::FillSpec fill;
  fill.spacing_m = 2.5;
  fill.headland_m = 6.0;
  field = maps::fill_with_rows(field, fill);
  const VehicleProfile v = test::paper_prototype();
  const maps::FieldLayout layout = maps::derive_layout(field, v);
  const Plan plan = plan_field(field, layout, v, {});
  EXPECT_TRUE(plan.skipped.empty());
  EXPECT_GT(plan.regions.size(), 4u);  // cut around three holes
  check_plan(field, layout, plan, test::FieldGeometry(field, true), 2.5, false);
}

}  // namespace
}  // namespace rowpilot::planner
