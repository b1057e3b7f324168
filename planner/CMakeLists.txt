# The planner: the Trajectory type and its files, the 4WIS motion model,
# footprint collision checks, headland transitions (OMPL), lane order and the
# whole-field plan.
add_library(rowpilot_planner
  src/trajectory.cpp
  src/trajectory_io.cpp
  src/motion_model.cpp
  src/sweep.cpp
  src/transition.cpp
  src/ompl_steering.cpp
  src/route.cpp
  src/plan.cpp
  src/smoothing_pieces.cpp
  src/time_parametrization.cpp
  src/smoother.cpp
  src/replan.cpp)
add_library(rowpilot::planner ALIAS rowpilot_planner)
target_include_directories(rowpilot_planner PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# OMPL is private: only ompl_steering.cpp includes it (it costs ~15 s per file to compile).
target_link_libraries(rowpilot_planner
  PUBLIC rowpilot::vehicle_model rowpilot::maps
  PRIVATE rowpilot_ompl Ceres::ceres nlohmann_json::nlohmann_json $<BUILD_INTERFACE:rowpilot_warnings>)
