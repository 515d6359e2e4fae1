# cmake --install: what a law outside the tree builds against (the headers of core/ and of the
# control library, hil::core and hil::control as ehs_hil::core and ehs_hil::control, and the
# CMake package ehs_hil), the rig's executables, and the rig's own laws in lib/ehs_hil/laws,
# where the controller finds a law by name (controller/law_library.hpp).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set_target_properties(hil_core PROPERTIES EXPORT_NAME core)
set_target_properties(hil_control PROPERTIES EXPORT_NAME control)
install(TARGETS hil_core hil_control EXPORT ehs_hil_targets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY core/ DESTINATION include/ehs_hil/core FILES_MATCHING PATTERN "*.hpp")
# The control library's headers (the controller process's own are in controller_process/).
file(GLOB hil_control_headers ${PROJECT_SOURCE_DIR}/controller/*.hpp)
install(FILES ${hil_control_headers} DESTINATION include/ehs_hil/controller)
install(EXPORT ehs_hil_targets NAMESPACE ehs_hil:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ehs_hil)
configure_package_config_file(cmake/ehs_hilConfig.cmake.in
                              ${CMAKE_BINARY_DIR}/ehs_hilConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ehs_hil
                              PATH_VARS CMAKE_INSTALL_BINDIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/ehs_hilConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/ehs_hilConfig.cmake ${CMAKE_BINARY_DIR}/ehs_hilConfigVersion.cmake
              ${PROJECT_SOURCE_DIR}/cmake/ehs_hil_law.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ehs_hil)
install(TARGETS controller plant_sim scope_server plant_theta daq_selftest law_check replay
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The rig's cylinder and the examples as FMUs, for other FMI tools (docs/fmi.md).
install(FILES ${CMAKE_BINARY_DIR}/fmus/ehs_cylinder.fmu ${CMAKE_BINARY_DIR}/fmus/single_rod_cylinder.fmu
              ${CMAKE_BINARY_DIR}/fmus/pid_law.fmu
        DESTINATION ${CMAKE_INSTALL_DATADIR}/ehs_hil/fmus)
