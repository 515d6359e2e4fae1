# hil::rig - the process runtime both processes share around their loops: command line (CLI11,
# private), the start-up and shut-down sequence, real-time set-up and timing, telemetry rings
# with their writer thread, summaries, the live console and the scope's tap.
add_library(hil_rig realtime.cpp process.cpp process_skeleton.cpp scope_tap.cpp console.cpp worker.cpp
                   record_groups.cpp)
add_library(hil::rig ALIAS hil_rig)
target_link_libraries(hil_rig PUBLIC hil::experiment hil::recording spdlog::spdlog Threads::Threads
                              PRIVATE CLI11::CLI11)
hil_folder_includes(hil_rig rig)

# The DAQ loopback self-test (scripts/daq_selftest.sh).
add_executable(daq_selftest daq_selftest.cpp)
target_link_libraries(daq_selftest PRIVATE hil::rig CLI11::CLI11)

add_executable(plant_theta plant_theta.cpp)
target_link_libraries(plant_theta PRIVATE hil::rig CLI11::CLI11)

# rig_names - theta's and the phases' names (rig/names.hpp); the build writes them into
# share/ehs_hil/names.json, which the scripts and the tests read (scripts/rig_names.py).
add_executable(rig_names rig_names.cpp)
target_link_libraries(rig_names PRIVATE hil::rig)
set(HIL_NAMES_JSON ${CMAKE_BINARY_DIR}/share/ehs_hil/names.json)
add_custom_command(OUTPUT ${HIL_NAMES_JSON}
                   COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/share/ehs_hil
                   COMMAND rig_names > ${HIL_NAMES_JSON}
                   DEPENDS rig_names VERBATIM)
add_custom_target(rig_names_json ALL DEPENDS ${HIL_NAMES_JSON})
