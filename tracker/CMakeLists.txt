# Path trackers, the actuator envelope, the closed-loop simulator and its runs.
# Each controller is one file in src/controllers/ (registered in controller.hpp).
file(GLOB ROWPILOT_CONTROLLER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/controllers/*.cpp)
add_library(rowpilot_tracker src/reference.cpp src/envelope.cpp src/controller.cpp src/pose_error.cpp src/simulator.cpp src/tracker.cpp src/run.cpp
  src/scenarios.cpp src/setpoints.cpp src/obstacle_guard.cpp ${ROWPILOT_CONTROLLER_SOURCES})
add_library(rowpilot::tracker ALIAS rowpilot_tracker)
target_include_directories(rowpilot_tracker PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# Ceres is private: only the MPC (src/controllers/mpc.cpp) includes it.
target_link_libraries(rowpilot_tracker PUBLIC rowpilot::vehicle_model rowpilot::planner PRIVATE Ceres::ceres $<BUILD_INTERFACE:rowpilot_warnings>)
