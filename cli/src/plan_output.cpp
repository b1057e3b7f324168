#include "plan_output.hpp"

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <utility>
#include <vector>

#include "field_plot.hpp"
#include "output.hpp"
#include "plot.hpp"
#include "rowpilot/core/angles.hpp"
#include "rowpilot/core/format.hpp"
#include "rowpilot/maps/projection.hpp"

namespace rowpilot::cli {

using planner::Plan;

namespace {

bool same_run(const planner::TrajectorySample& a, const planner::TrajectorySample& b) {
  return a.kind == b.kind && a.mode == b.mode && a.direction == b.direction && a.lane_id == b.lane_id;
}

Colour mode_colour(SteeringMode m) {
  switch (m) {
    case SteeringMode::counter_phase:
      return {0.10, 0.35, 0.85};
    case SteeringMode::crab:
      return {0.85, 0.25, 0.55};
    case SteeringMode::pivot:
      return {0.95, 0.55, 0.05};
    case SteeringMode::general_4ws:
      return {0.45, 0.20, 0.75};
    case SteeringMode::front_ackermann:
      return {0.30, 0.30, 0.30};
    case SteeringMode::twist:
      return {0.0, 0.6, 0.6};
  }
  return {0, 0, 0};
}

// Runs of consecutive samples [first, last] with the same kind, mode, direction and lane.
template <typename F>
void for_each_run(const planner::Trajectory& t, F f) {
  std::size_t first = 0;
  for (std::size_t i = 1; i <= t.samples.size(); ++i) {
    if (i == t.samples.size() || !same_run(t.samples[i], t.samples[first])) {
      // Runs share their joint sample so the lines join up.
      f(first, i - 1 + (i < t.samples.size() ? 1 : 0));
      first = i;
    }
  }
}

}  // namespace

std::string plan_to_geojson(const Plan& plan, const maps::Field& field) {
  using nlohmann::json;
  std::unique_ptr<maps::LocalProjection> proj;
  if (field.origin) proj = std::make_unique<maps::LocalProjection>(*field.origin);
  const planner::Trajectory& t = plan.trajectory;
  json features = json::array();
  for_each_run(t, [&](std::size_t a, std::size_t b) {
    json coords = json::array();
    for (std::size_t i = a; i <= b; ++i) {
      const planner::TrajectorySample& s = t.samples[i];
      if (proj) {
        const maps::GeoOrigin g = proj->to_wgs84({s.x_m, s.y_m});
        coords.push_back({g.lon_deg, g.lat_deg});
      } else {
        coords.push_back({s.x_m, s.y_m});
      }
    }
    if (coords.size() < 2) coords.push_back(coords.front());
    const planner::TrajectorySample& s = t.samples[a];
    features.push_back({{"type", "Feature"},
                        {"geometry", {{"type", "LineString"}, {"coordinates", coords}}},
                        {"properties",
                         {{"kind", to_string(s.kind)},
                          {"mode", to_string(s.mode)},
                          {"direction", to_string(s.direction)},
                          {"lane", s.lane_id},
                          {"t_start_s", s.t_s},
                          {"t_end_s", t.samples[b].t_s},
                          {"length_m", t.samples[b].s_m - s.s_m}}}});
  });
  json fc = {{"type", "FeatureCollection"}, {"frame", proj ? "wgs84" : "local_enu"}, {"features", features}};
  return fc.dump(1) + "\n";
}

void draw_plan(const std::string& path, const Plan& plan, const maps::Field& field, const maps::FieldLayout& layout) {
  const maps::Box box = boost::geometry::return_envelope<maps::Box>(field.boundary);
  Canvas c(path, maps::to_vec(box.min_corner()), maps::to_vec(box.max_corner()), 1400);
  draw_field(c, field, &layout);
  const planner::Trajectory& t = plan.trajectory;
  for_each_run(t, [&](std::size_t a, std::size_t b) {
    std::vector<Vec2> pts;
    for (std::size_t i = a; i <= b; ++i) pts.push_back({t.samples[i].x_m, t.samples[i].y_m});
    const planner::TrajectorySample& s = t.samples[a];
    c.polyline(pts, mode_colour(s.mode), s.kind == planner::SegmentKind::lane ? 1.5 : 2.5,
               s.direction == planner::DrivingDirection::reverse);
    if (s.mode == SteeringMode::pivot) c.circle(pts.front(), 3.0, mode_colour(s.mode));
  });
  c.circle({plan.start.x_m, plan.start.y_m}, 6.0, {0.1, 0.7, 0.1});
  c.decorations();
  c.text_px(40, 24,
            field.name + ": " + std::to_string(plan.route.size()) + " lanes, " + fixed(t.duration_s() / 60.0, 1) + " min, " +
                fixed(t.length_m(), 0) + " m",
            14, {0, 0, 0});
  c.text_px(40, 42, "counter-phase blue, crab magenta, pivot orange; reversing dashed", 11, {0.2, 0.2, 0.2});
  c.finish();
}

}  // namespace rowpilot::cli
