# hil::experiment - the experiment loader: an experiment file, the plant file it names and the
# --set overrides into the settings of both processes, every key typed and checked (toml++,
# private: no public header includes it); the live and scheduled changes checked on top of
# them; the run's timing derived from them (SampleClocks).
add_library(hil_experiment toml_reader.cpp config.cpp config_wire.cpp config_plant.cpp
                           config_controller.cpp config_signals.cpp config_multi_axis.cpp
                           live_settings.cpp
                           sample_clocks.cpp)
add_library(hil::experiment ALIAS hil_experiment)
target_link_libraries(hil_experiment PUBLIC hil::daq hil::dds hil::plant hil::multi_axis hil::plant_fmu
                                            hil::control
                                            hil::control_fmu
                                     PRIVATE tomlplusplus::tomlplusplus)
hil_folder_includes(hil_experiment experiment)
