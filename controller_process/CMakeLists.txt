# hil::controller_process - the controller process's loop around hil::control on the wire of
# hil::rig (a library, so that tests can run its cycles); controller is its main().
add_library(hil_controller_process controller_loop.cpp controller_loop_settings.cpp
                                  controller_clocking.cpp)
add_library(hil::controller_process ALIAS hil_controller_process)
target_link_libraries(hil_controller_process PUBLIC hil::control hil::rig)
hil_folder_includes(hil_controller_process controller_process)
add_executable(controller main.cpp)
target_link_libraries(controller PRIVATE hil::controller_process)
