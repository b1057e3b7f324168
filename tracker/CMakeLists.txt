# Path trackers, the closed-loop simulator and its runs.
add_library(rowpilot_tracker src/reference.cpp src/simulator.cpp src/tracker.cpp src/run.cpp src/scenarios.cpp src/setpoints.cpp)
add_library(rowpilot::tracker ALIAS rowpilot_tracker)
target_include_directories(rowpilot_tracker PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(rowpilot_tracker PUBLIC rowpilot::vehicle rowpilot::planner PRIVATE $<BUILD_INTERFACE:rowpilot_warnings>)
