# hil::rig - what both processes share around their loops: configuration (toml++), command
# line (CLI11), real-time set-up and timing, telemetry rings with their writer thread, summaries.
# toml++ and CLI11 are private: no public header of hil::rig includes them.
add_library(hil_rig toml_reader.cpp config.cpp config_wire.cpp config_plant.cpp config_controller.cpp
                    realtime.cpp process.cpp process_skeleton.cpp scope_tap.cpp
                    live_settings.cpp console.cpp sample_clocks.cpp)
add_library(hil::rig ALIAS hil_rig)
target_link_libraries(hil_rig PUBLIC hil::daq hil::dds hil::plant hil::plant_fmu hil::control hil::control_fmu spdlog::spdlog Threads::Threads
                              PRIVATE tomlplusplus::tomlplusplus CLI11::CLI11)
hil_folder_includes(hil_rig rig)

# The DAQ loopback self-test (scripts/daq_selftest.sh).
add_executable(daq_selftest daq_selftest.cpp)
target_link_libraries(daq_selftest PRIVATE hil::rig CLI11::CLI11)

add_executable(plant_theta plant_theta.cpp)
target_link_libraries(plant_theta PRIVATE hil::rig CLI11::CLI11)
