add_library(rowpilot_vehicle_model
  src/profile.cpp
  src/profile_yaml.cpp
  src/steering_mode.cpp
  src/kinematics.cpp
  src/paper_eds.cpp
  src/eds_evaluation.cpp
  src/firmware_units.cpp
  src/capabilities.cpp
  src/paper_profiles.cpp)
add_library(rowpilot::vehicle_model ALIAS rowpilot_vehicle_model)
target_include_directories(rowpilot_vehicle_model PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# yaml-cpp is private: only profile_yaml.cpp reads files; the kinematics do no I/O.
target_link_libraries(rowpilot_vehicle_model PUBLIC rowpilot::core PRIVATE yaml-cpp $<BUILD_INTERFACE:rowpilot_warnings>)
