# The CLI is split into a library (so tests can drive subcommands in-process)
# and a thin main().
add_library(rowpilot_cli_lib STATIC
  src/atomic_write.cpp
  src/output.cpp
  src/eds_command.cpp
  src/vehicle_command.cpp
  src/map_command.cpp
  src/plot.cpp
  src/field_plot.cpp
  src/plan_command.cpp
  src/plan_output.cpp
  src/emulate_command.cpp
  src/stream_command.cpp
  src/track_options.cpp
  src/chart.cpp
  src/track_command.cpp)
target_include_directories(rowpilot_cli_lib PUBLIC src)
target_link_libraries(rowpilot_cli_lib
  PUBLIC rowpilot::pipeline rowpilot::firmware_host CLI11::CLI11
  PRIVATE nlohmann_json::nlohmann_json PkgConfig::CAIRO rowpilot_warnings)

add_executable(rowpilot src/main.cpp)
string(JOIN ", " ROWPILOT_DEPENDENCIES
  "Eigen ${Eigen3_VERSION}" "Ceres ${Ceres_VERSION}" "OMPL ${OMPL_VERSION}" "OctoMap ${octomap_VERSION}"
  "Boost ${Boost_VERSION}" "yaml-cpp ${yaml-cpp_VERSION}"
  "CLI11 ${CLI11_VERSION}" "nlohmann-json ${nlohmann_json_VERSION}" "GDAL ${GDAL_VERSION}")
target_compile_definitions(rowpilot PRIVATE
  ROWPILOT_VERSION="${PROJECT_VERSION}" ROWPILOT_DEPENDENCIES="${ROWPILOT_DEPENDENCIES}")
target_link_libraries(rowpilot PRIVATE rowpilot_cli_lib rowpilot_warnings)

if(ROWPILOT_HAVE_FIRMWARE_SIM)
  target_link_libraries(rowpilot_cli_lib PRIVATE rowpilot::firmware_sim)
  target_compile_definitions(rowpilot_cli_lib PRIVATE ROWPILOT_HAVE_FIRMWARE_SIM)
endif()
