# The planner: the Trajectory type and its files first; route order, OMPL
# transitions and the Ceres smoother build on it.
add_library(rowpilot_planner
  src/trajectory.cpp
  src/trajectory_io.cpp)
add_library(rowpilot::planner ALIAS rowpilot_planner)
target_include_directories(rowpilot_planner PUBLIC include)
target_link_libraries(rowpilot_planner
  PUBLIC rowpilot::vehicle rowpilot::maps
  PRIVATE nlohmann_json::nlohmann_json rowpilot_warnings)
