#include "field_input.hpp"

#include "rowpilot/maps/geojson.hpp"

namespace rowpilot::cli {

maps::Field load_field(const std::string& path) { return maps::load_field_geojson(path); }

}  // namespace rowpilot::cli
