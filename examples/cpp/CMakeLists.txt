# Programs that use rowpilot as a library, built against the installed
# package (cmake --install), as another project would:
#   cmake -S examples/cpp -B build/examples -G Ninja -DCMAKE_PREFIX_PATH=<prefix>
#   cmake --build build/examples
cmake_minimum_required(VERSION 3.25)
project(rowpilot_examples LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(rowpilot 0.1 REQUIRED)

add_executable(plan_field plan_field.cpp)
target_link_libraries(plan_field PRIVATE rowpilot::pipeline)

add_executable(follow_plan follow_plan.cpp)
target_link_libraries(follow_plan PRIVATE rowpilot::pipeline)

add_executable(stream_plan stream_plan.cpp)
target_link_libraries(stream_plan PRIVATE rowpilot::pipeline rowpilot::firmware_host)
