# The rowpilot Python package: the compiled module rowpilot._rowpilot and the
# pure-Python layer in python/rowpilot/. Debian's python3 only (/usr/bin).
# Python_EXECUTABLE (default /usr/bin/python3) and PYBIND11_FINDPYTHON are set before pybind11 is found (top level).
find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)

# NO_EXTRAS: no link-time optimisation, whose serial link of the whole
# library took 13 s of every build (the libraries are optimised already).
pybind11_add_module(rowpilot_python MODULE NO_EXTRAS src/module.cpp src/plan.cpp src/track.cpp src/link.cpp)
set_target_properties(rowpilot_python PROPERTIES OUTPUT_NAME _rowpilot LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/python/rowpilot")
target_link_libraries(rowpilot_python PRIVATE rowpilot::vehicle_model rowpilot::pipeline rowpilot::firmware_host rowpilot_warnings)

# The pure-Python layer next to the module, so that PYTHONPATH=build/<preset>/python imports the package.
file(GLOB rowpilot_python_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/rowpilot/*.py")
# The paper's prototype, the vehicle Vehicle.paper_prototype() and Field.load use by default.
list(APPEND rowpilot_python_sources "${PROJECT_SOURCE_DIR}/examples/vehicles/paper_prototype.yaml")
add_custom_target(rowpilot_python_layer ALL
                  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${rowpilot_python_sources} "${CMAKE_BINARY_DIR}/python/rowpilot/"
                  DEPENDS ${rowpilot_python_sources} COMMENT "The rowpilot package's Python layer")
add_dependencies(rowpilot_python rowpilot_python_layer)

# cmake --install: where Debian's python3 looks, lib/python3/dist-packages
# under /usr and lib/python3.X/dist-packages under any other prefix
# (/usr/local: /usr/local/lib/python3.11/dist-packages).
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(rowpilot_python_site_default lib/python3/dist-packages)
else()
  set(rowpilot_python_site_default lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages)
endif()
set(ROWPILOT_PYTHON_INSTALL_DIR ${rowpilot_python_site_default} CACHE STRING "Where the rowpilot package is installed, under the prefix")
install(TARGETS rowpilot_python LIBRARY DESTINATION "${ROWPILOT_PYTHON_INSTALL_DIR}/rowpilot")
install(FILES ${rowpilot_python_sources} DESTINATION "${ROWPILOT_PYTHON_INSTALL_DIR}/rowpilot")
