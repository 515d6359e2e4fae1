# hil::control - identification, PID, backstepping and the adaptive loop (Eigen + std only).
add_library(hil_control reference.cpp theta_identifier.cpp theta_identifier_interval_means.cpp
                        backstepping.cpp sensor_guard.cpp axis_identifiers.cpp
                        builtin_laws.cpp law_library.cpp law_wiring.cpp control_settings.cpp
                        control_law.cpp control_law_signals.cpp)
add_library(hil::control ALIAS hil_control)
add_library(ehs_hil::control ALIAS hil_control)  # the name a law links, in the tree and installed
# A law is a shared library that may link it.
set_target_properties(hil_control PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(hil_control PUBLIC hil::core Eigen3::Eigen PRIVATE ${CMAKE_DL_LIBS})
hil_folder_includes(hil_control controller)
