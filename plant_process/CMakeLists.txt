# hil::plant_process - the plant process's loop around hil::plant on the wire of hil::rig
# (a library, so that tests can run its cycles); plant_sim is its main().
add_library(hil_plant_process plant_loop.cpp plant_start.cpp)
add_library(hil::plant_process ALIAS hil_plant_process)
target_link_libraries(hil_plant_process PUBLIC hil::plant hil::rig)
hil_folder_includes(hil_plant_process plant_process)
add_executable(plant_sim main.cpp)
target_link_libraries(plant_sim PRIVATE hil::plant_process)
