# ehs_cylinder.fmu: the rig's cylinder from hil::plant's own sources (compiled position-
# independent into the FMU's binary, which links nothing of the rig's but them).
add_library(hil_plant_model_pic OBJECT ${PROJECT_SOURCE_DIR}/plant_sim/cylinder_model.cpp
                                       ${PROJECT_SOURCE_DIR}/plant_sim/cylinder_settings.cpp)
set_target_properties(hil_plant_model_pic PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(hil_plant_model_pic PUBLIC hil::core Eigen3::Eigen)
target_include_directories(hil_plant_model_pic PUBLIC ${CMAKE_BINARY_DIR}/include/plant_sim)
ehs_hil_add_fmu(ehs_cylinder SOURCES ehs_cylinder.cpp LINK hil_plant_model_pic)
