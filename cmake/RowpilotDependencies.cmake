# Every dependency comes from a Debian 12 package. A missing one stops the
# configure step with the package to install; scripts/setup.sh installs them all.

function(rowpilot_missing what debian_package)
  message(FATAL_ERROR
    "rowpilot: ${what} was not found. Install the Debian package: "
    "apt-get install ${debian_package}   (or run: bash scripts/setup.sh)")
endfunction()

macro(rowpilot_find_config pkg debian_package)
  find_package(${pkg} ${ARGN} CONFIG QUIET)
  if(NOT ${pkg}_FOUND)
    rowpilot_missing(${pkg} ${debian_package})
  endif()
endmacro()

find_package(Threads REQUIRED)
rowpilot_find_config(Eigen3 libeigen3-dev)
rowpilot_find_config(Ceres libceres-dev)
rowpilot_find_config(octomap liboctomap-dev)
rowpilot_find_config(yaml-cpp libyaml-cpp-dev)
rowpilot_find_config(nlohmann_json nlohmann-json3-dev)
rowpilot_find_config(CLI11 libcli11-dev)
rowpilot_find_config(tinyxml2 libtinyxml2-dev)
rowpilot_find_config(Boost libboost-dev)

# OMPL's config links Boost serialization/filesystem/system and ODE, which
# libompl-dev does not depend on: check them first so the message is useful.
foreach(_lib boost_serialization boost_filesystem boost_system ode)
  find_library(ROWPILOT_${_lib}_LIB ${_lib})
  if(NOT ROWPILOT_${_lib}_LIB)
    rowpilot_missing("lib${_lib} (needed by OMPL)"
      "libboost-serialization-dev libboost-filesystem-dev libboost-system-dev libode-dev")
  endif()
endforeach()
find_package(ompl CONFIG QUIET)
if(NOT OMPL_FOUND)
  rowpilot_missing(OMPL libompl-dev)
endif()
# OMPL ships no imported target; its Boost headers print deprecation notes, so
# its include directories are SYSTEM.
add_library(rowpilot_ompl INTERFACE)
target_include_directories(rowpilot_ompl SYSTEM INTERFACE ${OMPL_INCLUDE_DIRS})
target_link_libraries(rowpilot_ompl INTERFACE ${OMPL_LIBRARIES})

# Debian installs FindGeographicLib.cmake in /usr/share/cmake/geographiclib.
find_package(GeographicLib QUIET)
if(NOT GeographicLib_FOUND)
  rowpilot_missing(GeographicLib libgeographiclib-dev)
endif()
add_library(rowpilot_geographiclib INTERFACE)
target_include_directories(rowpilot_geographiclib SYSTEM INTERFACE ${GeographicLib_INCLUDE_DIRS})
target_link_libraries(rowpilot_geographiclib INTERFACE ${GeographicLib_LIBRARIES})

# GDAL/OGR reads Shapefile, KML/KMZ, GeoPackage and GML boundaries (CMake's
# FindGDAL gives GDAL::GDAL).
find_package(GDAL QUIET)
if(NOT GDAL_FOUND)
  rowpilot_missing("GDAL (Shapefile, KML, GeoPackage, GML fields)" libgdal-dev)
endif()

# libcrypto's HMAC-SHA256 authenticates pose datagrams (OpenSSL::Crypto).
find_package(OpenSSL QUIET COMPONENTS Crypto)
if(NOT OpenSSL_FOUND)
  rowpilot_missing("OpenSSL libcrypto (authenticated poses)" libssl-dev)
endif()

find_package(PkgConfig QUIET)
if(NOT PkgConfig_FOUND)
  rowpilot_missing(pkg-config pkg-config)
endif()
pkg_check_modules(CAIRO QUIET IMPORTED_TARGET cairo)
if(NOT CAIRO_FOUND)
  rowpilot_missing("cairo (SVG/PNG drawing)" libcairo2-dev)
endif()

if(ROWPILOT_BUILD_TESTS)
  find_package(GTest CONFIG QUIET)
  if(NOT GTest_FOUND)
    rowpilot_missing("GoogleTest/GoogleMock" "libgtest-dev libgmock-dev")
  endif()
endif()
if(ROWPILOT_BUILD_BENCH)
  rowpilot_find_config(benchmark libbenchmark-dev)
endif()

message(STATUS "rowpilot: Eigen ${Eigen3_VERSION}, Ceres ${Ceres_VERSION}, OMPL ${OMPL_VERSION}, "
  "OctoMap ${octomap_VERSION}, yaml-cpp ${yaml-cpp_VERSION}, CLI11 ${CLI11_VERSION}, "
  "Boost ${Boost_VERSION}, GDAL ${GDAL_VERSION}")
