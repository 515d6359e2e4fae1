# hil::plant - the cylinder model, its integrator and the simulator state (Eigen + std only).
add_library(hil_plant cylinder_settings.cpp cylinder_model.cpp plant_simulator.cpp)
add_library(hil::plant ALIAS hil_plant)
target_link_libraries(hil_plant PUBLIC hil::core Eigen3::Eigen)
set_target_properties(hil_plant PROPERTIES POSITION_INDEPENDENT_CODE ON)  # linked into laws
hil_folder_includes(hil_plant plant_sim)
