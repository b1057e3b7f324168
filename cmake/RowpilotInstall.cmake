# cmake --install: the libraries, their public headers, the rowpilot
# executable and a CMake package, so that another project can
#   find_package(rowpilot REQUIRED)
#   target_link_libraries(app PRIVATE rowpilot::pipeline)
# Every dependency the package needs is a Debian package, found again by
# rowpilotConfig.cmake through find_dependency.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(ROWPILOT_EXPORTED
  rowpilot_core:core rowpilot_vehicle_model:vehicle_model rowpilot_maps:maps rowpilot_planner:planner
  rowpilot_tracker:tracker rowpilot_link_protocol:link_protocol rowpilot_link:link
  rowpilot_firmware_host:firmware_host rowpilot_inputs:inputs rowpilot_pipeline:pipeline
  rowpilot_ompl:ompl rowpilot_geographiclib:geographiclib)
set(_targets "")
foreach(entry ${ROWPILOT_EXPORTED})
  string(REPLACE ":" ";" pair ${entry})
  list(GET pair 0 target)
  list(GET pair 1 name)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  list(APPEND _targets ${target})
endforeach()
install(TARGETS ${_targets} EXPORT rowpilotTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS rowpilot RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Public headers: each module's include/ tree (rowpilot/<module>/...).
foreach(dir core/include vehicle_model/include maps/include planner/include tracker/include
            link/include link/protocol/include firmware/host/include inputs/include pipeline/include)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endforeach()

set(ROWPILOT_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/rowpilot)
install(EXPORT rowpilotTargets NAMESPACE rowpilot:: FILE rowpilotTargets.cmake DESTINATION ${ROWPILOT_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/rowpilotConfig.cmake.in
  ${PROJECT_BINARY_DIR}/rowpilotConfig.cmake INSTALL_DESTINATION ${ROWPILOT_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/rowpilotConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/rowpilotConfig.cmake ${PROJECT_BINARY_DIR}/rowpilotConfigVersion.cmake
  DESTINATION ${ROWPILOT_CMAKE_DIR})
