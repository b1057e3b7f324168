add_executable(bench_kinematics kinematics_bench.cpp)
target_link_libraries(bench_kinematics PRIVATE rowpilot::vehicle_model benchmark::benchmark benchmark::benchmark_main rowpilot_warnings)
target_compile_definitions(bench_kinematics PRIVATE ROWPILOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_maps maps_bench.cpp)
target_link_libraries(bench_maps PRIVATE rowpilot::maps benchmark::benchmark benchmark::benchmark_main rowpilot_warnings)
target_compile_definitions(bench_maps PRIVATE ROWPILOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(bench_maps PRIVATE -Wno-maybe-uninitialized)

add_executable(bench_link link_bench.cpp)
target_link_libraries(bench_link PRIVATE rowpilot::firmware_host benchmark::benchmark benchmark::benchmark_main rowpilot_warnings)
target_compile_definitions(bench_link PRIVATE ROWPILOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_planner planner_bench.cpp)
target_link_libraries(bench_planner PRIVATE rowpilot::planner rowpilot::pipeline rowpilot_ompl benchmark::benchmark benchmark::benchmark_main rowpilot_warnings)
target_compile_definitions(bench_planner PRIVATE ROWPILOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(bench_planner PRIVATE -Wno-maybe-uninitialized)
# The sweep's field specs are shared with the planner's property test.
target_include_directories(bench_planner PRIVATE ${PROJECT_SOURCE_DIR}/tests)

add_executable(bench_planner_arena planner_arena.cpp)
target_link_libraries(bench_planner_arena PRIVATE rowpilot::planner rowpilot::pipeline rowpilot_ompl rowpilot_warnings)
target_compile_definitions(bench_planner_arena PRIVATE ROWPILOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(bench_planner_arena PRIVATE -Wno-maybe-uninitialized)

add_executable(bench_smoother smoother_bench.cpp)
target_link_libraries(bench_smoother PRIVATE rowpilot::planner benchmark::benchmark benchmark::benchmark_main rowpilot_warnings)
target_compile_definitions(bench_smoother PRIVATE ROWPILOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(bench_smoother PRIVATE -Wno-maybe-uninitialized)

add_executable(bench_tracker tracker_bench.cpp)
target_link_libraries(bench_tracker PRIVATE rowpilot::tracker benchmark::benchmark benchmark::benchmark_main rowpilot_warnings)
target_compile_definitions(bench_tracker PRIVATE ROWPILOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(bench_tracker PRIVATE -Wno-maybe-uninitialized)

if(ROWPILOT_HAVE_FIRMWARE_SIM)
  add_executable(bench_firmware firmware_bench.cpp)
  target_link_libraries(bench_firmware PRIVATE rowpilot::firmware_sim rowpilot::link benchmark::benchmark benchmark::benchmark_main rowpilot_warnings)
  target_compile_definitions(bench_firmware PRIVATE ROWPILOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# The Python package's calls from an embedded interpreter (pybind11::embed).
if(TARGET rowpilot_python)
  find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Embed)
  add_executable(bench_python python_bench.cpp)
  target_link_libraries(bench_python PRIVATE pybind11::embed benchmark::benchmark benchmark::benchmark_main rowpilot_warnings)
  target_compile_definitions(bench_python PRIVATE ROWPILOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ROWPILOT_PYTHON_DIR="${CMAKE_BINARY_DIR}/python")
  add_dependencies(bench_python rowpilot_python)
endif()
