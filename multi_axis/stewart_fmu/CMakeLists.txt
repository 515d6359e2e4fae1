# stewart_platform.fmu: the rig's six-axis platform from hil::multi_axis's own sources (compiled
# position-independent into the FMU's binary, which links nothing of the rig's but them).
add_library(hil_multi_axis_model_pic OBJECT
            ${PROJECT_SOURCE_DIR}/multi_axis/multi_axis_settings.cpp
            ${PROJECT_SOURCE_DIR}/multi_axis/geometry.cpp
            ${PROJECT_SOURCE_DIR}/multi_axis/kinematics.cpp
            ${PROJECT_SOURCE_DIR}/multi_axis/body_dynamics.cpp
            ${PROJECT_SOURCE_DIR}/multi_axis/multi_axis_model.cpp
            ${PROJECT_SOURCE_DIR}/plant_sim/cylinder_settings.cpp)
set_target_properties(hil_multi_axis_model_pic PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(hil_multi_axis_model_pic PUBLIC hil::core Eigen3::Eigen)
target_include_directories(hil_multi_axis_model_pic PUBLIC ${CMAKE_BINARY_DIR}/include/plant_sim
                                                           ${CMAKE_BINARY_DIR}/include/multi_axis)
ehs_hil_add_fmu(stewart_platform SOURCES stewart_platform.cpp LINK hil_multi_axis_model_pic)
