add_library(rowpilot_maps
  src/geometry.cpp
  src/field.cpp
  src/projection.cpp
  src/geojson.cpp
  src/lanes.cpp
  src/grid.cpp
  src/generator.cpp
  src/field_io.cpp
  src/ogr.cpp
  src/octomap_grid.cpp
  src/footprint.cpp
  src/low_crop.cpp
  src/field_summary.cpp
  src/live_obstacles.cpp)
add_library(rowpilot::maps ALIAS rowpilot_maps)
target_include_directories(rowpilot_maps PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# Boost 1.74's own headers include a header it has deprecated, which prints a
# note in every file that includes Boost.Geometry; the note is not ours to fix.
target_compile_definitions(rowpilot_maps PUBLIC BOOST_ALLOW_DEPRECATED_HEADERS)
target_include_directories(rowpilot_maps SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
# Ceres is private and header-only here: grid.cpp uses its BiCubicInterpolator.
target_link_libraries(rowpilot_maps
  PUBLIC rowpilot::core rowpilot::vehicle_model Boost::headers Threads::Threads
  PRIVATE ${OCTOMAP_LIBRARIES} rowpilot_geographiclib nlohmann_json::nlohmann_json tinyxml2::tinyxml2 Ceres::ceres GDAL::GDAL $<BUILD_INTERFACE:rowpilot_warnings>)
# GCC 12 reports maybe-uninitialized inside Boost.Geometry's envelope code
# (a known false positive of its inlined templates); keep -Werror for the rest.
target_compile_options(rowpilot_maps PRIVATE -Wno-maybe-uninitialized)
