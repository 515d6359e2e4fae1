# hil::plant - the cylinder model, its integrator and the simulator state (Eigen + std only).
add_library(hil_plant cylinder_params.cpp cylinder_model.cpp plant_simulator.cpp)
add_library(hil::plant ALIAS hil_plant)
target_link_libraries(hil_plant PUBLIC hil::core Eigen3::Eigen)

# The plant-simulator process: the real-time loop around hil::plant, on the wire of hil::daq.
add_executable(plant_sim main.cpp plant_loop.cpp)
target_link_libraries(plant_sim PRIVATE hil::plant hil::rig)
