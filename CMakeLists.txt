cmake_minimum_required(VERSION 3.25)
project(rowpilot VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Trajectory planning and tracking for 4WIS/4WID crop-row robots")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(ROWPILOT_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(ROWPILOT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ROWPILOT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ROWPILOT_BUILD_BENCH "Build the Google Benchmark micro-benchmarks" ON)
option(ROWPILOT_FUZZ "Build the libFuzzer targets of the file loaders (clang; the fuzz preset)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake" /usr/share/cmake/geographiclib)
include(RowpilotDependencies)
include(RowpilotWarnings)

# Every target gets the same warnings; rowpilot_warnings is an INTERFACE target.
if(ROWPILOT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(ROWPILOT_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# Executables land in one folder so the README can name them.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")

add_subdirectory(core)
add_subdirectory(vehicle_model)
add_subdirectory(maps)
add_subdirectory(planner)
add_subdirectory(tracker)
add_subdirectory(link)
add_subdirectory(firmware)
add_subdirectory(pipeline)
add_subdirectory(cli)
include(RowpilotInstall)

# Under the sanitizers the libraries the tests spend their time in (Ceres
# autodiff, footprint sweeps, the simulator) build at -O1, the level ASan
# recommends: at -O0 a smoother test ran a minute. The rest stays at -O0:
# Boost.Geometry code (maps/) takes three times as long to compile at -O1.
if(ROWPILOT_SANITIZE)
  foreach(target rowpilot_planner rowpilot_tracker)
    target_compile_options(${target} PRIVATE -O1)
  endforeach()
  # Every collision check runs through these two: the footprint on the
  # distance field. They instantiate little of Boost.Geometry.
  set_source_files_properties(maps/src/footprint.cpp maps/src/grid.cpp TARGET_DIRECTORY rowpilot_maps PROPERTIES COMPILE_OPTIONS -O1)
endif()

if(ROWPILOT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ROWPILOT_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(ROWPILOT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
