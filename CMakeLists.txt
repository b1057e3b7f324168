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
# The Python package (python/): on when Debian's pybind11 is there. Its
# extension module links the static libraries, so they are built as
# position-independent code.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the package is built for (Debian's)")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
if(pybind11_FOUND AND NOT ROWPILOT_FUZZ AND NOT ROWPILOT_SANITIZE)
  set(rowpilot_python_default ON)
else()
  set(rowpilot_python_default OFF)
endif()
option(ROWPILOT_PYTHON "Build the rowpilot Python package (pybind11, numpy)" ${rowpilot_python_default})
if(ROWPILOT_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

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
add_subdirectory(inputs)
add_subdirectory(pipeline)
add_subdirectory(cli)
if(ROWPILOT_PYTHON)
  add_subdirectory(python)
endif()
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
