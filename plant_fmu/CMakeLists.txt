# hil::plant_fmu - plant.model = "fmu": the mapping of an FMU's variables onto the rig's
# (checked by the experiment loader, so a library below it) and the FMU plant the loop steps.
# Beside hil::plant, not in it, so that hil::plant stays Eigen and std only.
add_library(hil_plant_fmu fmu_plant.cpp)
add_library(hil::plant_fmu ALIAS hil_plant_fmu)
target_link_libraries(hil_plant_fmu PUBLIC hil::plant hil::fmi)
hil_folder_includes(hil_plant_fmu plant_fmu)
