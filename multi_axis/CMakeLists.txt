# hil::multi_axis - several valve-controlled cylinders on one rigid body: its geometry (inverse
# and forward kinematics, the Jacobian) and its model (Newton-Euler body, Eq. 1-6 per leg).
add_library(hil_multi_axis multi_axis_settings.cpp geometry.cpp kinematics.cpp body_dynamics.cpp
                           multi_axis_model.cpp
                           multi_axis_plant.cpp)
add_library(hil::multi_axis ALIAS hil_multi_axis)
add_library(ehs_hil::multi_axis ALIAS hil_multi_axis)  # the name a law links
target_link_libraries(hil_multi_axis PUBLIC hil::plant Eigen3::Eigen)
# The multi-axis laws (laws/multi_axis) link it into their shared libraries.
set_target_properties(hil_multi_axis PROPERTIES POSITION_INDEPENDENT_CODE ON)
hil_folder_includes(hil_multi_axis multi_axis)
