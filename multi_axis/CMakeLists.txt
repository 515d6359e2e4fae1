# hil::multi_axis - several valve-controlled cylinders on one rigid body: its geometry (inverse
# and forward kinematics, the Jacobian) and its model (Newton-Euler body, Eq. 1-6 per leg).
add_library(hil_multi_axis multi_axis_settings.cpp kinematics.cpp multi_axis_model.cpp
                           multi_axis_plant.cpp)
add_library(hil::multi_axis ALIAS hil_multi_axis)
target_link_libraries(hil_multi_axis PUBLIC hil::plant Eigen3::Eigen)
hil_folder_includes(hil_multi_axis multi_axis)
