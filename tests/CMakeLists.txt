include(GoogleTest)

function(rowpilot_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gmock GTest::gtest_main rowpilot_warnings ${ROWPILOT_TEST_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    ROWPILOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ROWPILOT_BIN="$<TARGET_FILE:rowpilot>")
  if(ROWPILOT_TEST_SERIAL)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

set(ROWPILOT_TEST_LIBS rowpilot::core)
rowpilot_add_test(core_tests core/angles_test.cpp core/error_test.cpp core/geometry_test.cpp core/named_test.cpp)

set(ROWPILOT_TEST_LIBS rowpilot::vehicle_model)
rowpilot_add_test(vehicle_model_tests
  vehicle_model/kinematics_test.cpp
  vehicle_model/paper_eds_test.cpp
  vehicle_model/profile_test.cpp
  vehicle_model/firmware_units_test.cpp
  vehicle_model/capabilities_test.cpp
  vehicle_model/closed_form_test.cpp
  vehicle_model/paper_profiles_test.cpp)

set(ROWPILOT_TEST_LIBS rowpilot::maps ${OCTOMAP_LIBRARIES})
rowpilot_add_test(maps_tests
  maps/geojson_test.cpp
  maps/lanes_test.cpp
  maps/grid_test.cpp
  maps/octomap_test.cpp
  maps/formats_test.cpp
  maps/generator_test.cpp
  maps/agrids_test.cpp
  maps/ogr_test.cpp
  maps/low_crop_test.cpp
  maps/live_obstacles_test.cpp)
target_include_directories(maps_tests SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
# The OGR test writes its own Shapefiles, KML and GeoPackages.
target_link_libraries(maps_tests PRIVATE GDAL::GDAL)
target_compile_options(maps_tests PRIVATE -Wno-maybe-uninitialized)

set(ROWPILOT_TEST_LIBS rowpilot::planner rowpilot::pipeline)
rowpilot_add_test(planner_tests planner/trajectory_test.cpp planner/motion_model_test.cpp planner/transition_test.cpp
  planner/plan_test.cpp planner/smoother_test.cpp planner/plan_sweep_test.cpp planner/ompl_steering_test.cpp)
target_compile_options(planner_tests PRIVATE -Wno-maybe-uninitialized)
# The steering curves behind OMPL are tested through the planner's own header.
target_include_directories(planner_tests PRIVATE ${PROJECT_SOURCE_DIR}/planner/src)
# The OctoMap test writes its own .bt files.
target_include_directories(planner_tests SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(planner_tests PRIVATE ${OCTOMAP_LIBRARIES})
# One test sets OMPL's log level around a plan (the planner must put it back).
target_link_libraries(planner_tests PRIVATE rowpilot_ompl)
if(ROWPILOT_SANITIZE)
  # The sweep's independent checks are Boost.Geometry in the test itself: at
  # -O0 they took a real field minutes under the sanitizers.
  set_source_files_properties(planner/plan_sweep_test.cpp PROPERTIES COMPILE_OPTIONS -O1)
endif()

set(ROWPILOT_TEST_LIBS rowpilot::tracker)
rowpilot_add_test(tracker_tests tracker/tracker_test.cpp tracker/envelope_test.cpp tracker/simulator_test.cpp tracker/setpoints_test.cpp
  tracker/odometry_test.cpp tracker/docs_test.cpp tracker/obstacle_guard_test.cpp)
target_compile_options(tracker_tests PRIVATE -Wno-maybe-uninitialized)
# The envelope's QP is tested through the tracker's own header.
target_include_directories(tracker_tests PRIVATE ${PROJECT_SOURCE_DIR}/tracker/src)

set(ROWPILOT_TEST_LIBS rowpilot::firmware_core)
rowpilot_add_test(firmware_tests firmware/firmware_core_test.cpp)
if(ROWPILOT_HAVE_FIRMWARE_SIM)
  set(ROWPILOT_TEST_LIBS rowpilot::firmware_sim rowpilot::link rowpilot::firmware_host)
  # Seconds of one core at full load: run alone, so that the pty tests' timing is not disturbed.
  set(ROWPILOT_TEST_SERIAL ON)
  rowpilot_add_test(firmware_loop_tests firmware/avr_in_the_loop_test.cpp)
  set(ROWPILOT_TEST_SERIAL OFF)
endif()

set(ROWPILOT_TEST_LIBS rowpilot::link)
rowpilot_add_test(link_tests link/protocol_test.cpp link/serial_test.cpp link/wire_units_test.cpp)

# The streamer against the emulated firmware on a pty, and the emulator itself.
set(ROWPILOT_TEST_LIBS rowpilot::firmware_host)
rowpilot_add_test(firmware_host_tests firmware/emulator_test.cpp link/streamer_test.cpp link/stream_session_test.cpp)

set(ROWPILOT_TEST_LIBS rowpilot::inputs)
rowpilot_add_test(inputs_tests inputs/pose_input_test.cpp inputs/pose_auth_test.cpp inputs/obstacle_input_test.cpp)

set(ROWPILOT_TEST_LIBS rowpilot::pipeline rowpilot::firmware_host ${OCTOMAP_LIBRARIES})
rowpilot_add_test(pipeline_tests pipeline/live_tracking_test.cpp pipeline/field_plan_test.cpp pipeline/bench_suite_test.cpp pipeline/progress_test.cpp
  pipeline/tracking_sweep_test.cpp pipeline/replan_test.cpp)
target_include_directories(pipeline_tests SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_compile_options(pipeline_tests PRIVATE -Wno-maybe-uninitialized)

# A controller added with its own file and one registration (process-wide: its own binary).
set(ROWPILOT_TEST_LIBS rowpilot::pipeline)
rowpilot_add_test(controller_addition_tests tracker/controller_addition_test.cpp)

set(ROWPILOT_TEST_LIBS rowpilot_cli_lib)
rowpilot_add_test(cli_tests cli/cli_test.cpp cli/atomic_write_test.cpp cli/docs_test.cpp)
target_link_libraries(cli_tests PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(cli_tests rowpilot)
