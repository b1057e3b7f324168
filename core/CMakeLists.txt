add_library(rowpilot_core src/error.cpp src/format.cpp)
add_library(rowpilot::core ALIAS rowpilot_core)
target_include_directories(rowpilot_core PUBLIC include)
target_link_libraries(rowpilot_core PUBLIC Eigen3::Eigen PRIVATE rowpilot_warnings)
