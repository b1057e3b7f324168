add_library(rowpilot_core src/error.cpp src/format.cpp src/atomic_file.cpp)
add_library(rowpilot::core ALIAS rowpilot_core)
target_include_directories(rowpilot_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(rowpilot_core PUBLIC Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:rowpilot_warnings>)
