# hil::plant - the cylinder model, its integrator and the simulator state (Eigen + std only).
add_library(hil_plant cylinder_settings.cpp cylinder_model.cpp plant_simulator.cpp)
add_library(hil::plant ALIAS hil_plant)
target_link_libraries(hil_plant PUBLIC hil::core Eigen3::Eigen)
hil_folder_includes(hil_plant plant_sim)

# hil::plant_fmu - plant.model = "fmu": the mapping of an FMU's variables onto the rig's
# (checked by the loader in hil::rig, so a library below it) and the FMU plant the loop steps.
# A target of its own so that hil::plant stays Eigen and std only.
add_library(hil_plant_fmu fmu_plant.cpp)
add_library(hil::plant_fmu ALIAS hil_plant_fmu)
target_link_libraries(hil_plant_fmu PUBLIC hil::plant hil::fmi)

# hil::plant_process - the plant process's loop around hil::plant on the wire of hil::rig
# (a library of its own so that tests can run its cycles); plant_sim is its main().
add_library(hil_plant_process plant_loop.cpp)
add_library(hil::plant_process ALIAS hil_plant_process)
target_link_libraries(hil_plant_process PUBLIC hil::plant hil::rig)
add_executable(plant_sim main.cpp)
target_link_libraries(plant_sim PRIVATE hil::plant_process)
