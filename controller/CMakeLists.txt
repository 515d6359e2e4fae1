# hil::control - identification, PID, backstepping and the adaptive loop (Eigen + std only).
add_library(hil_control reference.cpp theta_identifier.cpp theta_identifier_interval_means.cpp
                        backstepping.cpp sensor_guard.cpp
                        builtin_laws.cpp law_library.cpp control_law.cpp)
add_library(hil::control ALIAS hil_control)
add_library(ehs_hil::control ALIAS hil_control)  # the name a law links, in the tree and installed
# A law is a shared library that may link it.
set_target_properties(hil_control PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(hil_control PUBLIC hil::core Eigen3::Eigen PRIVATE ${CMAKE_DL_LIBS})
hil_folder_includes(hil_control controller)

# hil::control_fmu - controller.law = "fmu": a co-simulation FMU as the law (hil::fmi), made by
# the loader in hil::rig through ControlSettings::law_factory. A target of its own so that
# hil::control, which a law library links, stays Eigen and std only.
add_library(hil_control_fmu fmu_law.cpp)
add_library(hil::control_fmu ALIAS hil_control_fmu)
target_link_libraries(hil_control_fmu PUBLIC hil::control hil::fmi)

# hil::controller_process - the controller process's loop around hil::control on the wire of
# hil::rig (a library of its own so that tests can run its cycles); controller is its main().
add_library(hil_controller_process controller_loop.cpp controller_clocking.cpp)
add_library(hil::controller_process ALIAS hil_controller_process)
target_link_libraries(hil_controller_process PUBLIC hil::control hil::rig)
add_executable(controller main.cpp)
target_link_libraries(controller PRIVATE hil::controller_process)
