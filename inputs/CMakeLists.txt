# What the robot is told while it drives, from outside the plan: external
# poses over UDP (text or NMEA 0183) and the gate that rejects poses that
# jump, and obstacle reports; either optionally authenticated with
# HMAC-SHA256. Below the pipeline, which feeds them to the tracker.
add_library(rowpilot_inputs
  src/pose_input.cpp
  src/pose_auth.cpp
  src/auth.cpp
  src/udp.cpp
  src/obstacle_input.cpp)
add_library(rowpilot::inputs ALIAS rowpilot_inputs)
target_include_directories(rowpilot_inputs PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(rowpilot_inputs
  PUBLIC rowpilot::core rowpilot::maps
  PRIVATE OpenSSL::Crypto $<BUILD_INTERFACE:rowpilot_warnings>)
