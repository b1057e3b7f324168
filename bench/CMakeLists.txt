add_executable(bench_kinematics kinematics_bench.cpp)
target_link_libraries(bench_kinematics PRIVATE rowpilot::vehicle benchmark::benchmark benchmark::benchmark_main rowpilot_warnings)
target_compile_definitions(bench_kinematics PRIVATE ROWPILOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
