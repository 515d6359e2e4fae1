# cmake --install: what a law outside the tree builds against (the headers of core/, of the
# control library and of the multi-axis model, hil::core, hil::control and hil::multi_axis as
# ehs_hil::core, ehs_hil::control and ehs_hil::multi_axis, and the
# CMake package ehs_hil), the rig's executables, and the rig's own laws in lib/ehs_hil/laws,
# where the controller finds a law by name (controller/law_library.hpp).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set_target_properties(hil_core PROPERTIES EXPORT_NAME core)
set_target_properties(hil_control PROPERTIES EXPORT_NAME control)
# The multi-axis model (and the cylinder's, which it builds on) for a multi-axis law outside
# the tree (laws/multi_axis: ehs_hil::multi_axis).
set_target_properties(hil_plant PROPERTIES EXPORT_NAME plant)
set_target_properties(hil_multi_axis PROPERTIES EXPORT_NAME multi_axis)
install(TARGETS hil_core hil_control hil_plant hil_multi_axis EXPORT ehs_hil_targets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY core/ DESTINATION include/ehs_hil/core FILES_MATCHING PATTERN "*.hpp")
# The control library's headers (the controller process's own are in controller_process/).
file(GLOB hil_control_headers ${PROJECT_SOURCE_DIR}/controller/*.hpp)
install(FILES ${hil_control_headers} DESTINATION include/ehs_hil/controller)
file(GLOB hil_plant_headers ${PROJECT_SOURCE_DIR}/plant_sim/*.hpp)
install(FILES ${hil_plant_headers} DESTINATION include/ehs_hil/plant_sim)
file(GLOB hil_multi_axis_headers ${PROJECT_SOURCE_DIR}/multi_axis/*.hpp)
install(FILES ${hil_multi_axis_headers} DESTINATION include/ehs_hil/multi_axis)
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
# The rig's cylinder, its Stewart platform and the examples as FMUs, for other FMI tools
# (docs/fmi.md, docs/multi_axis.md).
install(FILES ${CMAKE_BINARY_DIR}/fmus/ehs_cylinder.fmu ${CMAKE_BINARY_DIR}/fmus/stewart_platform.fmu
              ${CMAKE_BINARY_DIR}/fmus/single_rod_cylinder.fmu
              ${CMAKE_BINARY_DIR}/fmus/pid_law.fmu
        DESTINATION ${CMAKE_INSTALL_DATADIR}/ehs_hil/fmus)
