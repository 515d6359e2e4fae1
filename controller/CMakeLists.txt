# hil::control - identification, PID, backstepping and the adaptive loop (Eigen + std only).
add_library(hil_control reference.cpp theta_identifier.cpp backstepping.cpp sensor_guard.cpp
                        control_law.cpp)
add_library(hil::control ALIAS hil_control)
target_link_libraries(hil_control PUBLIC hil::core Eigen3::Eigen)

# The controller process: the real-time loop around hil::control, on the wire of hil::daq.
add_executable(controller main.cpp controller_loop.cpp)
target_link_libraries(controller PRIVATE hil::control hil::rig)
