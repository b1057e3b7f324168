add_library(rowpilot_warnings INTERFACE)
target_compile_options(rowpilot_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual
  -Wdouble-promotion -Wimplicit-fallthrough)
if(ROWPILOT_WERROR)
  target_compile_options(rowpilot_warnings INTERFACE -Werror)
endif()
# GCC 12 at -O2 without assertions (the release preset) reports warnings in
# libstdc++'s own inlined code: -Wrestrict in char_traits.h on a short
# std::string copy (GCC bug 105329) and -Warray-bounds in stl_construct.h on
# Boost.Geometry's point copies. Both are false positives in system headers
# that a newcomer reads as errors; the ci preset (assertions on, warnings as
# errors) keeps both checks.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13 AND CMAKE_CXX_FLAGS_RELEASE MATCHES "NDEBUG")
  target_compile_options(rowpilot_warnings INTERFACE "$<$<CONFIG:Release>:-Wno-restrict;-Wno-array-bounds>")
endif()
