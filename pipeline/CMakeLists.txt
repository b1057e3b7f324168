# The pipelines a program runs: a field planned end to end, the closed loop
# on a live link with its pose inputs (inputs/), the stream's schedule, the
# path-following benchmark suite. Above every
# other library; the CLI is option parsing and printing on top of it.
add_library(rowpilot_pipeline
  src/field_plan.cpp
  src/plan_report.cpp
  src/bench_suite.cpp
  src/live_tracking.cpp
  src/stream_schedule.cpp
  src/progress.cpp)
add_library(rowpilot::pipeline ALIAS rowpilot_pipeline)
target_include_directories(rowpilot_pipeline PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(rowpilot_pipeline
  PUBLIC rowpilot::vehicle_model rowpilot::maps rowpilot::planner rowpilot::tracker rowpilot::link rowpilot::inputs nlohmann_json::nlohmann_json
  PRIVATE $<BUILD_INTERFACE:rowpilot_warnings>)
