# hil::control_fmu - controller.law = "fmu": a co-simulation FMU as the law (hil::fmi), made by
# the experiment loader through ControlSettings::law_factory. Beside hil::control, not in it, so
# that hil::control, which a law library links, stays Eigen and std only.
add_library(hil_control_fmu fmu_law.cpp)
add_library(hil::control_fmu ALIAS hil_control_fmu)
target_link_libraries(hil_control_fmu PUBLIC hil::control hil::fmi)
hil_folder_includes(hil_control_fmu control_fmu)
