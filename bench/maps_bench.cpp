// The map pipeline on a 1 ha field with 100 rows: parse, derive lanes and
// headland, build the 0.05 m signed distance field. Target: under 200 ms of
// wall time (the distance field uses both cores: UseRealTime).

#include <benchmark/benchmark.h>

#include "rowpilot/maps/generator.hpp"
#include "rowpilot/maps/geojson.hpp"
#include "rowpilot/maps/grid.hpp"
#include "rowpilot/maps/lanes.hpp"
#include "rowpilot/vehicle_model/profile_yaml.hpp"

namespace {

using namespace rowpilot;
using namespace rowpilot::maps;

const VehicleProfile& vehicle() {
  static const VehicleProfile v = load_vehicle_profile(ROWPILOT_SOURCE_DIR "/examples/vehicles/paper_prototype.yaml");
  return v;
}

// 100 gently curved rows 0.8 m apart and 100 m long, headland 5 m: about 1.1 ha
// inside the boundary.
const std::string& one_hectare() {
  static const std::string text = [] {
    SyntheticFieldSpec spec;
    spec.rows = 100;
    spec.spacing_m = 0.8;
    spec.row_width_m = 0.15;
    spec.row_height_m = 0.1;
    spec.length_m = 100.0;
    spec.headland_m = 5.0;
    spec.curvature_per_m = 0.001;  // gently curved: rows of 201 vertices, like surveyed rows
    spec.obstacles = 4;
    spec.wgs84_origin = GeoOrigin{51.597, -0.978, 0.0};
    return to_geojson(generate_field(spec));
  }();
  return text;
}

void BM_LoadField(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(parse_field_geojson(one_hectare(), "1ha.geojson"));
}
BENCHMARK(BM_LoadField)->Unit(benchmark::kMillisecond);

void BM_DeriveLayout(benchmark::State& state) {
  const Field f = parse_field_geojson(one_hectare(), "1ha.geojson");
  for (auto _ : state) benchmark::DoNotOptimize(derive_layout(f, vehicle()));
}
BENCHMARK(BM_DeriveLayout)->Unit(benchmark::kMillisecond);

void BM_DistanceField005(benchmark::State& state) {
  const Field f = parse_field_geojson(one_hectare(), "1ha.geojson");
  RasterOptions o;
  o.resolution_m = 0.05;
  for (auto _ : state) benchmark::DoNotOptimize(DistanceField(rasterize(f, o)));
}
BENCHMARK(BM_DistanceField005)->Unit(benchmark::kMillisecond)->UseRealTime();

// The whole pipeline: the 200 ms target.
void BM_MapPipeline1ha(benchmark::State& state) {
  RasterOptions o;
  o.resolution_m = 0.05;
  for (auto _ : state) {
    const Field f = parse_field_geojson(one_hectare(), "1ha.geojson");
    const FieldLayout layout = derive_layout(f, vehicle());
    const DistanceField d(rasterize(f, o));
    benchmark::DoNotOptimize(layout);
    benchmark::DoNotOptimize(d);
  }
}
BENCHMARK(BM_MapPipeline1ha)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
